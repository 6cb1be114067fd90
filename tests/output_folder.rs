//! An output folder belongs to one run at a time, a run replaces only what a sphlux run wrote
//! and deletes nothing it does not write unless `--overwrite` asks, and every way a run ends
//! leaves a `run.json` that says how, with its exit code (issue 15, items 2–4 and the ffmpeg
//! messages of item 9; issue 16, items 3 and 4). The binary, end to end.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

mod common;
use common::run::{sphlux, EXPLODING_SCENE};

/// A small headless run of the tiny scene into `out`.
fn tiny(out: &Path, frames: u32) -> Command {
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
    c
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

fn report(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("run.json")).unwrap()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// No temporary file and no lock stays after a run, however it ended.
fn assert_clean(dir: &Path) {
    for n in names(dir) {
        assert!(!n.contains(".tmp"), "{n} left in {}", dir.display());
        assert_ne!(n, ".sphlux.lock", "the lock stays in {}", dir.display());
    }
}

#[test]
fn a_folder_in_use_is_refused_and_a_dead_runs_lock_is_taken_over() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    // A live process holds the lock (as a running sphlux would).
    let mut holder = Command::new("sleep").arg("60").spawn().unwrap();
    std::fs::write(out.join(".sphlux.lock"), format!("{}\n", holder.id())).unwrap();
    let o = tiny(&out, 1).output().unwrap();
    let _ = holder.kill();
    let _ = holder.wait();
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("in use by another sphlux run")
            && stderr(&o).contains(&holder.id().to_string()),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        names(&out),
        [".sphlux.lock"],
        "a refused run writes nothing"
    );

    // The holder is gone now: its lock is stale and taken over.
    let o = tiny(&out, 1).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("no longer running"), "{}", stderr(&o));
    assert_clean(&out);
    assert_eq!(report(&out)["status"]["state"], "complete");
}

#[test]
fn files_no_sphlux_run_wrote_are_neither_deleted_nor_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    // A user's files: a frame-like name the run would write, one it would not, its own
    // run.json, and temporary files of a killed run (pid above the kernel's limit).
    std::fs::write(out.join("frame_00000.png"), "mine").unwrap();
    std::fs::write(out.join("frame_99999.png"), "not even a png").unwrap();
    std::fs::write(out.join("run.json"), "my notes").unwrap();
    std::fs::write(out.join(".frame_00001.png.tmp4194399"), "half").unwrap();
    std::fs::write(out.join(".v.mp4.tmp4194399.mp4"), "half").unwrap();

    let o = tiny(&out, 2).output().unwrap();
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("frame_00000.png") && e.contains("run.json") && e.contains("--overwrite"),
        "{e}"
    );
    assert_eq!(std::fs::read(out.join("frame_00000.png")).unwrap(), b"mine");
    assert_eq!(std::fs::read(out.join("run.json")).unwrap(), b"my notes");

    let o = tiny(&out, 2).arg("--overwrite").output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("frame_99999.png"),
        "the left file is reported: {e}"
    );
    assert_eq!(
        std::fs::read(out.join("frame_99999.png")).unwrap(),
        b"not even a png",
        "a file no run wrote stays"
    );
    assert_clean(&out);
    let r = report(&out);
    let folder = &r["folders"][out.display().to_string()];
    assert_eq!(
        folder["left"],
        serde_json::json!(["frame_99999.png"]),
        "{r}"
    );
    assert_eq!(
        folder["temporary_removed"].as_array().unwrap().len(),
        2,
        "{r}"
    );
    assert_eq!(
        folder["overwritten"],
        serde_json::json!(["frame_00000.png", "run.json"])
    );

    // A shorter run after it replaces the longer one's first frame without --overwrite (it is
    // a sphlux run's), and keeps its second: this run does not write it.
    let second = std::fs::read(out.join("frame_00001.png")).unwrap();
    let o = tiny(&out, 1).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        names(&out),
        [
            ".sphlux-manifest.json",
            "frame_00000.png",
            "frame_00001.png",
            "frame_99999.png",
            "run.json",
            "scene.toml"
        ]
    );
    assert_eq!(std::fs::read(out.join("frame_00001.png")).unwrap(), second);
    let r = report(&out);
    assert_eq!(
        r["folders"][out.display().to_string()]["kept"],
        serde_json::json!(["frame_00001.png"]),
        "{r}"
    );
}

#[test]
fn a_shorter_export_keeps_the_longer_runs_files_unless_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let (out, vtk) = (dir.path().join("out"), dir.path().join("vtk"));
    std::fs::create_dir_all(&vtk).unwrap();
    std::fs::write(vtk.join("particles_00007.vtk"), "a user's").unwrap();
    let run = |frames: u32, overwrite: bool| {
        let mut c = tiny(&out, frames);
        c.arg("--export").arg(&vtk);
        if overwrite {
            c.arg("--overwrite");
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let three = [
        ".sphlux-manifest.json",
        "particles_00000.vtk",
        "particles_00001.vtk",
        "particles_00002.vtk",
        "particles_00007.vtk",
    ];
    run(3, false);
    assert_eq!(names(&vtk), three);
    run(1, false);
    assert_eq!(names(&vtk), three, "files this run does not write stay");
    // --overwrite: the earlier runs' files go; the user's file stays.
    run(1, true);
    assert_eq!(
        names(&vtk),
        [
            ".sphlux-manifest.json",
            "particles_00000.vtk",
            "particles_00007.vtk"
        ]
    );
    assert_clean(&vtk);
}

#[test]
fn a_failed_run_replaces_only_the_frames_it_wrote_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // An earlier, complete run of 6 frames in the folder.
    let o = tiny(&out, 6).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let scene = dir.path().join("exploding.toml");
    std::fs::write(&scene, EXPLODING_SCENE).unwrap();
    let o = sphlux()
        .args([
            "--headless",
            "--size",
            "32x32",
            "--fps",
            "10",
            "--frames",
            "40",
            "--scene",
        ])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    // The simulation stopped: exit code 4, in run.json too.
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    let r = report(&out);
    assert_eq!(r["status"]["state"], "failed", "{r}");
    assert_eq!(r["exit_code"], 4, "{r}");
    assert!(r["ended_utc"].is_string(), "{r}");
    let message = r["status"]["message"].as_str().unwrap();
    assert!(message.contains("time_step.max"), "{message}");
    assert!(stderr(&o).contains(message.lines().next().unwrap()));
    // run.json lists this run's frames; the earlier run's frames it did not reach stay (a
    // run deletes nothing it does not write).
    let frames: Vec<String> = names(&out)
        .into_iter()
        .filter(|n| n.starts_with("frame_"))
        .collect();
    let listed: Vec<String> = r["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["file"].as_str().unwrap().to_string())
        .collect();
    assert!(listed.len() < 40);
    let expected: Vec<String> = (0..listed.len().max(6))
        .map(|i| format!("frame_{i:05}.png"))
        .collect();
    assert_eq!(frames, expected);
    assert_eq!(listed, expected[..listed.len()]);
    assert_eq!(r["planned_frames"], 40);
    assert_clean(&out);
}

/// Waits until `path` exists (or panics after `limit`).
fn wait_for(path: &Path, limit: Duration) {
    let t0 = Instant::now();
    while !path.exists() {
        assert!(t0.elapsed() < limit, "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// How an interrupted run encodes video.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Video {
    None,
    /// The real ffmpeg.
    Ffmpeg,
    /// An "encoder" that dies at once on the signal: its pipe breaks mid-frame.
    DiesOnSignal,
}

/// A long run interrupted by `signal`, `times` times, after its second frame; with `--video`
/// into the output folder when `video` is not `None`, and then the signal goes to the whole
/// process group (ffmpeg too), as a terminal's Ctrl+C does.
fn interrupt_run(signal: &str, times: u32, video: Video) -> (PathBuf, Output, tempfile::TempDir) {
    use std::os::unix::process::CommandExt;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut c = tiny(&out, 10_000);
    if video != Video::None {
        c.arg("--video").arg(out.join("v.mp4")).process_group(0);
    }
    if video == Video::DiesOnSignal {
        c.env(
            "PATH",
            fake_ffmpeg(dir.path(), "exec cat >/dev/null", false),
        );
    }
    let video = video != Video::None;
    let child = c.stderr(std::process::Stdio::piped()).spawn().unwrap();
    wait_for(&out.join("frame_00001.png"), Duration::from_secs(300));
    let target = if video {
        format!("-{}", child.id())
    } else {
        child.id().to_string()
    };
    for _ in 0..times {
        let status = Command::new("kill")
            .args([signal, "--", &target])
            .status()
            .unwrap();
        assert!(status.success());
    }
    // A run that ignores the signal is killed and fails the test, rather than hanging it.
    let t0 = Instant::now();
    let mut child = child;
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("the run did not stop within 120 s of {signal}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let o = child.wait_with_output().unwrap();
    (out, o, dir)
}

#[test]
fn sigint_and_sigterm_stop_the_run_with_a_record() {
    // Once: stop after the frame; twice: stop at once, from the signal handler's thread.
    for (signal, times, video) in [
        ("-INT", 1, Video::None),
        ("-TERM", 1, Video::None),
        ("-INT", 2, Video::None),
        ("-INT", 1, Video::Ffmpeg),
        // The encoder's failure on the way out is the signal's doing: still "interrupted".
        ("-INT", 1, Video::DiesOnSignal),
    ] {
        let (out, o, _dir) = interrupt_run(signal, times, video);
        assert_eq!(o.status.code(), Some(130), "{signal}: {}", stderr(&o));
        let r = report(&out);
        assert_eq!(r["status"]["state"], "interrupted", "{signal}: {r}");
        assert_eq!(r["exit_code"], 130, "{signal}: {r}");
        assert!(
            r["status"]["message"]
                .as_str()
                .is_some_and(|m| m.contains("interrupted") && m.contains("of 10000 frames")),
            "{signal}: {r}"
        );
        assert!(
            r["started_utc"].as_str().unwrap() <= r["ended_utc"].as_str().unwrap(),
            "{r}"
        );
        // An unfinished video is no video.
        assert!(!out.join("v.mp4").exists(), "{signal}");
        let written = r["frames"].as_array().unwrap().len();
        assert!(written < 10_000);
        if times == 1 {
            assert!(written >= 2, "{written}");
        }
        let frames = names(&out)
            .into_iter()
            .filter(|n| n.starts_with("frame_"))
            .count();
        if times == 1 {
            assert_eq!(frames, written, "run.json lists every frame written");
        } else {
            // The last record may be up to a second behind.
            assert!(frames >= written, "{frames} frames, {written} listed");
        }
        assert_clean(&out);
    }
}

/// A directory with a fake `ffmpeg` that runs `script` (after `-version`, which succeeds unless
/// `broken`).
fn fake_ffmpeg(dir: &Path, script: &str, broken: bool) -> String {
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let version = if broken {
        "echo 'libavcodec.so.59: cannot open shared object file' >&2; exit 127"
    } else {
        "echo 'ffmpeg version fake'; exit 0"
    };
    let path = bin.join("ffmpeg");
    std::fs::write(
        &path,
        // `-encoders`: the encoder check before a run looks for libx264 there.
        format!(
            "#!/bin/sh\nif [ \"$1\" = -version ]; then {version}; fi\n\
             case \"$*\" in *-encoders*) echo ' V....D libx264   H.264'; exit 0;; esac\n{script}\n"
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    )
}

#[test]
fn ffmpeg_failing_mid_run_is_shown_in_its_own_words_and_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let video = out.join("v.mp4");
    // It reads one frame's worth (32×32 RGBA), then dies as an encoder out of disk would.
    let path = fake_ffmpeg(
        dir.path(),
        "head -c 4096 >/dev/null; echo 'Error writing trailer: No space left on device' >&2; exit 1",
        false,
    );
    let o = tiny(&out, 200)
        .arg("--video")
        .arg(&video)
        .env("PATH", &path)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("No space left on device"),
        "ffmpeg's message is shown: {}",
        stderr(&o)
    );
    let r = report(&out);
    assert_eq!(r["status"]["state"], "failed");
    assert_eq!(r["exit_code"], 5, "{r}");
    assert!(r["status"]["message"]
        .as_str()
        .unwrap()
        .contains("No space left on device"));
    assert!(!video.exists());
    assert_clean(&out);

    // A broken ffmpeg is not called missing.
    let path = fake_ffmpeg(dir.path(), "exit 1", true);
    let o = tiny(&dir.path().join("out2"), 1)
        .arg("--video")
        .arg(dir.path().join("w.mp4"))
        .env("PATH", &path)
        .output()
        .unwrap();
    // Refused before the run: an encoder failure (5).
    assert_eq!(o.status.code(), Some(5));
    let e = stderr(&o);
    assert!(
        e.contains("does not run") && e.contains("cannot open shared object"),
        "{e}"
    );
    assert!(!e.contains("not on PATH"), "{e}");
}

/// Unmounts a tmpfs when dropped.
struct Mount(PathBuf);
impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_still_leaves_a_record_of_the_failure() {
    // A 200 KiB tmpfs fills after a dozen frames. Mounting needs root (as in CI); elsewhere
    // the test says so and checks nothing.
    let dir = tempfile::tempdir().unwrap();
    let disk = dir.path().join("disk");
    std::fs::create_dir_all(&disk).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=200k", "tmpfs"])
        .arg(&disk)
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("skipped: cannot mount a small tmpfs here (needs root)");
        return;
    }
    let _mount = Mount(disk.clone());
    let out = disk.join("out");
    let o = sphlux()
        .args([
            "--headless",
            "--scene",
            "tiny",
            "--size",
            "128x128",
            "--frames",
            "500",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("No space left on device"), "{e}");
    assert_eq!(e.matches("No space left").count(), 1, "said once: {e}");
    let r = report(&out);
    assert_eq!(r["status"]["state"], "failed", "{r}");
    let frames = names(&out)
        .into_iter()
        .filter(|n| n.starts_with("frame_"))
        .count();
    assert!(frames > 0);
    assert_eq!(r["frames"].as_array().unwrap().len(), frames);
    assert_clean(&out);
    assert!(!out.join(".sphlux-reserve").exists());
}
