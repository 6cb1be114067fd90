//! The README and docs/ against the tree they describe (no GPU): the install line against
//! `.ci/run`, every relative link, every flag the commands use, and the Rust version.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// README.md and every docs/*.md, with their paths.
fn markdown_files() -> Vec<PathBuf> {
    let mut files = vec![root().join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs/")
        .map(|e| e.expect("docs/ entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

/// A fenced code block: its info string (`sh`, `toml`, …) and its lines.
struct CodeBlock {
    info: String,
    lines: Vec<String>,
}

/// The fenced code blocks of a markdown text, and the prose outside them.
fn split_markdown(text: &str) -> (Vec<CodeBlock>, Vec<String>) {
    let mut blocks = Vec::new();
    let mut prose = Vec::new();
    let mut open: Option<CodeBlock> = None;
    for line in text.lines() {
        let fence = line.trim_start().strip_prefix("```");
        match (&mut open, fence) {
            (None, Some(info)) => {
                open = Some(CodeBlock {
                    info: info.trim().to_string(),
                    lines: Vec::new(),
                })
            }
            (Some(_), Some(_)) => blocks.push(open.take().expect("open block")),
            (Some(block), None) => block.lines.push(line.to_string()),
            (None, None) => prose.push(line.to_string()),
        }
    }
    assert!(open.is_none(), "a code block is never closed");
    (blocks, prose)
}

/// The `code spans` of a prose line.
fn code_spans(line: &str) -> Vec<String> {
    line.split('`')
        .enumerate()
        .filter(|(i, _)| i % 2 == 1)
        .map(|(_, s)| s.to_string())
        .collect()
}

/// A prose line without its code spans (links inside them are not links).
fn without_code_spans(line: &str) -> String {
    line.split('`')
        .enumerate()
        .filter(|(i, _)| i % 2 == 0)
        .map(|(_, s)| s)
        .collect::<Vec<_>>()
        .join(" ")
}

/// The packages of the `apt-get install` line in the README's code blocks (exactly one).
fn readme_apt_packages(readme: &str) -> Vec<String> {
    let (blocks, _) = split_markdown(readme);
    let lines: Vec<&String> = blocks
        .iter()
        .flat_map(|b| &b.lines)
        .filter(|l| l.contains("apt-get install"))
        .collect();
    assert_eq!(
        lines.len(),
        1,
        "README.md: expected one `apt-get install` line in its code blocks, found {lines:?}"
    );
    let after = lines[0].split("apt-get install").nth(1).expect("install");
    let command = after.split('#').next().expect("before a comment");
    command
        .split_whitespace()
        .filter(|t| !t.starts_with('-'))
        .map(str::to_string)
        .collect()
}

/// The `packages=(…)` array of `.ci/run`.
fn ci_packages(script: &str) -> Vec<String> {
    let lines: Vec<&str> = script
        .lines()
        .filter(|l| l.trim_start().starts_with("packages=("))
        .collect();
    assert_eq!(lines.len(), 1, ".ci/run: expected one `packages=(…)` line");
    let inside = lines[0]
        .split_once("packages=(")
        .and_then(|(_, rest)| rest.split_once(')'))
        .map(|(inside, _)| inside)
        .expect(".ci/run: `packages=(…)` on one line");
    inside.split_whitespace().map(str::to_string).collect()
}

fn sorted(mut v: Vec<String>) -> Vec<String> {
    v.sort();
    v
}

#[test]
fn the_readme_installs_what_ci_installs() {
    let readme = readme_apt_packages(&read(&root().join("README.md")));
    let ci = ci_packages(&read(&root().join(".ci/run")));
    assert!(!ci.is_empty(), ".ci/run installs nothing");
    let unique: BTreeSet<&String> = readme.iter().collect();
    assert_eq!(
        unique.len(),
        readme.len(),
        "README.md lists a package twice: {readme:?}"
    );
    assert_eq!(
        sorted(readme),
        sorted(ci),
        "README.md's apt-get install line and .ci/run's packages=(…) must list the same packages"
    );
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens.
fn anchor_of(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of a markdown file's headings.
fn anchors(text: &str) -> BTreeSet<String> {
    let (_, prose) = split_markdown(text);
    prose
        .iter()
        .filter_map(|l| {
            let hashes = l.chars().take_while(|&c| c == '#').count();
            (hashes > 0 && l[hashes..].starts_with(' ')).then(|| anchor_of(&l[hashes..]))
        })
        .collect()
}

/// The link and image targets of a prose line: `](target)`, `<img src="target">`,
/// `[ref]: target`.
fn link_targets(line: &str) -> Vec<String> {
    let line = without_code_spans(line);
    let mut out = Vec::new();
    let mut rest = line.as_str();
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        let end = rest.find(')').unwrap_or(rest.len());
        // `(path "title")`: the path ends at the first space.
        let target = rest[..end].split_whitespace().next().unwrap_or("");
        out.push(target.trim_matches(['<', '>']).to_string());
        rest = &rest[end..];
    }
    let mut rest = line.as_str();
    while let Some(i) = rest.find("src=\"") {
        rest = &rest[i + 5..];
        let end = rest.find('"').unwrap_or(rest.len());
        out.push(rest[..end].to_string());
        rest = &rest[end..];
    }
    let trimmed = line.trim_start();
    if let Some((label, target)) = trimmed.split_once("]: ") {
        if label.starts_with('[') && !label.contains(' ') {
            out.push(target.trim().to_string());
        }
    }
    out
}

#[test]
fn every_relative_link_and_image_exists() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for file in markdown_files() {
        let text = read(&file);
        let (_, prose) = split_markdown(&text);
        let dir = file.parent().expect("a folder");
        for (line_no, line) in text.lines().enumerate() {
            if !prose.iter().any(|p| p == line) {
                continue;
            }
            for target in link_targets(line) {
                if target.is_empty()
                    || target.starts_with("http://")
                    || target.starts_with("https://")
                    || target.starts_with("mailto:")
                {
                    continue;
                }
                checked += 1;
                let (path, anchor) = match target.split_once('#') {
                    Some((p, a)) => (p, Some(a)),
                    None => (target.as_str(), None),
                };
                let resolved = if path.is_empty() {
                    file.clone()
                } else {
                    dir.join(path)
                };
                let shown = file.strip_prefix(root()).unwrap_or(&file).display();
                let at = format!("{shown}:{}: {target}", line_no + 1);
                if !resolved.exists() {
                    broken.push(format!("{at}: no file {}", resolved.display()));
                    continue;
                }
                if let Some(anchor) = anchor {
                    if resolved.extension().is_some_and(|e| e == "md")
                        && !anchors(&read(&resolved)).contains(anchor)
                    {
                        broken.push(format!("{at}: no heading with anchor #{anchor}"));
                    }
                }
            }
        }
    }
    assert!(
        checked > 10,
        "found only {checked} relative links: is the parser broken?"
    );
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

/// Which help a command line's flags belong to: "" for the main command, else the subcommand
/// ("bench sph", "compare", …).
const SUBCOMMANDS: &[&str] = &[
    "bench sph",
    "bench raycast",
    "bench feathers",
    "bench air",
    "bench evaporation",
    "compare",
    "completions",
    "man",
];

/// The flags an option line of clap's help defines: `-q, --quiet`, `--frame-start <N>`.
fn defined_flags(help: &str) -> BTreeSet<String> {
    let mut flags = BTreeSet::new();
    for line in help.lines() {
        let line = line.trim_start();
        if !line.starts_with('-') {
            continue;
        }
        // The spec ends where the description starts (two spaces), or at the line's end.
        let spec = line.split("  ").next().unwrap_or("");
        for part in spec.split([',', ' ']) {
            let name: String = part
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                .collect();
            let long = name.starts_with("--") && name.len() > 2;
            let short = name.len() == 2 && name.starts_with('-');
            if long || short {
                flags.insert(name);
            }
        }
    }
    flags
}

/// `sphlux ARGS --help`, stdout and stderr (an unknown subcommand's error says so).
fn help_of(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_sphlux"))
        .args(args)
        .arg("--help")
        .output()
        .expect("run sphlux --help");
    String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr)
}

/// The sphlux command lines of a shell line: the words after `sphlux` (or after `cargo run …
/// --`) up to a pipe, `&&`, `||`, `;` or a redirection; a `#` comment ends the line.
fn sphlux_commands(line: &str) -> Vec<Vec<String>> {
    let mut words: Vec<&str> = Vec::new();
    for w in line.split_whitespace() {
        if w.starts_with('#') {
            break;
        }
        words.push(w);
    }
    let mut commands = Vec::new();
    for segment in words.split(|w| matches!(*w, "|" | "&&" | "||" | ";" | ">" | ">>" | "2>")) {
        let start = if let Some(i) = segment
            .iter()
            .position(|w| *w == "sphlux" || w.ends_with("/sphlux"))
        {
            Some(i + 1)
        } else if segment.windows(2).any(|p| p == ["cargo", "run"]) {
            segment.iter().position(|w| *w == "--").map(|i| i + 1)
        } else {
            None
        };
        if let Some(start) = start {
            commands.push(segment[start..].iter().map(|w| w.to_string()).collect());
        }
    }
    commands
}

/// `sphlux` or `sphlux bench sph`, for messages.
fn command_name(key: &str) -> String {
    format!("sphlux {key}").trim_end().to_string()
}

/// The help a command's flags are checked against, and its flags (long and short).
fn classify(words: &[String]) -> (String, Vec<String>) {
    let clean = |w: &str| w.trim_matches(|c| "[]()'\"".contains(c)).to_string();
    let words: Vec<String> = words.iter().map(|w| clean(w)).collect();
    let positional: Vec<&String> = words.iter().filter(|w| !w.starts_with('-')).collect();
    let key = match positional.as_slice() {
        [b, what, ..] if *b == "bench" => format!("bench {what}"),
        [first, ..] if ["compare", "completions", "man"].contains(&first.as_str()) => {
            first.to_string()
        }
        _ => String::new(),
    };
    let mut flags = Vec::new();
    for w in &words {
        let name = w.split('=').next().unwrap_or("");
        if let Some(long) = name.strip_prefix("--") {
            if !long.is_empty() && long.chars().all(|c| c.is_ascii_alphanumeric() || c == '-') {
                flags.push(name.to_string());
            }
        } else if let Some(short) = name.strip_prefix('-') {
            if !short.is_empty() && short.chars().all(|c| c.is_ascii_alphabetic()) {
                flags.extend(short.chars().map(|c| format!("-{c}")));
            }
        }
    }
    (key, flags)
}

/// Checks a command's flags against its help; records the unknown ones, returns how many it
/// checked.
fn check_command(
    words: &[String],
    helps: &BTreeMap<String, BTreeSet<String>>,
    file: &str,
    unknown: &mut BTreeSet<String>,
) -> usize {
    let (key, flags) = classify(words);
    for flag in &flags {
        if !helps.get(&key).is_some_and(|h| h.contains(flag)) {
            unknown.insert(format!("{file}: `{}` has no {flag}", command_name(&key)));
        }
    }
    flags.len()
}

#[test]
fn every_flag_in_the_docs_is_accepted() {
    let mut helps: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    helps.insert(String::new(), defined_flags(&help_of(&[])));
    for sub in SUBCOMMANDS {
        let args: Vec<&str> = sub.split(' ').collect();
        helps.insert(sub.to_string(), defined_flags(&help_of(&args)));
    }
    assert!(
        helps[""].contains("--headless") && helps[""].contains("--set"),
        "the help parser found no flags in `sphlux --help`: {:?}",
        helps[""]
    );
    let every_flag: BTreeSet<String> = helps.values().flatten().cloned().collect();

    let mut unknown = BTreeSet::new();
    let mut checked = 0;
    for file in markdown_files() {
        let text = read(&file);
        let name = file
            .strip_prefix(root())
            .unwrap_or(&file)
            .display()
            .to_string();
        let (blocks, prose) = split_markdown(&text);
        // Commands in shell code blocks (not TOML), continuation lines joined.
        for block in blocks.iter().filter(|b| !b.info.starts_with("toml")) {
            let joined = block.lines.join("\n").replace("\\\n", " ");
            for line in joined.lines() {
                for words in sphlux_commands(line) {
                    checked += check_command(&words, &helps, &name, &mut unknown);
                }
            }
        }
        // Code spans in prose: a command, or a flag of some help (the reference tables).
        for span in prose.iter().flat_map(|l| code_spans(l)) {
            let commands = sphlux_commands(&span);
            if !commands.is_empty() {
                for words in commands {
                    checked += check_command(&words, &helps, &name, &mut unknown);
                }
            } else if span.starts_with("--") || (span.len() == 2 && span.starts_with('-')) {
                // Only the first word: `--out DIR`, `--set key.path=value`.
                let first: Vec<String> = span
                    .split_whitespace()
                    .take(1)
                    .map(str::to_string)
                    .collect();
                for flag in classify(&first).1 {
                    checked += 1;
                    if !every_flag.contains(&flag) {
                        unknown.insert(format!("{name}: no command has {flag}"));
                    }
                }
            }
        }
    }
    assert!(
        checked > 50,
        "checked only {checked} flags: is the parser broken?"
    );
    assert!(
        unknown.is_empty(),
        "flags the docs use that sphlux does not define:\n{}",
        unknown.into_iter().collect::<Vec<_>>().join("\n")
    );
}

#[test]
fn the_readme_names_the_rust_version_of_cargo_toml() {
    let cargo = read(&root().join("Cargo.toml"));
    let version = cargo
        .lines()
        .find_map(|l| {
            let (key, value) = l.split_once('=')?;
            (key.trim() == "rust-version").then(|| value.trim().trim_matches('"').to_string())
        })
        .expect("Cargo.toml has a rust-version");
    let readme = read(&root().join("README.md"));
    assert!(
        readme.contains(&format!("Rust {version} or newer")),
        "README.md must say \"Rust {version} or newer\" (Cargo.toml's rust-version)"
    );
    // Every other mention of a Rust or toolchain version agrees.
    let mut wrong = Vec::new();
    for marker in ["Rust ", "rustup toolchain install ", "rustup default "] {
        for (i, _) in readme.match_indices(marker) {
            let after = &readme[i + marker.len()..];
            let mentioned: String = after
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.')
                .collect();
            let mentioned = mentioned.trim_end_matches('.');
            if !mentioned.is_empty() && mentioned != version {
                wrong.push(format!("{marker}{mentioned}"));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "README.md names other Rust versions than Cargo.toml's {version}: {wrong:?}"
    );
}

/// The scene-file reference ("Every field, with its default") is a scene sphlux loads: a field
/// renamed or removed in the settings makes this fail, not a reader copying the block.
#[test]
fn the_scene_file_reference_loads_as_a_scene() {
    let readme = read(&root().join("README.md"));
    let at = readme
        .find("Every field, with its default:")
        .expect("the README's scene-file reference");
    let start = readme[at..].find("```toml\n").expect("its TOML block") + at + "```toml\n".len();
    let end = readme[start..].find("```").expect("the block's end") + start;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("reference.toml");
    std::fs::write(&file, &readme[start..end]).unwrap();
    if let Err(e) = sphlux::scene::load(file.to_str().unwrap()) {
        panic!("the README's scene-file reference does not load: {e}");
    }
}
