//! Frame ranges and output patterns (issue 16, item 3): `output.frame_start`, `frame_end`,
//! `frame_step` and `pattern`; earlier frames are simulated, not rendered, so a frame's image
//! is the same whichever range renders it; ranges rendered one after another into one folder
//! add up. The binary, end to end, through `--set` (the `--frame-*` flags map onto these).

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::run::sphlux;

/// A headless run of the tiny scene (`frames` frames at 32×32) into `out`, with `sets`.
fn tiny(out: &Path, frames: u32, sets: &[&str]) -> Command {
    let mut c = sphlux();
    c.args([
        "--headless",
        "--scene",
        "tiny",
        "--size",
        "32x32",
        "--frames",
    ])
    .arg(frames.to_string())
    .arg("--out")
    .arg(out);
    for s in sets {
        c.args(["--set", s]);
    }
    c
}

fn ok(mut c: Command) -> Output {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    o
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// File names in `dir` that start with `prefix`, sorted.
fn files(dir: &Path, prefix: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().into_string().unwrap())
        .filter(|n| n.starts_with(prefix))
        .collect();
    v.sort();
    v
}

fn report(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("run.json")).unwrap()).unwrap()
}

fn listed(r: &serde_json::Value) -> Vec<(u64, String)> {
    r["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            (
                f["index"].as_u64().unwrap(),
                f["file"].as_str().unwrap().into(),
            )
        })
        .collect()
}

#[test]
fn a_range_renders_the_bytes_of_the_full_run_and_exports_only_its_frames() {
    let dir = tempfile::tempdir().unwrap();
    let (full, full_vtk) = (dir.path().join("full"), dir.path().join("full_vtk"));
    let mut c = tiny(&full, 5, &[]);
    c.arg("--export").arg(&full_vtk);
    ok(c);
    assert_eq!(files(&full, "frame_").len(), 5);

    // Frames 3 and 4 only: 0–2 are simulated, not rendered.
    let tail = dir.path().join("tail");
    ok(tiny(&tail, 5, &["output.frame_start=3"]));
    assert_eq!(
        files(&tail, "frame_"),
        ["frame_00003.png", "frame_00004.png"]
    );
    // Every second frame of 1..=3, with the particle export.
    let (step, step_vtk) = (dir.path().join("step"), dir.path().join("step_vtk"));
    let mut c = tiny(
        &step,
        5,
        &[
            "output.frame_start=1",
            "output.frame_end=3",
            "output.frame_step=2",
        ],
    );
    c.arg("--export").arg(&step_vtk);
    ok(c);
    assert_eq!(
        files(&step, "frame_"),
        ["frame_00001.png", "frame_00003.png"]
    );
    assert_eq!(
        files(&step_vtk, "particles_"),
        ["particles_00001.vtk", "particles_00003.vtk"]
    );

    for (folder, full_folder) in [(&tail, &full), (&step, &full), (&step_vtk, &full_vtk)] {
        for f in files(folder, "frame_")
            .into_iter()
            .chain(files(folder, "particles_"))
        {
            assert!(
                std::fs::read(folder.join(&f)).unwrap()
                    == std::fs::read(full_folder.join(&f)).unwrap(),
                "{f} of {} differs from the full run's",
                folder.display()
            );
        }
    }

    let r = report(&step);
    assert_eq!(r["planned_frames"], 2);
    assert_eq!(
        (
            &r["frame_start"],
            &r["frame_end"],
            &r["frame_step"],
            &r["path_frames"]
        ),
        (&1.into(), &3.into(), &2.into(), &5.into())
    );
    assert_eq!(
        listed(&r),
        [(1, "frame_00001.png".into()), (3, "frame_00003.png".into())]
    );
    // The skipped frames' solver work is counted with the next rendered frame.
    let steps =
        |r: &serde_json::Value, k: usize| r["frames"][k]["simulation"]["steps"].as_u64().unwrap();
    let full_r = report(&full);
    assert_eq!(steps(&r, 1), steps(&full_r, 2) + steps(&full_r, 3));
}

#[test]
fn the_pattern_names_the_frames_by_their_index() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    ok(tiny(
        &out,
        3,
        &[
            "output.frame_start=2",
            r#"output.pattern="shot_###_beauty.png""#,
        ],
    ));
    assert_eq!(files(&out, "shot_"), ["shot_002_beauty.png"]);
    assert!(files(&out, "frame_").is_empty());
    assert_eq!(listed(&report(&out)), [(2, "shot_002_beauty.png".into())]);
}

#[test]
fn bad_ranges_and_patterns_fail_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (sets, says) in [
        (
            &["output.frame_end=4"][..],
            &["output.frame_end", "4 frames"][..],
        ),
        (
            &["output.frame_start=9"],
            &["output.frame_start", "4 frames"],
        ),
        (
            &["output.frame_start=3", "output.frame_end=2"],
            &["output.frame_end", "frame_start"],
        ),
        (
            &["output.frame_step=0"],
            &["output.frame_step", "at least 1"],
        ),
        (
            &[r#"output.pattern="f/#.png""#],
            &["output.pattern", "separator"],
        ),
        (
            &[r#"output.pattern="f_#.jpg""#],
            &["output.pattern", ".png"],
        ),
        (
            &[r#"output.pattern="f_#_#.png""#],
            &["output.pattern", "one run"],
        ),
    ] {
        let o = tiny(&out, 4, sets).output().unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{sets:?}: {e}");
        for s in says {
            assert!(e.contains(s), "{sets:?}: {s} not in {e}");
        }
        assert!(!out.exists(), "{sets:?}: output written");
    }
}

#[test]
fn ranges_rendered_one_after_another_add_up_and_overwrite_clears_the_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let all: Vec<String> = (0..6).map(|i| format!("frame_{i:05}.png")).collect();
    ok(tiny(&out, 6, &["output.frame_end=2"]));
    let first = std::fs::read(out.join("frame_00001.png")).unwrap();
    ok(tiny(&out, 6, &["output.frame_start=3"]));
    assert_eq!(files(&out, "frame_"), all, "the first range's frames stay");
    let r = report(&out);
    assert_eq!(listed(&r).len(), 3, "run.json lists this run's frames");
    let folder = &r["folders"][out.display().to_string()];
    assert_eq!(folder["kept"].as_array().unwrap().len(), 3, "{folder}");
    assert_eq!(folder["removed"], serde_json::json!([]));
    assert_eq!(std::fs::read(out.join("frame_00001.png")).unwrap(), first);

    // The manifest still knows the first range's frames as sphlux's: a third run over all
    // of them replaces them without --overwrite.
    ok(tiny(&out, 6, &[]));
    assert_eq!(files(&out, "frame_"), all);

    // --overwrite asks for a folder of this run's output alone: stale frames go, a file no
    // sphlux run wrote stays.
    std::fs::write(out.join("frame_00099.png"), "a user's").unwrap();
    let mut c = tiny(&out, 6, &["output.frame_end=1"]);
    c.arg("--overwrite");
    ok(c);
    assert_eq!(
        files(&out, "frame_"),
        ["frame_00000.png", "frame_00001.png", "frame_00099.png"]
    );
}

#[test]
fn the_video_holds_the_rendered_frames_at_fps_over_step() {
    if Command::new("ffprobe").arg("-version").output().is_err() {
        eprintln!("skipped: no ffprobe");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let video = dir.path().join("v.mp4");
    let mut c = tiny(&out, 8, &["output.frame_step=2", "output.fps=30"]);
    c.arg("--video").arg(&video);
    ok(c);
    let probe = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-count_frames",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=nb_read_frames,r_frame_rate",
            "-of",
            "csv=p=0",
        ])
        .arg(&video)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&probe.stdout);
    assert_eq!(text.trim(), "15/1,4", "frame rate, frames: {text}");
}

#[test]
fn a_range_renders_the_bytes_of_the_full_run_in_volume_and_feather_scenes() {
    // The ray caster sizes its buffers on the first frame it draws, the tracer follows the
    // solver: neither may depend on the frames drawn before.
    let dir = tempfile::tempdir().unwrap();
    for (scene, sets) in [
        ("tiny", &[r#"render.mode="volume_surface""#][..]),
        ("feather_gradient", &[][..]),
    ] {
        let run = |name: &str, more: &[&str]| {
            let out = dir.path().join(format!("{scene}_{name}"));
            let mut c = sphlux();
            c.args([
                "--headless",
                "--scene",
                scene,
                "--size",
                "48x32",
                "--frames",
                "3",
            ])
            .arg("--out")
            .arg(&out);
            for s in sets.iter().chain(more) {
                c.args(["--set", s]);
            }
            ok(c);
            std::fs::read(out.join("frame_00002.png")).unwrap()
        };
        assert!(
            run("full", &[]) == run("last", &["output.frame_start=2"]),
            "{scene}: frame 2 differs"
        );
    }
}
