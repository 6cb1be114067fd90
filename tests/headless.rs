//! End to end: the binary renders a tiny scene headless, and bad input leaves no frames.

use std::path::Path;

mod common;
use common::run::sphlux;

fn frames_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with("frame_"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn renders_two_frames_and_a_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let result = sphlux()
        .args([
            "--headless",
            "--scene",
            "tiny",
            "--frames",
            "2",
            "--size",
            "64x64",
            "--out",
        ])
        .arg(&out)
        .args([
            "--set",
            "render.color_by=temperature",
            "--set",
            "render.colormap=inferno",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "{stderr}");
    assert_eq!(frames_in(&out), ["frame_00000.png", "frame_00001.png"]);
    let mut images = Vec::new();
    for f in frames_in(&out) {
        let img = image::open(out.join(&f)).unwrap().to_rgba8();
        assert_eq!(img.dimensions(), (64, 64));
        // Something besides the background is drawn.
        let first = *img.get_pixel(0, 0);
        assert!(
            img.pixels().filter(|p| **p != first).count() > 100,
            "{f} shows nothing"
        );
        images.push(img);
    }
    assert_ne!(images[0], images[1], "the camera moves between frames");
    // No temporary files are left behind.
    assert!(std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .all(|e| !e.file_name().to_string_lossy().contains(".tmp")));

    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(report["scene"], "tiny");
    assert_eq!(report["frames"].as_array().unwrap().len(), 2);
    assert_eq!(report["frames"][1]["file"], "frame_00001.png");
    assert!(report["frames"][0]["wall_ms"].as_f64().unwrap() > 0.0);
    assert!(!report["adapter"]["name"].as_str().unwrap().is_empty());
    assert_eq!(report["settings"]["render"]["color_by"], "temperature");
    assert_eq!(report["settings"]["render"]["colormap"], "inferno");
    assert_eq!(report["settings"]["output"]["width"], 64);
    assert_eq!(report["particles"], 216);
}

#[test]
fn bad_scene_fails_with_position_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("broken.toml");
    std::fs::write(&scene, "[render]\ncolor_by = \"concentration\"\nglow = 1\n").unwrap();
    let out = dir.path().join("out");
    let result = sphlux()
        .args(["--headless", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(!result.status.success());
    assert!(
        stderr.contains("broken.toml:3:1") && stderr.contains("glow"),
        "{stderr}"
    );
    assert!(!out.exists(), "output written for a bad scene");
}

#[test]
fn bad_camera_path_and_override_fail_before_any_frame() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cam.toml");
    std::fs::write(&path, "[orbit]\ncenter = [0, 0, 0]\nradius = -2.0\n").unwrap();
    let out = dir.path().join("out");
    let result = sphlux()
        .args(["--headless", "--scene", "tiny", "--camera-path"])
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(!result.status.success());
    assert!(
        stderr.contains("cam.toml:3:1") && stderr.contains("orbit.radius"),
        "{stderr}"
    );
    assert!(!out.exists());

    let result = sphlux()
        .args([
            "--headless",
            "--scene",
            "tiny",
            "--set",
            "render.nope=1",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(!result.status.success());
    assert!(
        stderr.contains("render.nope") && stderr.contains("nope"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn lists_scenes() {
    let result = sphlux().arg("--list-scenes").output().unwrap();
    assert!(result.status.success());
    let stdout = String::from_utf8_lossy(&result.stdout);
    for name in [
        "dam_break",
        "dye_drop",
        "checker_tank",
        "radial_concentration",
    ] {
        assert!(
            stdout.lines().any(|l| l.starts_with(name)),
            "{name} missing:\n{stdout}"
        );
    }
}

#[test]
fn unknown_scene_names_the_alternatives() {
    let result = sphlux()
        .args(["--headless", "--scene", "no_such_scene"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(!result.status.success());
    assert!(
        stderr.contains("no_such_scene") && stderr.contains("dam_break"),
        "{stderr}"
    );
}

#[test]
fn export_writes_vtk_that_reads_back_and_the_fluid_moves() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let vtk = dir.path().join("vtk");
    let result = sphlux()
        .args([
            "--headless",
            "--scene",
            "tiny",
            "--frames",
            "3",
            "--size",
            "32x32",
            "--fps",
            "10",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--export")
        .arg(&vtk)
        .output()
        .unwrap();
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let read = |k: u32| {
        let bytes = std::fs::read(vtk.join(format!("particles_{k:05}.vtk"))).unwrap();
        sphlux::export::decode_vtk(&bytes).unwrap()
    };
    let (first, last) = (read(0), read(2));
    // tiny: 6×6×6 particles.
    assert_eq!(first.points.len(), 216);
    let names: Vec<&str> = first.arrays.iter().map(|(n, _)| n.as_str()).collect();
    for (name, _) in sphlux::export::ARRAYS {
        assert!(names.contains(&name), "{name} missing from {names:?}");
    }
    let array = |v: &sphlux::export::VtkParticles, name: &str| -> Vec<f32> {
        v.arrays.iter().find(|(n, _)| n == name).unwrap().1.clone()
    };
    // The block falls under gravity: 0.2 s later its lowest point is lower, its particles move.
    let low = |v: &sphlux::export::VtkParticles| {
        v.points.iter().map(|p| p[1]).fold(f32::INFINITY, f32::min)
    };
    let top = |v: &sphlux::export::VtkParticles| {
        v.points
            .iter()
            .map(|p| p[1])
            .fold(f32::NEG_INFINITY, f32::max)
    };
    assert!(
        top(&last) < top(&first) - 0.05,
        "the block did not fall: {} → {}",
        top(&first),
        top(&last)
    );
    assert!(low(&last) < low(&first));
    let speeds = array(&last, "velocity");
    assert!(speeds.chunks(3).any(|v| v[1] < -0.5));
    // Densities near ρ0 (inside) and concentration from the scene's checker board (0 or 1).
    let density = array(&last, "density");
    assert!(density
        .iter()
        .all(|d| d.is_finite() && *d > 100.0 && *d < 1500.0));
    assert!(array(&first, "concentration")
        .iter()
        .all(|c| *c == 0.0 || *c == 1.0));
    assert!(array(&first, "mass_weight").iter().all(|w| *w == 1.0));
}

#[test]
fn odd_setups_are_named_in_the_log_and_in_run_json() {
    // The dam break's fluid column moved out of its tank.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let result = sphlux()
        .args([
            "--headless",
            "--scene",
            "dam_break",
            "--frames",
            "1",
            "--size",
            "32x32",
        ])
        .args([
            "--set",
            r#"fluids.0.shape={kind="box",min=[3,0,0],max=[3.1,0.1,0.1]}"#,
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "{stderr}");
    assert!(stderr.contains("fluids.0"), "{stderr}");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("run.json")).unwrap()).unwrap();
    let warnings = report["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w["field"].as_str().unwrap().starts_with("fluids.0")
                && w["message"].as_str().unwrap().contains("container")),
        "{warnings:?}"
    );
}
