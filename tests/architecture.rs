//! The module structure: no import cycles among the modules under src/, settings as a leaf,
//! headless output and the benches independent of the window, nothing in src/ pointing
//! outside the repository.
//!
//! Modules are the files under src/ (`a/b.rs` and `a/b/mod.rs` are both `a::b`). A file that
//! names `crate::x::…` or `super::…` depends on the module that path lands in. Where two
//! modules depend on each other, the dependency is counted between the children of their
//! closest common ancestor that hold them (so `sim::gpu::grid` → `sim::reference` is an edge
//! `gpu` → `reference` inside `sim`); a module and its own submodules are one unit (a parent
//! re-exporting its children's items is not a cycle).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every module under src/ by path (`["sim", "gpu"]`), with its file's text.
fn modules() -> BTreeMap<Vec<String>, String> {
    let root = src();
    let mut out = BTreeMap::new();
    let mut dirs = vec![root.clone()];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
                continue;
            }
            if p.extension().is_none_or(|x| x != "rs") {
                continue;
            }
            let rel = p.strip_prefix(&root).unwrap();
            let mut parts: Vec<String> = rel
                .with_extension("")
                .components()
                .map(|c| c.as_os_str().to_string_lossy().to_string())
                .collect();
            if parts.last().is_some_and(|l| l == "mod" || l == "lib") {
                parts.pop();
            }
            if parts == ["main"] {
                continue; // the binary, not part of the library
            }
            out.insert(parts, std::fs::read_to_string(&p).unwrap());
        }
    }
    out
}

/// Drops comments and string literals, which may mention paths that are not imports.
fn code_only(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == b'\'' && b.get(i + 2) == Some(&b'\'') {
            // a char literal such as '"'
            i += 3;
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths a file names: each `crate::…`, `super::…` or `self::…` path with `{…}` groups of
/// `use` trees expanded, as segment lists.
fn paths_in(code: &str) -> Vec<Vec<String>> {
    let chars: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let starts_path = ["crate::", "super::", "self::"].iter().any(|p| {
            let p: Vec<char> = p.chars().collect();
            chars[i..].starts_with(&p) && (i == 0 || !is_ident(chars[i - 1]) && chars[i - 1] != ':')
        });
        if !starts_path {
            i += 1;
            continue;
        }
        let (trees, end) = parse_tree(&chars, i);
        out.extend(trees);
        i = end.max(i + 1);
    }
    out
}

/// Parses a path (with `{…}` groups) from `chars[i..]`: the expanded paths and where it ends.
fn parse_tree(chars: &[char], mut i: usize) -> (Vec<Vec<String>>, usize) {
    let mut prefix = Vec::new();
    loop {
        let start = i;
        while i < chars.len() && is_ident(chars[i]) {
            i += 1;
        }
        if i > start {
            prefix.push(chars[start..i].iter().collect::<String>());
        }
        if chars[i..].starts_with(&[':', ':']) {
            i += 2;
            if chars.get(i) == Some(&'{') {
                i += 1;
                let mut all = Vec::new();
                loop {
                    while i < chars.len() && chars[i].is_whitespace() {
                        i += 1;
                    }
                    if i >= chars.len() || chars[i] == '}' {
                        i += 1;
                        break;
                    }
                    let (sub, end) = parse_tree(chars, i);
                    for s in sub {
                        let mut p = prefix.clone();
                        if s != ["self"] {
                            p.extend(s);
                        }
                        all.push(p);
                    }
                    i = end;
                    while i < chars.len() && (chars[i].is_whitespace() || chars[i] == ',') {
                        i += 1;
                    }
                }
                return (all, i);
            }
            continue;
        }
        // `self` inside a group (`use a::{self, b}`) names the prefix itself.
        if prefix.last().is_some_and(|l| l == "self") && prefix.len() > 1 {
            prefix.pop();
        }
        return (vec![prefix], i);
    }
}

/// The module a path names, from module `from`: the longest module prefix it lands in.
fn target(
    from: &[String],
    path: &[String],
    mods: &BTreeMap<Vec<String>, String>,
) -> Option<Vec<String>> {
    let mut base: Vec<String> = Vec::new();
    let mut rest = path;
    match path.first().map(String::as_str) {
        Some("crate") => rest = &path[1..],
        Some("self") | Some("super") => {
            // `self` is the module of the file; in a non-mod.rs file that is `from` as well.
            base = from.to_vec();
            while let Some(first) = rest.first() {
                match first.as_str() {
                    "self" => rest = &rest[1..],
                    "super" => {
                        base.pop()?;
                        rest = &rest[1..];
                    }
                    _ => break,
                }
            }
        }
        _ => return None,
    }
    let mut full = base;
    let mut best = None;
    if mods.contains_key(&full) {
        best = Some(full.clone());
    }
    for seg in rest {
        full.push(seg.clone());
        if mods.contains_key(&full) {
            best = Some(full.clone());
        }
    }
    best
}

/// Edges between sibling units: (parent, child a, child b) for each dependency a → b.
fn sibling_edges() -> BTreeSet<(Vec<String>, String, String)> {
    let mods = modules();
    let mut edges = BTreeSet::new();
    for (module, text) in &mods {
        let code = code_only(text);
        for path in paths_in(&code) {
            let Some(to) = target(module, &path, &mods) else {
                continue;
            };
            let common = module.iter().zip(&to).take_while(|(a, b)| a == b).count();
            if common == module.len() || common == to.len() {
                continue; // ancestor and descendant: one unit
            }
            edges.insert((
                module[..common].to_vec(),
                module[common].clone(),
                to[common].clone(),
            ));
        }
    }
    edges
}

/// Cycles among the children of each module, as readable chains.
fn cycles(edges: &BTreeSet<(Vec<String>, String, String)>) -> Vec<String> {
    let mut by_parent: BTreeMap<&Vec<String>, BTreeMap<&str, BTreeSet<&str>>> = BTreeMap::new();
    for (parent, a, b) in edges {
        by_parent
            .entry(parent)
            .or_default()
            .entry(a.as_str())
            .or_default()
            .insert(b.as_str());
    }
    let mut found = Vec::new();
    for (parent, graph) in &by_parent {
        // A path back from b to a closes a cycle a → b → … → a.
        for (a, targets) in graph {
            for b in targets {
                let mut stack = vec![vec![*b]];
                let mut seen = BTreeSet::new();
                while let Some(chain) = stack.pop() {
                    let last = *chain.last().unwrap();
                    if last == *a {
                        let scope = if parent.is_empty() {
                            "crate".to_string()
                        } else {
                            parent.join("::")
                        };
                        found.push(format!("in {scope}: {a} -> {}", chain.join(" -> ")));
                        break;
                    }
                    if !seen.insert(last) {
                        continue;
                    }
                    for next in graph.get(last).into_iter().flatten() {
                        let mut c = chain.clone();
                        c.push(next);
                        stack.push(c);
                    }
                }
            }
        }
    }
    found.sort();
    found.dedup();
    found
}

#[test]
fn the_path_parser_expands_use_trees() {
    let code = "use crate::a::{b::{C, D}, e, self};\nfn f() { super::x::y(); }";
    let paths = paths_in(code);
    let s: Vec<String> = paths.iter().map(|p| p.join("::")).collect();
    assert!(s.contains(&"crate::a::b::C".to_string()), "{s:?}");
    assert!(s.contains(&"crate::a::e".to_string()), "{s:?}");
    assert!(s.contains(&"crate::a".to_string()), "{s:?}");
    assert!(s.contains(&"super::x::y".to_string()), "{s:?}");
    // And the cycle finder finds a planted cycle.
    let mut edges = BTreeSet::new();
    edges.insert((vec![], "a".to_string(), "b".to_string()));
    edges.insert((vec![], "b".to_string(), "c".to_string()));
    edges.insert((vec![], "c".to_string(), "a".to_string()));
    assert_eq!(cycles(&edges).len(), 3);
}

#[test]
fn no_module_imports_a_module_that_imports_it_back() {
    let edges = sibling_edges();
    assert!(
        edges.len() > 20,
        "the dependency scan found only {} edges: the parser is broken",
        edges.len()
    );
    let found = cycles(&edges);
    assert!(found.is_empty(), "import cycles:\n{}", found.join("\n"));
}

fn depends_on(edges: &BTreeSet<(Vec<String>, String, String)>, from: &str) -> BTreeSet<String> {
    edges
        .iter()
        .filter(|(p, a, _)| p.is_empty() && a == from)
        .map(|(_, _, b)| b.clone())
        .collect()
}

#[test]
fn settings_is_a_leaf_and_output_does_not_need_the_window() {
    let edges = sibling_edges();
    let settings = depends_on(&edges, "settings");
    for forbidden in [
        "render", "sim", "feathers", "app", "runtime", "ui", "headless",
    ] {
        assert!(
            !settings.contains(forbidden),
            "settings imports {forbidden}: {settings:?}"
        );
    }
    for module in ["headless", "bench", "runtime", "ui"] {
        let deps = depends_on(&edges, module);
        assert!(!deps.contains("app"), "{module} imports app: {deps:?}");
        assert!(!deps.contains("winit"), "{module} imports winit");
    }
}

#[test]
fn nothing_in_src_points_outside_the_repository() {
    for (module, text) in modules() {
        for bad in ["../shared", "../../shared", "/work/"] {
            assert!(
                !text.contains(bad),
                "src/{} mentions {bad}",
                module.join("/")
            );
        }
    }
}

#[test]
fn the_ui_has_no_winit_in_it() {
    let root = src().join("ui");
    if !root.exists() {
        panic!("src/ui/ is missing");
    }
    for (module, text) in modules() {
        if module.first().is_some_and(|m| m == "ui") {
            assert!(
                !code_only(&text).contains("winit"),
                "src/{} uses winit",
                module.join("/")
            );
        }
    }
}
