//! Every front end on a scene without particles and on a scene of one particle (issue 15, item
//! 1): headless output with particle export, and each benchmark. None may panic, and every
//! figure they report is a number (serde_json writes NaN and infinities as `null`).

use std::process::Output;

mod common;
use common::run::sphlux;

const EMPTY: &str = "fluids=[]";
/// One particle: a fluid block between one and two particle spacings (0.0125 m in the
/// default scene, 0.0075 m in the feather benchmark's) wide.
const ONE: &str = r#"fluids=[{shape={kind="box",min=[0.1,0.1,0.1],max=[0.1135,0.1135,0.1135]}}]"#;
/// One particle of `bench sph --particles 1` (spacing 0.198 m).
const ONE_SPH: &str = r#"fluids=[{shape={kind="box",min=[0.1,0.1,0.05],max=[0.3,0.3,0.25]}}]"#;

fn check(what: &str, o: &Output) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{what} panicked: {stderr}");
    assert!(o.status.success(), "{what} failed: {stderr}");
}

/// Paths of `null` values in a JSON tree: a NaN or an infinity written by serde_json.
fn nulls(v: &serde_json::Value, path: &str, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Null => out.push(path.to_string()),
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                nulls(x, &format!("{path}[{i}]"), out);
            }
        }
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                nulls(x, &format!("{path}.{k}"), out);
            }
        }
        _ => {}
    }
}

fn json_without_nulls(what: &str, bytes: &[u8]) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_slice(bytes)
        .unwrap_or_else(|e| panic!("{what}: not JSON ({e}): {}", String::from_utf8_lossy(bytes)));
    let mut found = Vec::new();
    nulls(&v, "", &mut found);
    assert!(
        found.is_empty(),
        "{what}: NaN or infinite figures at {found:?}"
    );
    v
}

#[test]
fn headless_and_export_on_an_empty_and_a_one_particle_scene() {
    for (fluids, particles) in [(EMPTY, 0), (ONE, 1)] {
        let dir = tempfile::tempdir().unwrap();
        let (out, vtk) = (dir.path().join("out"), dir.path().join("vtk"));
        let o = sphlux()
            .args([
                "--headless",
                "--frames",
                "2",
                "--size",
                "32x32",
                "--set",
                fluids,
            ])
            .arg("--out")
            .arg(&out)
            .arg("--export")
            .arg(&vtk)
            .output()
            .unwrap();
        check(&format!("headless with {fluids}"), &o);
        let report = json_without_nulls("run.json", &std::fs::read(out.join("run.json")).unwrap());
        assert_eq!(report["particles"], particles);
        assert_eq!(report["status"]["state"], "complete");
        for f in 0..2 {
            let text = std::fs::read(vtk.join(format!("particles_{f:05}.vtk"))).unwrap();
            let header = String::from_utf8_lossy(&text[..text.len().min(200)]).into_owned();
            assert!(
                header.contains(&format!("POINTS {particles} float")),
                "{header}"
            );
        }
    }
}

#[test]
fn each_benchmark_on_an_empty_and_a_one_particle_scene() {
    // The smallest dam break `bench sph` makes: 2 particles.
    let o = sphlux()
        .args(["bench", "sph", "--particles", "1", "--steps", "2", "--json"])
        .output()
        .unwrap();
    check("bench sph --particles 1", &o);
    let v = json_without_nulls("bench sph --particles 1", &o.stdout);
    assert_eq!(v["rows"][0]["particles"], 2, "{v}");
    for (fluids, n) in [(EMPTY, 0), (ONE_SPH, 1)] {
        let what = format!("bench sph ({fluids})");
        let o = sphlux()
            .args([
                "bench",
                "sph",
                "--particles",
                "1",
                "--steps",
                "2",
                "--json",
                "--set",
                fluids,
            ])
            .output()
            .unwrap();
        check(&what, &o);
        let v = json_without_nulls(&what, &o.stdout);
        assert_eq!(v["rows"][0]["particles"], n, "{v}");
    }
    for fluids in [EMPTY, ONE] {
        let runs: [(&str, &[&str]); 2] = [
            (
                "bench raycast",
                &[
                    "bench", "raycast", "--frames", "1", "--size", "32x32", "--set", fluids,
                ],
            ),
            (
                "bench feathers",
                &[
                    "bench",
                    "feathers",
                    "--size",
                    "32x32",
                    "--time",
                    "0.01",
                    "--cpu-lines",
                    "2",
                    "--set",
                    fluids,
                ],
            ),
        ];
        for (what, args) in runs {
            let o = sphlux().args(args).arg("--json").output().unwrap();
            let what = format!("{what} ({fluids})");
            check(&what, &o);
            json_without_nulls(&what, &o.stdout);
        }
    }
}

#[test]
fn bench_flags_are_checked_as_flags() {
    for (args, flag) in [
        (&["bench", "sph", "--particles", "0"][..], "--particles"),
        (&["bench", "sph", "--dt-max", "nan"][..], "--dt-max"),
        (&["bench", "sph", "--steps", "0"][..], "--steps"),
        (&["bench", "raycast", "--frames", "0"][..], "--frames"),
        (&["bench", "raycast", "--size", "0x0"][..], "--size"),
        (&["bench", "feathers", "--time", "inf"][..], "--time"),
        (&["--headless", "--size", "0x0"][..], "--size"),
        (&["--headless", "--frames", "0"][..], "--frames"),
    ] {
        let o = sphlux().args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(flag),
            "{args:?} does not name {flag}: {stderr}"
        );
        assert!(stderr.lines().count() < 12, "{args:?}: {stderr}");
    }
}

#[test]
fn a_missing_or_directory_camera_path_is_named_by_its_flag() {
    let dir = tempfile::tempdir().unwrap();
    for (path, says) in [
        (dir.path().join("nope.toml"), "no such file"),
        (dir.path().to_path_buf(), "is a directory"),
    ] {
        let o = sphlux()
            .args(["--headless", "--camera-path"])
            .arg(&path)
            .arg("--out")
            .arg(dir.path().join("out"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        // Bad input (issue 16's exit codes).
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("--camera-path") && stderr.contains(says),
            "{stderr}"
        );
        assert_eq!(stderr.matches(says).count(), 1, "said once: {stderr}");
        assert!(!dir.path().join("out").exists(), "nothing is written");
    }
}
