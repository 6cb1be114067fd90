//! Camera paths: keyframe splines pass through every keyframe and are continuous with a
//! continuous first derivative; orbits close after whole turns; files give positioned errors.

use glam::Vec3;
use sphlux::camera::{CameraPath, Keyframe, Orbit};

fn key(time: f32, eye: [f32; 3], target: [f32; 3], fov: f32) -> Keyframe {
    Keyframe {
        time,
        eye,
        target,
        up: [0.0, 1.0, 0.0],
        fov_deg: fov,
    }
}

fn flyby() -> CameraPath {
    CameraPath::Keyframes(vec![
        key(0.0, [2.0, 1.0, 2.0], [0.0; 3], 40.0),
        key(0.7, [0.0, 1.5, 3.0], [0.1, 0.0, 0.0], 50.0),
        key(2.0, [-2.0, 0.5, 1.0], [0.0, 0.2, 0.0], 35.0),
        key(2.5, [-2.5, 0.4, -1.0], [0.0, 0.0, 0.3], 60.0),
    ])
}

#[test]
fn keyframe_path_passes_through_every_keyframe() {
    let path = flyby();
    let CameraPath::Keyframes(keys) = &path else {
        unreachable!()
    };
    for k in keys {
        let c = path.camera_at(k.time);
        assert!(
            c.eye.distance(Vec3::from(k.eye)) < 1e-5,
            "eye at t={}",
            k.time
        );
        assert!(
            c.target.distance(Vec3::from(k.target)) < 1e-5,
            "target at t={}",
            k.time
        );
        assert!((c.fov_deg - k.fov_deg).abs() < 1e-4, "fov at t={}", k.time);
    }
    // Ends are held outside the time span.
    assert_eq!(path.camera_at(-1.0).eye, Vec3::from(keys[0].eye));
    assert_eq!(path.camera_at(9.0).eye, Vec3::from(keys[3].eye));
    assert_eq!(path.duration(), 2.5);
}

#[test]
fn keyframe_path_is_c1_continuous() {
    let path = flyby();
    let eye = |t: f32| path.camera_at(t).eye;
    // Continuity: no jumps between close samples.
    let dt = 1e-3;
    let mut t = 0.0;
    while t < 2.5 {
        assert!(eye(t).distance(eye(t + dt)) < 0.05, "jump at t={t}");
        t += dt;
    }
    // First derivative from the left and from the right agree at the inner knots.
    for knot in [0.7f32, 2.0] {
        let h = 1e-3;
        let left = (eye(knot) - eye(knot - h)) / h;
        let right = (eye(knot + h) - eye(knot)) / h;
        assert!(
            (left - right).length() < 0.05 * left.length().max(1.0),
            "kink at t={knot}: {left} vs {right}"
        );
    }
}

#[test]
fn linear_keys_give_a_straight_uniform_path() {
    // Equally spaced collinear keys: the Catmull-Rom tangents equal the velocity, so the path is
    // the straight line at constant speed — an analytic check of the spline weights.
    let path = CameraPath::Keyframes(
        (0..4)
            .map(|i| key(i as f32, [i as f32, 0.0, 0.0], [0.0, 0.0, -5.0], 45.0))
            .collect(),
    );
    for i in 0..=30 {
        let t = i as f32 * 0.1;
        let e = path.camera_at(t).eye;
        assert!((e - Vec3::new(t, 0.0, 0.0)).length() < 1e-4, "t={t}: {e}");
    }
}

#[test]
fn orbit_closes_and_keeps_its_radius() {
    let orbit = Orbit {
        center: [1.0, 2.0, 3.0],
        radius: 4.0,
        elevation_deg: 30.0,
        turns: 2.0,
        duration: 5.0,
        start_deg: 10.0,
        fov_deg: 45.0,
    };
    let path = CameraPath::Orbit(orbit.clone());
    let (a, b) = (path.camera_at(0.0), path.camera_at(5.0));
    assert!(
        a.eye.distance(b.eye) < 1e-4,
        "orbit does not close: {} vs {}",
        a.eye,
        b.eye
    );
    // Half a turn later the eye is on the other side of the centre.
    let half = path.camera_at(5.0 / 4.0);
    let c = Vec3::from(orbit.center);
    let (da, dh) = (a.eye - c, half.eye - c);
    assert!((da.x + dh.x).abs() < 1e-4 && (da.z + dh.z).abs() < 1e-4);
    for i in 0..50 {
        let cam = path.camera_at(i as f32 * 0.1);
        assert!((cam.eye.distance(c) - 4.0).abs() < 1e-4);
        assert!(((cam.eye.y - c.y) / 4.0 - 30f32.to_radians().sin()).abs() < 1e-5);
        assert_eq!(cam.target, c);
    }
}

#[test]
fn camera_path_files_parse_and_report_positions() {
    let ok = "[[keyframes]]\ntime = 0.0\neye = [1, 1, 1]\ntarget = [0, 0, 0]\n";
    assert!(sphlux::settings::load_camera_path_file(ok, "ok.toml").is_ok());

    let unknown = "[orbit]\ncenter = [0, 0, 0]\nradius = 1.0\nspin = 3\n";
    let e = sphlux::settings::load_camera_path_file(unknown, "u.toml").unwrap_err();
    assert_eq!(e.position().map(|p| p.0), Some(4), "{e}");
    assert!(
        e.to_string().contains("spin") && e.to_string().starts_with("u.toml:4:"),
        "{e}"
    );

    let decreasing = "[[keyframes]]\ntime = 1.0\neye = [1, 1, 1]\ntarget = [0, 0, 0]\n\n[[keyframes]]\ntime = 0.5\neye = [2, 1, 1]\ntarget = [0, 0, 0]\n";
    let e = sphlux::settings::load_camera_path_file(decreasing, "d.toml").unwrap_err();
    assert_eq!(e.field(), Some("keyframes.1.time"), "{e}");
    assert_eq!(e.position().map(|p| p.0), Some(7), "{e}");

    let both = "[orbit]\ncenter = [0, 0, 0]\nradius = 1.0\n[[keyframes]]\ntime = 0.0\neye = [1, 1, 1]\ntarget = [0, 0, 0]\n";
    assert!(sphlux::settings::load_camera_path_file(both, "b.toml").is_err());
    assert!(sphlux::settings::load_camera_path_file("", "empty.toml").is_err());
}

#[test]
fn builtin_camera_paths_parse() {
    for a in sphlux::assets::CAMERA_PATHS {
        sphlux::settings::load_camera_path_file(a.text, a.path).unwrap_or_else(|e| panic!("{e}"));
    }
}

fn float_paths(tree: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match tree {
        toml::Value::Float(_) => out.push(prefix.to_string()),
        toml::Value::Table(t) => t.iter().for_each(|(k, v)| float_paths(v, &join(k), out)),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, v)| float_paths(v, &join(&i.to_string()), out)),
        _ => {}
    }
}

/// Every float of every built-in camera path file (orbit and keyframes, every default written
/// out), set to nan, inf and -inf: an error naming that field at its line.
#[test]
fn every_float_of_a_camera_path_file_must_be_finite() {
    let mut tried = 0;
    for a in sphlux::assets::CAMERA_PATHS {
        let spec: sphlux::camera::CameraPathFile = toml::from_str(a.text).unwrap();
        let tree = toml::Value::try_from(&spec).unwrap();
        let mut paths = Vec::new();
        float_paths(&tree, "", &mut paths);
        assert!(paths.len() >= 7, "{}: {paths:?}", a.path);
        for path in &paths {
            for (bad, spelled) in [
                (f64::NAN, "nan"),
                (f64::INFINITY, "inf"),
                (f64::NEG_INFINITY, "-inf"),
            ] {
                let mut broken = tree.clone();
                let node = path.split('.').fold(&mut broken, |node, part| match node {
                    toml::Value::Table(t) => t.get_mut(part).unwrap(),
                    toml::Value::Array(v) => &mut v[part.parse::<usize>().unwrap()],
                    _ => unreachable!(),
                });
                *node = toml::Value::Float(bad);
                let text = toml::to_string(&broken).unwrap();
                let e = sphlux::settings::load_camera_path_file(&text, "path.toml")
                    .expect_err(&format!("{}: {path}={spelled}", a.path));
                assert_eq!(e.field(), Some(path.as_str()), "{e}");
                assert!(
                    e.to_string()
                        .contains(&format!("must be a finite number, not {spelled}")),
                    "{e}"
                );
                let (line, _) = e.position().expect("a position");
                assert!(text.lines().nth(line - 1).unwrap().contains(spelled), "{e}");
                tried += 1;
            }
        }
    }
    assert!(tried > 40, "{tried}");
}

#[test]
fn a_camera_path_file_without_a_path_names_what_is_missing() {
    let e = sphlux::settings::load_camera_path_file("", "empty.toml").unwrap_err();
    assert_eq!(e.field(), Some("keyframes"), "{e}");
    let both = "[orbit]\ncenter = [0, 0, 0]\nradius = 1.0\n[[keyframes]]\ntime = 0.0\neye = [1, 1, 1]\ntarget = [0, 0, 0]\n";
    let e = sphlux::settings::load_camera_path_file(both, "b.toml").unwrap_err();
    assert_eq!(e.field(), Some("orbit"), "{e}");
    assert_eq!(e.position().map(|p| p.0), Some(1), "{e}");
    let many = "[[keyframes]]\ntime = 0.0\neye = [1, 1, 1]\ntarget = [0, 0, 0]\n".repeat(10_001);
    let e = sphlux::settings::load_camera_path_file(&many, "m.toml").unwrap_err();
    assert_eq!(e.field(), Some("keyframes"), "{e}");
    assert!(e.to_string().contains("10001 entries"), "{e}");
}
