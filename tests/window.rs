//! The real window under Xvfb on the software GPU, and headless MP4 output through ffmpeg.
//! `.ci/run` installs xvfb and ffmpeg; where they are missing these tests fail and say so.

use std::path::Path;
use std::process::Command;

fn have(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Share of pixels in `region` (x0, y0, x1, y1) that `pred` holds for.
fn share(
    img: &image::RgbaImage,
    region: (u32, u32, u32, u32),
    pred: impl Fn([u8; 3]) -> bool,
) -> f32 {
    let (x0, y0, x1, y1) = region;
    let mut n = 0;
    let mut hit = 0;
    for y in y0..y1.min(img.height()) {
        for x in x0..x1.min(img.width()) {
            let p = img.get_pixel(x, y).0;
            n += 1;
            hit += pred([p[0], p[1], p[2]]) as u32;
        }
    }
    hit as f32 / n.max(1) as f32
}

/// Saturated colour (the colour map), not the grey of background, outlines or panels.
fn colourful(p: [u8; 3]) -> bool {
    let max = *p.iter().max().unwrap() as i32;
    let min = *p.iter().min().unwrap() as i32;
    max - min > 60
}

#[test]
fn window_under_xvfb_shows_panels_and_fluid() {
    window_screenshot(1.0);
}

/// At half render scale the scene is rendered smaller and scaled up under sharp panels.
#[test]
fn window_at_half_render_scale() {
    window_screenshot(0.5);
}

fn window_screenshot(render_scale: f32) {
    assert!(
        have("xvfb-run"),
        "xvfb-run is missing: apt-get install -y xvfb xauth (.ci/run does)"
    );
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("window.png");
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x720x24"])
        .arg(env!("CARGO_BIN_EXE_sphlux"))
        .args([
            "--scene",
            "dye_drop",
            "--size",
            "1024x576",
            "--set",
            "view.playing=false",
        ])
        .arg("--set")
        .arg(format!(
            "view.capture_dir={:?}",
            dir.path().to_string_lossy()
        ))
        .arg("--set")
        .arg(format!("view.render_scale={render_scale}"))
        .args(["--screenshot-after", "5", "--exit", "--screenshot"])
        .arg(&shot)
        .current_dir(dir.path())
        .env("SPHLUX_CONFIG_DIR", dir.path().join("config"))
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the window run failed:\n{log}");
    let img = image::open(&shot)
        .unwrap_or_else(|e| panic!("no screenshot at {} ({e}):\n{log}", shot.display()))
        .to_rgba8();
    assert_eq!(
        (img.width(), img.height()),
        (1024, 576),
        "the window has the --size"
    );
    // The panel: egui's dark grey fill with light text on the left.
    let panel = (0, 0, 280, 576);
    // egui's dark panel fill is (27, 27, 27); the scene background is (20, 23, 28).
    let fill = |p: [u8; 3]| p.iter().all(|&c| (26..=28).contains(&c));
    let grey = share(&img, panel, fill);
    let grey_in_view = share(&img, (340, 0, 1024, 576), fill);
    assert!(
        grey_in_view < 0.05,
        "the panel fill covers the view ({grey_in_view:.2})"
    );
    let text = share(&img, panel, |p| p.iter().all(|&c| c > 150));
    assert!(
        grey > 0.5,
        "no panel fill on the left ({grey:.2} of its pixels)"
    );
    assert!(
        text > 0.005,
        "no panel text on the left ({text:.4} of its pixels)"
    );
    // The fluid: colour-mapped particles in the view right of the panel.
    let view = (340, 0, 1024, 576);
    let fluid = share(&img, view, colourful);
    assert!(
        fluid > 0.02,
        "no fluid in the view ({fluid:.4} of its pixels colourful)"
    );
    // The window remembers its size for the next run (in SPHLUX_CONFIG_DIR, not the home).
    let memory = std::fs::read_to_string(dir.path().join("config/window.json"))
        .unwrap_or_else(|e| panic!("no remembered window state ({e}):\n{log}"));
    let memory: serde_json::Value = serde_json::from_str(&memory).unwrap();
    assert_eq!(
        memory["window"]["size"],
        serde_json::json!([1024, 576]),
        "{memory}"
    );
    // The panels say what they show.
    assert!(
        log.contains("screenshot saved"),
        "no screenshot message:\n{log}"
    );
}

#[test]
fn headless_video_is_a_playable_mp4() {
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("demo.mp4");
    let out = Command::new(env!("CARGO_BIN_EXE_sphlux"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .args([
            "--headless",
            "--scene",
            "tiny",
            "--frames",
            "6",
            "--size",
            "95x64",
            "--ui",
        ])
        .arg("--out")
        .arg(dir.path().join("frames"))
        .arg("--video")
        .arg(&video)
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    if !have("ffmpeg") {
        // Without ffmpeg: a clear error and no half-written output.
        assert!(
            !out.status.success(),
            "--video without ffmpeg succeeded:\n{log}"
        );
        assert!(
            log.contains("ffmpeg is not on PATH"),
            "unclear message:\n{log}"
        );
        assert!(!Path::new(&video).exists());
        panic!(
            "ffmpeg is missing: apt-get install -y ffmpeg (.ci/run does); checked the error only"
        );
    }
    assert!(out.status.success(), "--video failed:\n{log}");
    // ffprobe decodes every frame: the file plays.
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=codec_name,width,height,nb_read_frames",
        ])
        .args(["-of", "default=noprint_wrappers=1"])
        .arg(&video)
        .output()
        .unwrap();
    let info = String::from_utf8_lossy(&probe.stdout);
    assert!(
        probe.status.success(),
        "ffprobe rejects the video: {}",
        String::from_utf8_lossy(&probe.stderr)
    );
    assert!(info.contains("codec_name=h264"), "{info}");
    assert!(
        info.contains("width=96") && info.contains("height=64"),
        "odd widths are padded to even: {info}"
    );
    assert!(info.contains("nb_read_frames=6"), "{info}");
    // No temporary files left beside it.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
}

/// Runs `sphlux --headless` on `tiny` into `DIR/NAME.mp4` with `--set` overrides and returns
/// ffprobe's `key=value` lines for the video stream.
fn probe_video(dir: &Path, name: &str, sets: &[&str]) -> String {
    assert!(
        have("ffmpeg"),
        "ffmpeg is missing: apt-get install -y ffmpeg (.ci/run does)"
    );
    let video = dir.join(format!("{name}.mp4"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sphlux"));
    cmd.env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .args([
            "--headless",
            "--scene",
            "tiny",
            "--frames",
            "3",
            "--size",
            "64x48",
        ])
        .arg("--out")
        .arg(dir.join(format!("{name}_frames")))
        .arg("--video")
        .arg(&video);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let out = cmd.output().unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{sets:?} failed:\n{log}");
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=codec_name,codec_tag_string,pix_fmt,profile,nb_read_frames",
        ])
        .args(["-of", "default=noprint_wrappers=1"])
        .arg(&video)
        .output()
        .unwrap();
    assert!(
        probe.status.success(),
        "ffprobe rejects {name}: {}",
        String::from_utf8_lossy(&probe.stderr)
    );
    String::from_utf8_lossy(&probe.stdout).into_owned()
}

/// `output.video`: HEVC tagged hvc1 (QuickTime plays only that tag), lossless H.264 in full
/// 4:4:4 colour, and the yuv444 option on plain libx264.
#[test]
fn video_codecs_probe_as_asked() {
    let dir = tempfile::tempdir().unwrap();
    let hevc = probe_video(dir.path(), "hevc", &["output.video.codec=\"libx265\""]);
    for want in [
        "codec_name=hevc",
        "codec_tag_string=hvc1",
        "pix_fmt=yuv420p",
        "nb_read_frames=3",
    ] {
        assert!(hevc.contains(want), "libx265: {want} missing in\n{hevc}");
    }
    let lossless = probe_video(dir.path(), "lossless", &["output.video.codec=\"lossless\""]);
    for want in [
        "codec_name=h264",
        "pix_fmt=yuv444p",
        "profile=High 4:4:4 Predictive",
    ] {
        assert!(
            lossless.contains(want),
            "lossless: {want} missing in\n{lossless}"
        );
    }
    let full = probe_video(
        dir.path(),
        "yuv444",
        &["output.video.yuv444=true", "output.video.crf=30"],
    );
    for want in ["codec_name=h264", "pix_fmt=yuv444p"] {
        assert!(full.contains(want), "yuv444: {want} missing in\n{full}");
    }
}

/// Runs the window under Xvfb on `tiny` with `config` as SPHLUX_CONFIG_DIR until its first
/// screenshot; returns the screenshot's size and the log.
fn window_size_with_memory(dir: &Path, config: &Path) -> ((u32, u32), String) {
    assert!(
        have("xvfb-run"),
        "xvfb-run is missing: apt-get install -y xvfb xauth (.ci/run does)"
    );
    let shot = dir.join("shot.png");
    let _ = std::fs::remove_file(&shot);
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x720x24"])
        .arg(env!("CARGO_BIN_EXE_sphlux"))
        .args(["--scene", "tiny", "--set", "view.playing=false"])
        .args(["--screenshot-after", "2", "--exit", "--screenshot"])
        .arg(&shot)
        .env("SPHLUX_CONFIG_DIR", config)
        .current_dir(dir)
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "the window run failed:\n{log}");
    let img = image::open(&shot).unwrap_or_else(|e| panic!("no screenshot ({e}):\n{log}"));
    ((img.width(), img.height()), log)
}

/// Without a usable `--size` (tiny's is 64×64) the window opens at the size it had last
/// time; a corrupt memory file is ignored with a warning (and rewritten), never an error.
#[test]
fn window_reopens_at_the_remembered_size() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("config");
    std::fs::create_dir_all(&config).unwrap();
    std::fs::write(
        config.join("window.json"),
        r#"{"window": {"position": null, "size": [800, 608]}}"#,
    )
    .unwrap();
    let (size, log) = window_size_with_memory(dir.path(), &config);
    assert_eq!(size, (800, 608), "not the remembered size:\n{log}");
    std::fs::write(config.join("window.json"), "{ broken").unwrap();
    let (size, log) = window_size_with_memory(dir.path(), &config);
    // tiny's 64×64 output makes no window: the default window size.
    assert_eq!(size, (1280, 720), "the default window size:\n{log}");
    assert!(
        log.contains("ignoring the remembered window state"),
        "{log}"
    );
    let rewritten = std::fs::read_to_string(config.join("window.json")).unwrap();
    assert!(rewritten.contains("1280"), "{rewritten}");
}

/// An ffmpeg without the chosen encoder: the run stops before any frame, with a message
/// naming the codec and the encoder (a stand-in ffmpeg that lists only libx264).
#[cfg(unix)]
#[test]
fn a_missing_encoder_is_said_before_the_run() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let fake = bin.join("ffmpeg");
    std::fs::write(
        &fake,
        "#!/bin/sh\nif [ \"$1\" = -version ]; then echo 'ffmpeg version 0'; exit 0; fi\n\
         echo 'Encoders:'; echo ' V....D libx264   H.264'; exit 0\n",
    )
    .unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let video = dir.path().join("x.mp4");
    let out = Command::new(env!("CARGO_BIN_EXE_sphlux"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env("PATH", path)
        .args(["--headless", "--scene", "tiny", "--frames", "2"])
        .args(["--set", "output.video.codec=\"libx265\""])
        .arg("--out")
        .arg(dir.path().join("frames"))
        .arg("--video")
        .arg(&video)
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(5), "{log}");
    let e = anyhow::Error::from(sphlux::video::VideoError::NoEncoder {
        codec: "libx265",
        encoder: "libx265",
    });
    assert_eq!(sphlux::exit::code_of(&e), sphlux::exit::OUTPUT);
    assert!(
        log.contains("output.video.codec = \"libx265\"") && log.contains("libx265 encoder"),
        "{log}"
    );
    assert!(!video.exists());
    let frames = std::fs::read_dir(dir.path().join("frames"))
        .map(|d| {
            d.flatten()
                .filter(|e| e.path().extension().is_some_and(|x| x == "png"))
                .count()
        })
        .unwrap_or(0);
    assert_eq!(frames, 0, "frames rendered before the encoder check");
}

/// A window recording on the simulated clock: frames are repeated or dropped so that frame n
/// of the MP4 shows scene time n / fps (here 10 fps, lossless so colours decode exactly):
/// two frames at t = 0 (paused: the newer wins), one at 0.1 s held until the one at 0.4 s.
#[test]
fn window_recording_frames_follow_the_simulated_clock() {
    use sphlux::app::capture::{Recorder, Stamp};
    use sphlux::settings::{RecordFormat, VideoCodec, VideoSettings};
    assert!(
        have("ffmpeg"),
        "ffmpeg is missing: apt-get install -y ffmpeg (.ci/run does)"
    );
    let dir = tempfile::tempdir().unwrap();
    let video = VideoSettings {
        codec: VideoCodec::Lossless,
        ..Default::default()
    };
    let size = (32, 32);
    let mut rec = Recorder::start(dir.path(), RecordFormat::Mp4, size, 10.0, &video).unwrap();
    let colours = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]];
    for (colour, t) in colours.iter().zip([0.0, 0.0, 0.1, 0.4]) {
        let [r, g, b] = *colour;
        let frame = image::RgbaImage::from_pixel(size.0, size.1, image::Rgba([r, g, b, 255]));
        assert!(rec.push(frame, Stamp::now(t)));
    }
    let file = rec.target.clone();
    let said = rec.finish().unwrap();
    assert!(said.contains("4 drawn frames as 5 video frames"), "{said}");
    let raw = Command::new("ffmpeg")
        .args(["-v", "error", "-i"])
        .arg(&file)
        .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-"])
        .output()
        .unwrap();
    assert!(
        raw.status.success(),
        "{}",
        String::from_utf8_lossy(&raw.stderr)
    );
    let frame_bytes = 32 * 32 * 3;
    let shown: Vec<[u8; 3]> = raw
        .stdout
        .chunks(frame_bytes)
        .map(|f| [f[0], f[1], f[2]])
        .collect();
    let expected = [colours[1], colours[2], colours[2], colours[2], colours[3]];
    assert_eq!(shown.len(), expected.len(), "{shown:?}");
    for (got, want) in shown.iter().zip(expected) {
        assert!(
            got.iter().zip(want).all(|(a, b)| a.abs_diff(b) <= 3),
            "frames {shown:?}, expected {expected:?}"
        );
    }
}
