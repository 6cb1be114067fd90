//! Provenance (issue 16, item 4): `run.json` says when, from which commit and with which exit
//! status a run ran, and `scene.toml` beside it (or `run.json` itself) replays the run bit for
//! bit from any working directory. The binary, end to end.

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::run::sphlux;

fn ok(c: &mut Command) -> Output {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn report(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("run.json")).unwrap()).unwrap()
}

/// `2026-12-17T21:38:52Z` as seconds since 1970, checking the shape on the way.
fn utc_seconds(s: &str) -> i64 {
    let b = s.as_bytes();
    assert_eq!(b.len(), 20, "{s}");
    for (i, c) in [
        (4, b'-'),
        (7, b'-'),
        (10, b'T'),
        (13, b':'),
        (16, b':'),
        (19, b'Z'),
    ] {
        assert_eq!(b[i], c, "{s}");
    }
    let n = |r: std::ops::Range<usize>| s[r].parse::<i64>().unwrap();
    let (y, m, d) = (n(0..4), n(5..7), n(8..10));
    // Days since 1970 by counting (the test's own, slow way).
    let leap = |y: i64| (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    let month_days = [31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
    let mut days: i64 = (1970..y).map(|y| if leap(y) { 366 } else { 365 }).sum();
    days += (1..m)
        .map(|k| month_days[(k - 1) as usize] + i64::from(k == 2 && leap(y)))
        .sum::<i64>();
    days += d - 1;
    days * 86_400 + n(11..13) * 3600 + n(14..16) * 60 + n(17..19)
}

#[test]
fn run_json_says_when_from_which_commit_and_how_it_ended() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let before = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs() as i64;
    ok(sphlux()
        .args([
            "--headless",
            "--scene",
            "tiny",
            "--size",
            "32x32",
            "--frames",
            "2",
        ])
        .arg("--out")
        .arg(&out));
    let after = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs() as i64;
    let r = report(&out);
    assert_eq!(r["status"]["state"], "complete", "{r}");
    assert_eq!(r["exit_code"], 0);
    let started = utc_seconds(r["started_utc"].as_str().unwrap());
    let ended = utc_seconds(r["ended_utc"].as_str().unwrap());
    assert!(
        before <= started && started <= ended && ended <= after,
        "{r}"
    );
    assert_eq!(started, r["started_unix_s"].as_i64().unwrap());
    assert!(r["command_line"]
        .as_array()
        .unwrap()
        .iter()
        .any(|a| a == "--headless"));

    // Built in a checkout: the commit is the checkout's (the build reruns when HEAD moves).
    let head = Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output();
    match head {
        Ok(h) if h.status.success() => {
            let head = String::from_utf8_lossy(&h.stdout).trim().to_string();
            let commit = r["git_commit"].as_str().unwrap_or_else(|| panic!("{r}"));
            assert!(
                commit == head || commit == format!("{head}-dirty"),
                "{commit} is not HEAD {head}"
            );
        }
        _ => assert!(r["git_commit"].is_null(), "{r}"),
    }
}

#[test]
fn scene_toml_and_run_json_replay_the_run_bit_for_bit_from_anywhere() {
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("work");
    std::fs::create_dir_all(&work).unwrap();
    // A camera path file given relative to the working directory, and overrides.
    std::fs::write(
        work.join("cam.toml"),
        "[orbit]\ncenter = [0.06, 0.05, 0.06]\nradius = 0.45\nelevation_deg = 20.0\nturns = 0.3\nduration = 1.0\n",
    )
    .unwrap();
    ok(sphlux()
        .current_dir(&work)
        .args([
            "--headless",
            "--scene",
            "tiny",
            "--size",
            "48x32",
            "--frames",
            "2",
        ])
        .args(["--camera-path", "cam.toml", "--out", "out"])
        .args([
            "--set",
            "render.colormap=inferno",
            "--set",
            "output.fps=12.5",
        ]));
    let out = work.join("out");
    let scene = out.join("scene.toml");
    let text = std::fs::read_to_string(&scene).unwrap();
    assert!(
        text.contains("name = \"tiny\"") && text.contains("[camera.orbit]"),
        "{text}"
    );
    assert!(
        !text.contains("cam.toml\""),
        "the camera path is inlined: {text}"
    );
    let frames = ["frame_00000.png", "frame_00001.png"];
    let same = |other: &Path| {
        for f in frames {
            assert!(
                std::fs::read(out.join(f)).unwrap() == std::fs::read(other.join(f)).unwrap(),
                "{f} of {} differs",
                other.display()
            );
        }
    };

    // From elsewhere, the camera file out of reach: scene.toml replays the run.
    let elsewhere = dir.path().join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    ok(sphlux()
        .current_dir(&elsewhere)
        .arg("--headless")
        .arg("--scene")
        .arg(&scene)
        .args(["--out", "replay"]));
    same(&elsewhere.join("replay"));
    let replayed = report(&elsewhere.join("replay"));
    assert_eq!(replayed["settings"]["render"]["colormap"], "inferno");
    assert_eq!(replayed["planned_frames"], 2);

    // And run.json given as the scene.
    ok(sphlux()
        .current_dir(&elsewhere)
        .arg("--headless")
        .arg("--scene")
        .arg(out.join("run.json"))
        .args(["--out", "from_json"]));
    same(&elsewhere.join("from_json"));

    // scene.toml is listed as sphlux's: the next run into the folder replaces it.
    let manifest = std::fs::read_to_string(out.join(".sphlux-manifest.json")).unwrap();
    assert!(manifest.contains("\"scene.toml\""), "{manifest}");
}

#[test]
fn a_run_without_a_usable_adapter_is_recorded_with_exit_code_3() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = sphlux()
        .args([
            "--headless",
            "--scene",
            "tiny",
            "--size",
            "32x32",
            "--frames",
            "2",
        ])
        .args(["--adapter", "no adapter is called this"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r = report(&out);
    assert_eq!(r["status"]["state"], "failed", "{r}");
    assert!(
        r["status"]["message"]
            .as_str()
            .unwrap()
            .contains("no adapter is called this"),
        "{r}"
    );
    assert_eq!(r["exit_code"], 3);
    assert!(r["adapter"].is_null() && r["ended_utc"].is_string(), "{r}");
    // The scene file is there to try the run again on another machine.
    assert!(out.join("scene.toml").is_file());
    assert!(!out.join(".sphlux.lock").exists());
}
