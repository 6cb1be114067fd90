//! The command line, end to end (issue 16, items 1 and 2): the positional scene, implied
//! headless, info flags, completions and man page, each bench's own flags, `compare`, and the
//! exit code of every class of failure.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

mod common;
use common::run::EXPLODING_SCENE;

/// The binary with no display and the default log level, whatever the test machine has.
fn sphlux() -> Command {
    let mut c = common::run::sphlux();
    c.env_remove("RUST_LOG").env_remove("WGPU_ADAPTER_NAME");
    c
}

/// A one-frame headless run of the tiny scene into `out`.
fn tiny(out: &Path) -> Command {
    let mut c = sphlux();
    c.args([
        "--headless",
        "--scene",
        "tiny",
        "--size",
        "64x36",
        "--frames",
        "1",
    ])
    .arg("--out")
    .arg(out);
    c
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Asserts the exit code, showing stderr when it is another.
#[track_caller]
fn assert_code(o: &Output, code: i32) {
    assert_eq!(o.status.code(), Some(code), "stderr:\n{}", stderr(o));
    assert!(!stderr(o).contains("panicked"), "{}", stderr(o));
}

fn frames_in(dir: &Path) -> usize {
    std::fs::read_dir(dir).map_or(0, |rd| {
        rd.flatten()
            .filter(|e| e.file_name().to_string_lossy().ends_with(".png"))
            .count()
    })
}

#[test]
fn success_exits_0_with_the_scene_as_flag_or_positional() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("flag");
    let o = tiny(&out).output().unwrap();
    assert_code(&o, 0);
    assert_eq!(frames_in(&out), 1);

    let out = dir.path().join("positional");
    let o = sphlux()
        .args(["tiny", "--headless", "--size", "64x36", "--frames", "1"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_code(&o, 0);
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(report["scene"], "tiny");

    // Both at once: clap's usage error (2), naming both.
    let o = sphlux()
        .args(["tiny", "--scene", "dye_drop", "--headless"])
        .output()
        .unwrap();
    assert_code(&o, 2);
    assert!(
        stderr(&o).contains("[SCENE]") && stderr(&o).contains("--scene"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn usage_errors_exit_2_and_help_0() {
    for args in [
        &["--no-such-flag"][..],
        &["--size", "3x3"],
        &["bench"],
        &["bench", "sph", "--cpu-lines", "3"],
        &["--frame-step", "0"],
    ] {
        let o = sphlux().args(args).output().unwrap();
        assert_code(&o, 2);
    }
    let o = sphlux().arg("--help").output().unwrap();
    assert_code(&o, 0);
    let help = stdout(&o);
    // The window/headless rule, the headings and the exit-code table.
    for needle in [
        "window when a display is reachable",
        "implied it",
        "Frames and output:",
        "Video:",
        "Window:",
        "GPU:",
        "Info:",
        "Exit codes:",
        "130",
    ] {
        assert!(help.contains(needle), "--help lacks {needle:?}:\n{help}");
    }
    assert_code(&sphlux().arg("--version").output().unwrap(), 0);
}

#[test]
fn bad_input_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");

    let scene = dir.path().join("broken.toml");
    std::fs::write(&scene, "[render]\ncolor_by = \"concentration\"\nglow = 1\n").unwrap();
    let o = sphlux()
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_code(&o, 2);
    assert!(stderr(&o).contains("broken.toml:3:1"), "{}", stderr(&o));

    let o = tiny(&out)
        .args(["--set", "render.nope=1"])
        .output()
        .unwrap();
    assert_code(&o, 2);
    assert!(stderr(&o).contains("render.nope"), "{}", stderr(&o));

    let path = dir.path().join("cam.toml");
    std::fs::write(&path, "[orbit]\ncenter = [0, 0, 0]\nradius = -2.0\n").unwrap();
    let o = tiny(&out).arg("--camera-path").arg(&path).output().unwrap();
    assert_code(&o, 2);
    assert!(stderr(&o).contains("cam.toml:3:1"), "{}", stderr(&o));

    let o = tiny(&out)
        .arg("--camera-path")
        .arg(dir.path().join("missing.toml"))
        .output()
        .unwrap();
    assert_code(&o, 2);
    assert!(!out.exists(), "output written for bad input");
}

#[test]
fn no_matching_gpu_adapter_exits_3() {
    let o = tiny(&tempfile::tempdir().unwrap().path().join("out"))
        .args(["--adapter", "no-such-adapter"])
        .output()
        .unwrap();
    assert_code(&o, 3);
    assert!(stderr(&o).contains("no-such-adapter"), "{}", stderr(&o));
    let o = tiny(&tempfile::tempdir().unwrap().path().join("out"))
        .env("WGPU_ADAPTER_NAME", "no-such-adapter")
        .output()
        .unwrap();
    assert_code(&o, 3);
}

#[test]
fn a_blow_up_exits_4() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("exploding.toml");
    std::fs::write(&scene, EXPLODING_SCENE).unwrap();
    let o = sphlux()
        .arg(&scene)
        .args([
            "--headless",
            "--size",
            "32x32",
            "--fps",
            "10",
            "--frames",
            "40",
        ])
        .arg("--out")
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert_code(&o, 4);
    assert!(stderr(&o).contains("time_step.max"), "{}", stderr(&o));
}

#[test]
fn output_failures_exit_5() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a_file");
    std::fs::write(&file, "not a folder").unwrap();
    let o = tiny(&file).output().unwrap();
    assert_code(&o, 5);
    assert!(stderr(&o).contains("a_file"), "{}", stderr(&o));

    // An export folder that is a file: the VTK write fails.
    let o = tiny(&dir.path().join("out"))
        .arg("--export")
        .arg(&file)
        .output()
        .unwrap();
    assert_code(&o, 5);

    // No ffmpeg on PATH.
    let empty = dir.path().join("empty_bin");
    std::fs::create_dir(&empty).unwrap();
    let o = tiny(&dir.path().join("out2"))
        .arg("--video")
        .arg(dir.path().join("v.mp4"))
        .env("PATH", &empty)
        .output()
        .unwrap();
    assert_code(&o, 5);
    assert!(
        stderr(&o).contains("ffmpeg is not on PATH"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn sigint_exits_130() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut child = sphlux()
        .args(["tiny", "--headless", "--size", "32x32", "--frames", "10000"])
        .arg("--out")
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !out.join("run.json").exists() || frames_in(&out) < 1 {
        assert!(t0.elapsed() < Duration::from_secs(300), "no frame appeared");
        std::thread::sleep(Duration::from_millis(50));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("the run did not stop within 120 s of SIGINT");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_code(&child.wait_with_output().unwrap(), 130);
}

#[test]
fn a_headless_only_flag_implies_headless_with_or_without_a_display() {
    // No display at all, and a display that cannot be reached: either way --out renders
    // headless without trying a window, and says so.
    for display in [None, Some(":4321")] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let mut c = sphlux();
        // The tiny scene has 2 frames of its own.
        c.args(["tiny", "--size", "64x36"]).arg("--out").arg(&out);
        if let Some(d) = display {
            c.env("DISPLAY", d);
        }
        let o = c.output().unwrap();
        assert_code(&o, 0);
        assert!(
            stderr(&o).contains("--out implies --headless"),
            "{display:?}: {}",
            stderr(&o)
        );
        assert!(!stderr(&o).contains("no display"), "{}", stderr(&o));
        assert_eq!(frames_in(&out), 2);
    }
    // -q hides the info line and the progress lines.
    let dir = tempfile::tempdir().unwrap();
    let o = sphlux()
        .args(["tiny", "-q", "--size", "64x36", "--frames", "1", "--out"])
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert_code(&o, 0);
    assert!(!stderr(&o).contains("implies"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("frame 1/1"), "{}", stderr(&o));
}

#[test]
fn window_only_and_headless_only_flags_together_exit_2_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out_flag = out.to_str().unwrap();
    for (args, a, b) in [
        (
            &[
                "--screenshot-after",
                "3",
                "--video",
                "v.mp4",
                "--out",
                out_flag,
            ][..],
            "--screenshot-after",
            "--out",
        ),
        (
            &["--exit", "--screenshot-after", "3", "--ui"],
            "--screenshot-after",
            "--ui",
        ),
        (
            &["--screenshot", "s.png", "--frame-start", "2"],
            "--screenshot",
            "--frame-start",
        ),
        (
            &["--headless", "--screenshot", "s.png"],
            "--screenshot",
            "--headless",
        ),
    ] {
        let o = sphlux().arg("tiny").args(args).output().unwrap();
        assert_code(&o, 2);
        let e = stderr(&o);
        assert!(e.contains(a) && e.contains(b), "{args:?}: {e}");
    }
    assert!(!out.exists());
}

#[test]
fn a_printed_scene_runs_and_list_adapters_marks_the_one_used() {
    let dir = tempfile::tempdir().unwrap();
    let o = sphlux().args(["--print-scene", "tiny"]).output().unwrap();
    assert_code(&o, 0);
    let scene = dir.path().join("my_tiny.toml");
    std::fs::write(&scene, &o.stdout).unwrap();
    let out = dir.path().join("out");
    let o = sphlux()
        .arg(&scene)
        .args(["--headless", "--size", "64x36", "--frames", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_code(&o, 0);
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(
        report["particles"], 216,
        "the printed scene is the built-in one"
    );
    let used = report["adapter"]["name"].as_str().unwrap().to_string();

    let o = sphlux().arg("--list-adapters").output().unwrap();
    assert_code(&o, 0);
    let list = stdout(&o);
    let picked: Vec<&str> = list.lines().filter(|l| l.starts_with("* ")).collect();
    assert!(
        picked.len() == 2 && picked[0].contains(&used),
        "{used} is not the one marked:\n{list}"
    );
    assert!(
        list.contains("backend") && list.contains("driver"),
        "{list}"
    );

    let o = sphlux()
        .args(["--print-scene", "no_such"])
        .output()
        .unwrap();
    assert_code(&o, 2);
    assert!(stderr(&o).contains("tiny"), "names the built-in scenes");
}

#[test]
fn completions_and_man_page_come_from_the_definition() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let o = sphlux().args(["completions", shell]).output().unwrap();
        assert_code(&o, 0);
        assert!(stdout(&o).contains("frame-start"), "{shell}");
    }
    let o = sphlux().arg("man").output().unwrap();
    assert_code(&o, 0);
    let man = stdout(&o);
    assert!(
        man.starts_with(".ie") || man.contains(".TH sphlux"),
        "{man}"
    );
    assert!(man.contains("frame\\-start"), "{man}");
}

#[test]
fn each_bench_lists_only_its_own_flags() {
    let own: [(&str, &[&str]); 3] = [
        (
            "sph",
            &["--particles", "--steps", "--dt-max", "--json", "--set"],
        ),
        (
            "raycast",
            &[
                "--scene", "--frames", "--size", "--images", "--json", "--set",
            ],
        ),
        (
            "feathers",
            &[
                "--scene",
                "--time",
                "--size",
                "--cpu-lines",
                "--json",
                "--set",
            ],
        ),
    ];
    let all = [
        "--particles",
        "--steps",
        "--dt-max",
        "--scene",
        "--frames",
        "--size",
        "--images",
        "--time",
        "--cpu-lines",
    ];
    for (bench, flags) in own {
        let o = sphlux().args(["bench", bench, "--help"]).output().unwrap();
        assert_code(&o, 0);
        let help = stdout(&o);
        for f in all {
            assert_eq!(
                help.contains(&format!("{f} ")),
                flags.contains(&f),
                "bench {bench} --help and {f}:\n{help}"
            );
        }
    }
}

/// A 32×32 test image: a gradient, with a square of `square` in the middle.
fn image(dir: &Path, name: &str, size: u32, square: Option<[u8; 4]>) -> PathBuf {
    let img = image::RgbaImage::from_fn(size, size, |x, y| {
        let mid = (size / 4..3 * size / 4).contains(&x) && (size / 4..3 * size / 4).contains(&y);
        match square {
            Some(c) if mid => image::Rgba(c),
            _ => image::Rgba([(x * 8) as u8, (y * 8) as u8, 128, 255]),
        }
    });
    let path = dir.join(name);
    img.save(&path).unwrap();
    path
}

#[test]
fn compare_passes_equal_images_and_fails_different_ones() {
    let dir = tempfile::tempdir().unwrap();
    let a = image(dir.path(), "a.png", 32, None);
    let same = image(dir.path(), "same.png", 32, None);
    let changed = image(dir.path(), "changed.png", 32, Some([255, 255, 0, 255]));
    let small = image(dir.path(), "small.png", 16, None);

    let o = sphlux().arg("compare").arg(&a).arg(&same).output().unwrap();
    assert_code(&o, 0);
    assert!(
        stdout(&o).contains("mean FLIP error 0.00000") && stdout(&o).contains("0 of 1024"),
        "{}",
        stdout(&o)
    );

    let heat = dir.path().join("heat.png");
    let o = sphlux()
        .arg("compare")
        .arg(&a)
        .arg(&changed)
        .arg("--heatmap")
        .arg(&heat)
        .output()
        .unwrap();
    assert_code(&o, 1);
    assert!(stdout(&o).contains("over --max-mean"), "{}", stdout(&o));
    let map = image::open(&heat).unwrap().to_rgba8();
    assert_eq!(map.dimensions(), (32, 32));
    assert_ne!(
        map.get_pixel(0, 0),
        map.get_pixel(16, 16),
        "the square shows"
    );
    // A loose enough threshold passes it.
    let o = sphlux()
        .arg("compare")
        .arg(&a)
        .arg(&changed)
        .args(["--max-mean", "1"])
        .output()
        .unwrap();
    assert_code(&o, 0);

    let o = sphlux()
        .arg("compare")
        .arg(&a)
        .arg(&small)
        .output()
        .unwrap();
    assert_code(&o, 2);
    assert!(stderr(&o).contains("small.png") && stderr(&o).contains("16x16"));
    let not_png = dir.path().join("not.png");
    std::fs::write(&not_png, "text").unwrap();
    let o = sphlux()
        .arg("compare")
        .arg(&not_png)
        .arg(&a)
        .output()
        .unwrap();
    assert_code(&o, 2);
    assert!(stderr(&o).contains("not.png"), "{}", stderr(&o));
}
