//! Random mutations of the built-in scenes and camera paths, and random `--set` assignments:
//! parsing and validating never panics, and every error names a position or a field.
//! Deterministic (a seeded xorshift), a few thousand cases per test.

use std::panic::{catch_unwind, AssertUnwindSafe};

use sphlux::assets;
use sphlux::settings::{self, apply_override, parse_settings, Settings, SettingsError};

/// xorshift64* (Vigna 2016): small, fast, reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

const NUMBERS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "+nan",
    "-1",
    "0",
    "-0.0",
    "1e30",
    "-1e30",
    "1e-45",
    "4294967296",
    "99999999999999999999",
    "-9223372036854775808",
    "0.5",
    "\"x\"",
    "true",
    "[]",
    "{}",
];

const PUNCTUATION: &[char] = &[
    '[', ']', '{', '}', '=', '"', '.', ',', '\n', '#', ' ', '-', '\'', '\\', 'é',
];

/// Every key spelled in the built-in scenes (to swap one for another).
fn keys() -> Vec<String> {
    let mut keys: Vec<String> = assets::SCENES
        .iter()
        .flat_map(|a| a.text.lines())
        .filter_map(|l| l.split_once('=').map(|(k, _)| k.trim().to_string()))
        .filter(|k| !k.is_empty() && !k.starts_with('#'))
        .collect();
    keys.sort();
    keys.dedup();
    keys
}

/// Char ranges of the numbers in `text`.
fn numbers(text: &[char]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let starts = text[i].is_ascii_digit()
            && (i == 0 || !(text[i - 1].is_alphanumeric() || text[i - 1] == '_'));
        if starts {
            let begin = if i > 0 && text[i - 1] == '-' {
                i - 1
            } else {
                i
            };
            let mut end = i;
            while end < text.len()
                && (text[end].is_ascii_alphanumeric() || ".+-".contains(text[end]))
            {
                end += 1;
            }
            out.push((begin, end));
            i = end;
        } else {
            i += 1;
        }
    }
    out
}

fn line_starts(text: &[char]) -> Vec<usize> {
    std::iter::once(0)
        .chain(
            text.iter()
                .enumerate()
                .filter(|(_, c)| **c == '\n')
                .map(|(i, _)| i + 1),
        )
        .collect()
}

/// One random edit of `text`.
fn mutate(rng: &mut Rng, text: &mut Vec<char>, keys: &[String]) {
    if text.is_empty() {
        text.push(*rng.pick(PUNCTUATION));
        return;
    }
    let at = rng.below(text.len());
    match rng.below(9) {
        0 => {
            text.remove(at);
        }
        1 => {
            let c = text[at];
            text.insert(at, c);
        }
        2 if at + 1 < text.len() => text.swap(at, at + 1),
        3 | 4 => {
            let found = numbers(text);
            if !found.is_empty() {
                let (a, b) = *rng.pick(&found);
                let with: Vec<char> = rng.pick(NUMBERS).chars().collect();
                text.splice(a..b, with);
            }
        }
        5 => {
            let starts = line_starts(text);
            let l = rng.below(starts.len());
            let end = starts.get(l + 1).copied().unwrap_or(text.len());
            text.drain(starts[l]..end);
        }
        6 => {
            // A key swapped for another one.
            let starts = line_starts(text);
            let s = starts[rng.below(starts.len())];
            let line_end = text[s..]
                .iter()
                .position(|&c| c == '\n')
                .map_or(text.len(), |p| s + p);
            if let Some(eq) = text[s..line_end].iter().position(|&c| c == '=') {
                let with: Vec<char> = format!("{} ", rng.pick(keys)).chars().collect();
                text.splice(s..s + eq, with);
            }
        }
        7 => text.truncate(at),
        _ => text.insert(at, *rng.pick(PUNCTUATION)),
    }
}

/// Whether `e` says where: a line and column, or a field (`--set` errors quote the path they
/// were setting or the assignment's own syntax).
fn names_where(e: &SettingsError) -> bool {
    match e {
        SettingsError::Invalid { pos, field, .. } => pos.is_some() || field.is_some(),
        SettingsError::Override { message, .. } => {
            message.contains('`')
                || message.contains("expected key.path=value")
                || message.contains("the key path is empty")
        }
        SettingsError::Io { .. } | SettingsError::UnknownScene { .. } => false,
    }
}

fn mutants(seed: u64, per_text: usize, texts: &[&str], mut check: impl FnMut(&str)) -> usize {
    let keys = keys();
    let mut rng = Rng(seed);
    let mut n = 0;
    for text in texts {
        let original: Vec<char> = text.chars().collect();
        for _ in 0..per_text {
            let mut t = original.clone();
            for _ in 0..1 + rng.below(3) {
                mutate(&mut rng, &mut t, &keys);
            }
            let t: String = t.into_iter().collect();
            check(&t);
            n += 1;
        }
    }
    n
}

/// Mutants per built-in scene (16 scenes).
const PER_SCENE: usize = 300;

#[test]
fn mutated_scenes_never_panic_and_every_error_says_where() {
    let texts: Vec<&str> = assets::SCENES.iter().map(|a| a.text).collect();
    let mut refused = 0;
    let n = mutants(0x5eed_0015, PER_SCENE, &texts, |t| {
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            parse_settings(t, "fuzz.toml", "fuzz").map(|s| {
                // What a front end asks of a valid tree before sampling it.
                let _ = s.warnings();
                let _ = s.lattice_points_estimate();
                let _ = sphlux::scene::scene_bounds(&s);
            })
        }));
        match outcome {
            Err(_) => panic!("panicked on:\n{t}"),
            Ok(Err(e)) => {
                assert!(names_where(&e), "no position or field: {e}\n--- on:\n{t}");
                if std::env::var_os("FUZZ_SHOW").is_some() {
                    eprintln!("{}", e.to_string().lines().next().unwrap_or(""));
                }
                refused += 1;
            }
            Ok(Ok(())) => {}
        }
    });
    assert_eq!(n, PER_SCENE * texts.len());
    // Most mutations break something; the test would pass vacuously if none did.
    assert!(refused > n / 3, "{refused} of {n}");
}

#[test]
fn mutated_camera_paths_never_panic_and_every_error_says_where() {
    let texts: Vec<&str> = assets::CAMERA_PATHS.iter().map(|a| a.text).collect();
    let mut refused = 0;
    let n = mutants(0xca4e_0015, 500, &texts, |t| {
        match catch_unwind(|| settings::load_camera_path_file(t, "fuzz.toml")) {
            Err(_) => panic!("panicked on:\n{t}"),
            Ok(Err(e)) => {
                assert!(names_where(&e), "no position or field: {e}\n--- on:\n{t}");
                refused += 1;
            }
            Ok(Ok(path)) => {
                let _ = path.camera_at(0.5 * path.duration());
            }
        }
    });
    assert!(refused > n / 3, "{refused} of {n}");
}

/// Dotted paths of every value and table in `tree` (array entries by index).
fn all_paths(tree: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    if !prefix.is_empty() {
        out.push(prefix.to_string());
    }
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match tree {
        toml::Value::Table(t) => t.iter().for_each(|(k, v)| all_paths(v, &join(k), out)),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, v)| all_paths(v, &join(&i.to_string()), out)),
        _ => {}
    }
}

#[test]
fn random_overrides_never_panic_and_every_error_says_where() {
    const VALUES: &[&str] = &[
        "nan",
        "inf",
        "-inf",
        "-1",
        "0",
        "1",
        "1e30",
        "1e-30",
        "99999999999999999999",
        "4294967296",
        "\"bogus\"",
        "bogus",
        "true",
        "[]",
        "[1, 2]",
        "[nan, 0, 0]",
        "[0, 0, 0]",
        "{}",
        "{ kind = \"box\" }",
        "{ kind = \"sphere\", center = [0, 0, 0], radius = 1e30 }",
        "",
        "=",
        "[[",
    ];
    let mut rng = Rng(0x5e7_0015);
    let mut refused = 0;
    let mut n = 0;
    for a in assets::SCENES {
        let base: Settings = parse_settings(a.text, a.path, "s").unwrap();
        let mut paths = Vec::new();
        all_paths(&toml::Value::try_from(&base).unwrap(), "", &mut paths);
        for _ in 0..150 {
            let mut key = rng.pick(&paths).clone();
            match rng.below(6) {
                0 => key.push_str(".0"),
                1 => key.push_str(".x"),
                2 => key = key.replace(".0", ".300"),
                3 => key.push('.'),
                _ => {}
            }
            let assignment = format!("{key}={}", rng.pick(VALUES));
            match catch_unwind(|| apply_override(&base, &assignment)) {
                Err(_) => panic!("panicked on --set {assignment}"),
                Ok(Err(e)) => {
                    assert!(names_where(&e), "--set {assignment}: {e}");
                    refused += 1;
                }
                Ok(Ok(s)) => {
                    let _ = s.warnings();
                }
            }
            n += 1;
        }
    }
    assert!(refused > n / 3, "{refused} of {n}");
}
