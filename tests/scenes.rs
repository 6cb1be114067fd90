//! Scene files: built-ins parse, errors name file, line, column and field, `--set` edits the tree,
//! initial fields and sampling follow their definitions.

use sphlux::scene;
use sphlux::settings::{self, apply_override, parse_settings, FieldInit, Settings};

#[test]
fn every_builtin_scene_parses_and_has_particles() {
    let list = scene::list_builtin();
    assert!(list.len() >= 4);
    for (name, _) in &list {
        let name = name.as_str();
        let loaded = scene::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(loaded.settings.name, name);
        assert!(
            !loaded.settings.description.is_empty(),
            "{name} has no description"
        );
        assert!(
            !scene::sample_particles(&loaded.settings).is_empty(),
            "{name} has no particles"
        );
        loaded
            .camera_path()
            .unwrap_or_else(|e| panic!("{name}: camera path: {e}"));
    }
    for (name, desc) in &list {
        assert!(!desc.starts_with("(broken"), "{name}: {desc}");
    }
}

#[test]
fn unknown_key_is_named_with_its_position() {
    let text = "name = \"x\"\n\n[render]\ncolor_by = \"speed\"\nshininess = 3\n";
    let e = parse_settings(text, "scene.toml", "x").unwrap_err();
    let msg = e.to_string();
    assert_eq!(e.position(), Some((5, 1)), "{msg}");
    assert!(msg.starts_with("scene.toml:5:1:"), "{msg}");
    assert!(msg.contains("shininess"), "{msg}");
}

#[test]
fn malformed_file_reports_line_and_column() {
    let text = "[simulation]\nparticle_spacing = 0.02\ngravity = [0, -9.81, 0\n";
    let e = parse_settings(text, "bad.toml", "bad").unwrap_err();
    let (line, _col) = e.position().expect("a position");
    assert!(line >= 3, "{e}");
    assert!(e.to_string().starts_with("bad.toml:"), "{e}");
}

#[test]
fn wrong_type_names_the_field() {
    let text = "[output]\nwidth = \"wide\"\n";
    let e = parse_settings(text, "t.toml", "t").unwrap_err();
    assert_eq!(e.position().map(|p| p.0), Some(2), "{e}");
    assert_eq!(e.field(), Some("output.width"), "{e}");
}

#[test]
fn invalid_value_names_field_and_line() {
    let text = "[[fluids]]\nshape = { kind = \"box\", min = [0, 0, 0], max = [1, 1, 1] }\n\n[[fluids]]\nmaterial = \"water\"\nshape = { kind = \"sphere\", center = [0, 0, 0], radius = -1.0 }\n";
    let e = parse_settings(text, "v.toml", "v").unwrap_err();
    assert_eq!(e.field(), Some("fluids.1.shape.radius"), "{e}");
    assert_eq!(e.position().map(|p| p.0), Some(6), "{e}");

    let text = "[[fluids]]\nmaterial = \"honey\"\n";
    let e = parse_settings(text, "m.toml", "m").unwrap_err();
    assert_eq!(e.field(), Some("fluids.0.material"));
    assert_eq!(e.position().map(|p| p.0), Some(2), "{e}");
    assert!(e.to_string().contains("honey"));
}

#[test]
fn defaults_fill_an_empty_scene() {
    let s = parse_settings("", "empty.toml", "empty").unwrap();
    assert_eq!(
        s,
        Settings {
            name: "empty".into(),
            ..Settings::default()
        }
    );
    assert_eq!(s.simulation.time_step.cfl_velocity, 0.4);
    assert_eq!(s.simulation.time_step.cfl_acceleration, 0.25);
}

#[test]
fn overrides_edit_the_tree_by_dotted_path() {
    let base = scene::load("dam_break").unwrap().settings;
    let s = apply_override(&base, "render.color_by=temperature").unwrap();
    assert_eq!(s.render.color_by, settings::Quantity::Temperature);
    let s = apply_override(&s, "output.fps=24").unwrap();
    assert_eq!(s.output.fps, 24.0);
    let s = apply_override(&s, "render.range=[0, 2.5]").unwrap();
    assert_eq!(s.render.range, [0.0, 2.5]);
    let s = apply_override(&s, "fluids.0.velocity=[1, 0, 0]").unwrap();
    assert_eq!(s.fluids[0].velocity, [1.0, 0.0, 0.0]);
    let s = apply_override(&s, "camera.file=camera_paths/flyby.toml").unwrap();
    assert_eq!(s.camera.file.as_deref(), Some("camera_paths/flyby.toml"));
    // Untouched values stay.
    assert_eq!(s.simulation, base.simulation);
}

#[test]
fn overrides_reject_unknown_paths_and_bad_values() {
    let base = Settings::default();
    for (assignment, needle) in [
        ("render.colour_by=speed", "colour_by"),
        ("render.color_by=sideways", "sideways"),
        ("output.width=wide", "output.width"),
        ("output.width=0", "output.width"),
        ("fluids.3.material=oil", "out of range"),
        ("render.ambient.x=1", "not a table"),
        ("render", "key.path=value"),
    ] {
        let e = apply_override(&base, assignment).expect_err(assignment);
        let msg = e.to_string();
        assert!(
            msg.contains(assignment) && msg.contains(needle),
            "{assignment}: {msg}"
        );
    }
}

#[test]
fn field_inits_follow_their_definitions() {
    let linear = FieldInit::Linear {
        start: [0.0, 0.0, 0.0],
        end: [0.0, 2.0, 0.0],
        start_value: 1.0,
        end_value: 3.0,
    };
    assert_eq!(linear.eval([5.0, 1.0, -2.0]), 2.0);
    assert_eq!(linear.eval([0.0, 9.0, 0.0]), 3.0);
    let checker = FieldInit::Checker {
        cell: 0.5,
        low: 0.0,
        high: 1.0,
        origin: [0.0; 3],
    };
    assert_eq!(checker.eval([0.25, 0.25, 0.25]), 0.0);
    assert_eq!(checker.eval([0.75, 0.25, 0.25]), 1.0);
    assert_eq!(checker.eval([0.75, 0.75, 0.25]), 0.0);
    assert_eq!(checker.eval([-0.25, 0.25, 0.25]), 1.0);
    let radial = FieldInit::Radial {
        center: [1.0, 0.0, 0.0],
        radius: 2.0,
        inner: 0.0,
        outer: 1.0,
    };
    assert_eq!(radial.eval([1.0, 0.0, 0.0]), 0.0);
    assert!((radial.eval([1.0, 1.0, 0.0]) - 0.5).abs() < 1e-6);
    assert_eq!(radial.eval([9.0, 0.0, 0.0]), 1.0);
}

#[test]
fn sampling_fills_blocks_at_the_spacing() {
    let text = "[simulation]\nparticle_spacing = 0.1\n\n[[fluids]]\nshape = { kind = \"box\", min = [0, 0, 0], max = [0.5, 0.3, 0.2] }\n\n[[fluids]]\nshape = { kind = \"sphere\", center = [2, 0, 0], radius = 0.3 }\n";
    let s = parse_settings(text, "s.toml", "s").unwrap();
    let p = scene::sample_particles(&s);
    // Box: 5 × 3 × 2 lattice points. Sphere: lattice points (±0.05, ±0.15, ±0.25) within r = 0.3.
    let in_sphere = {
        let c = [-0.25f32, -0.15, -0.05, 0.05, 0.15, 0.25];
        let mut n = 0;
        for x in c {
            for y in c {
                for z in c {
                    if (x * x + y * y + z * z).sqrt() <= 0.3 {
                        n += 1;
                    }
                }
            }
        }
        n
    };
    assert_eq!(p.len(), 30 + in_sphere);
    // Spacings that do not divide exactly in binary still give the full lattice: 20 × 40 × 20.
    let text = "[simulation]\nparticle_spacing = 0.01\n[[fluids]]\nshape = { kind = \"box\", min = [0, 0, 0], max = [0.2, 0.4, 0.2] }\n";
    assert_eq!(
        scene::sample_particles(&parse_settings(text, "d.toml", "d").unwrap()).len(),
        16000
    );
    let min = p.position[..30]
        .iter()
        .fold(glam::Vec3::INFINITY, |a, &b| a.min(b));
    assert!((min - glam::Vec3::splat(0.05)).length() < 1e-5);
}

#[test]
fn absurd_particle_counts_are_refused_before_sampling() {
    let text = "[simulation]\nparticle_spacing = 0.0001\n\n[[fluids]]\nshape = { kind = \"box\", min = [0, 0, 0], max = [1, 1, 1] }\n";
    let e = parse_settings(text, "big.toml", "big").unwrap_err();
    assert_eq!(e.field(), Some("simulation.particle_spacing"), "{e}");
    assert_eq!(e.position().map(|p| p.0), Some(2), "{e}");
    let base = scene::load("tiny").unwrap().settings;
    assert!(apply_override(&base, "simulation.particle_spacing=1e-6").is_err());
}

#[test]
fn the_colour_maps_opacity_curve_applies_unless_the_scene_sets_one() {
    use sphlux::render::colormap::ColorMap;
    use sphlux::render::raycast::transfer_table;
    use sphlux::settings::VolumeSettings;
    let bands = ColorMap::resolve("bands").unwrap();
    let plain = ColorMap::resolve("viridis").unwrap();
    let mut volume = VolumeSettings::default();
    // Table entry i is at q = i / 255: q = 0.05 lies at 12.75, between entries 12 and 13.
    let at = |table: &[[f32; 4]], q: f32| table[(q * 255.0).round() as usize][3];
    let t = transfer_table(&bands, &volume);
    assert!(at(&t, 0.0) < 0.05 && at(&t, 0.1) < 0.1 && at(&t, 0.15) > 0.8);
    // Without a curve in the file: the default [[0, 0.15], [1, 1]].
    let t = transfer_table(&plain, &volume);
    assert!((at(&t, 0.0) - 0.15).abs() < 1e-6 && (at(&t, 1.0) - 1.0).abs() < 1e-6);
    // The scene's curve wins.
    volume.opacity = vec![[0.0, 0.5], [1.0, 0.5]];
    let t = transfer_table(&bands, &volume);
    assert!(t.iter().all(|e| (e[3] - 0.5).abs() < 1e-6));
    // A broken curve in a colour map file names the file and the field.
    let err = ColorMap::parse(
        "colors = [\"#000000\", \"#ffffff\"]\nopacity = [[0.5, 0.2], [0.1, 2.0]]",
        "broken.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("broken.toml") && err.contains("opacity"),
        "{err}"
    );
}

#[test]
fn body_forces_are_off_by_default_and_reachable_by_set() {
    let base = scene::load("dam_break").unwrap().settings;
    let sim = &base.simulation;
    assert!(sim.central_gravity.is_none() && sim.stirrer.is_none() && sim.dye_source.is_none());
    // Unset optional tables are not written out (run.json stays as it was).
    let text = toml::to_string(&base).unwrap();
    assert!(!text.contains("stirrer") && !text.contains("central_gravity"));
    // Setting one field turns the feature on with the other fields' defaults.
    let s = apply_override(&base, "simulation.stirrer.strength=2.5").unwrap();
    let st = s.simulation.stirrer.as_ref().unwrap();
    assert_eq!(st.strength, 2.5);
    assert_eq!(st.axis, [0.0, 1.0, 0.0]);
    let s = apply_override(&s, "simulation.stirrer.axis=[1, 0, 0]").unwrap();
    assert_eq!(s.simulation.stirrer.as_ref().unwrap().axis, [1.0, 0.0, 0.0]);
    assert_eq!(s.simulation.stirrer.as_ref().unwrap().strength, 2.5);
    let s = apply_override(&s, "simulation.central_gravity.center=[0, 1, 0]").unwrap();
    let g = s.simulation.central_gravity.as_ref().unwrap();
    assert_eq!(
        (g.center, g.strength, g.softening),
        ([0.0, 1.0, 0.0], 1.0, 0.05)
    );
    let s = apply_override(&s, "simulation.dye_source.value=0.5").unwrap();
    assert_eq!(s.simulation.dye_source.as_ref().unwrap().value, 0.5);
    // The solver sees them.
    let body = sphlux::sim::setup::SolverSetup::from_settings(&s)
        .params
        .body;
    assert!(body.central.is_some() && body.stirrer.is_some() && body.dye.is_some());
    for (assignment, needle) in [
        (
            "simulation.stirrer.axis=[0, 0, 0]",
            "simulation.stirrer.axis",
        ),
        ("simulation.stirrer.radius=-1", "simulation.stirrer.radius"),
        ("simulation.stirrer.speed=1", "speed"),
        (
            "simulation.central_gravity.softening=0",
            "simulation.central_gravity.softening",
        ),
        (
            "simulation.dye_source.radius=0",
            "simulation.dye_source.radius",
        ),
    ] {
        let e = apply_override(&base, assignment).expect_err(assignment);
        assert!(e.to_string().contains(needle), "{assignment}: {e}");
    }
}

#[test]
fn invalid_body_forces_name_field_and_line() {
    let text = "[simulation]\ngravity = [0, 0, 0]\nstirrer = { axis = [0, 0, 0] }\n";
    let e = parse_settings(text, "b.toml", "b").unwrap_err();
    assert_eq!(e.field(), Some("simulation.stirrer.axis"), "{e}");
    assert_eq!(e.position().map(|p| p.0), Some(3), "{e}");
    let text = "[simulation.central_gravity]\nstrength = 0.1\nsoftening = -0.01\n";
    let e = parse_settings(text, "c.toml", "c").unwrap_err();
    assert_eq!(
        e.field(),
        Some("simulation.central_gravity.softening"),
        "{e}"
    );
    assert_eq!(e.position().map(|p| p.0), Some(3), "{e}");
    let text = "[simulation]\ndye_source = { radius = 0.0 }\n";
    let e = parse_settings(text, "d.toml", "d").unwrap_err();
    assert_eq!(e.field(), Some("simulation.dye_source.radius"), "{e}");
}

#[test]
fn builtin_scenes_warn_of_nothing() {
    for (name, _) in scene::list_builtin() {
        let loaded = scene::load(&name).unwrap();
        let warnings = loaded.settings.warnings();
        assert!(warnings.is_empty(), "{name}: {warnings:?}");
    }
}

/// The message as `main` prints it (`{:#}`, the whole chain).
fn chain(e: settings::SettingsError) -> String {
    format!("{:#}", anyhow::Error::from(e))
}

#[test]
fn a_missing_or_directory_scene_says_so_once() {
    let e = chain(scene::load("no/such/scene.toml").unwrap_err());
    assert_eq!(e.matches("no such file").count(), 1, "{e}");
    assert!(e.contains("no/such/scene.toml"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let e = chain(scene::load(dir.path().to_str().unwrap()).unwrap_err());
    assert!(e.contains("is a directory, not a scene file"), "{e}");
    let e = chain(scene::load("no_such_scene").unwrap_err());
    assert!(e.contains("built in: dam_break"), "{e}");
}

#[test]
fn a_missing_or_directory_camera_file_names_the_scene_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let scene_file = dir.path().join("tank.toml");
    std::fs::write(&scene_file, "[camera]\nfile = \"missing.toml\"\n").unwrap();
    let loaded = scene::load(scene_file.to_str().unwrap()).unwrap();
    let e = chain(loaded.camera_path().unwrap_err());
    assert!(e.contains("tank.toml"), "{e}");
    assert!(e.contains("field `camera.file`"), "{e}");
    assert!(e.contains("missing.toml") && e.contains("flyby"), "{e}");
    assert_eq!(e.matches("no camera path file").count(), 1, "{e}");

    std::fs::create_dir(dir.path().join("paths")).unwrap();
    std::fs::write(&scene_file, "[camera]\nfile = \"paths\"\n").unwrap();
    let loaded = scene::load(scene_file.to_str().unwrap()).unwrap();
    let e = chain(loaded.camera_path().unwrap_err());
    assert!(e.contains("is a directory, not a camera path file"), "{e}");

    // Given directly (the window's "load camera path"): the file and the cause, once.
    let e = chain(scene::load_camera_path("missing.toml", None).unwrap_err());
    assert_eq!(e.matches("no such camera path file").count(), 1, "{e}");
}

/// Every enum field of a tree with every branch present (found as the string leaves that
/// refuse an unknown name, so an enum added later is covered), given a number or a bad name
/// through `--set` and in a scene file: the message lists every valid value.
#[test]
fn every_enum_field_lists_its_valid_values() {
    let mut base = scene::load("dye_drop").unwrap().settings;
    base.boundaries.push(settings::Boundary::Sphere {
        center: [0.2, 0.1, 0.2],
        radius: 0.01,
        temperature: None,
        heat_conductivity: 1.0,
        thermal: Default::default(),
        density: 2500.0,
        heat_capacity: 840.0,
        texture: None,
    });
    let tree = toml::Value::try_from(&base).unwrap();
    let mut strings = Vec::new();
    string_paths(&tree, "", &mut strings);
    let mut enums = Vec::new();
    for path in &strings {
        let Err(e) = apply_override(&base, &format!("{path}=\"no_such_value\"")) else {
            continue;
        };
        let e = e.to_string();
        let Some((_, valid)) = e.split_once("unknown variant `no_such_value`, expected ") else {
            continue;
        };
        let names: Vec<String> = valid
            .split('`')
            .skip(1)
            .step_by(2)
            .map(str::to_string)
            .collect();
        assert!(names.len() >= 2, "{path}: {e}");
        enums.push(path.clone());
        // A number through `--set`.
        let e = apply_override(&base, &format!("{path}=42"))
            .unwrap_err()
            .to_string();
        for n in &names {
            assert!(e.contains(&format!("`{n}`")), "{path}=42: {e}");
        }
        // A number and a table in a scene file.
        for bad in [toml::Value::Integer(42), toml::Value::Boolean(true)] {
            let mut broken = tree.clone();
            *node_at(&mut broken, path) = bad;
            let text = toml::to_string(&broken).unwrap();
            let e = parse_settings(&text, "s.toml", "s").unwrap_err();
            assert!(e.position().is_some(), "{path}: {e}");
            for n in &names {
                assert!(e.to_string().contains(&format!("`{n}`")), "{path}: {e}");
            }
        }
    }
    for expected in [
        "render.mode",
        "render.color_by",
        "render.volume.diagnostic",
        "feathers.flux",
        "view.record",
        "fluids.0.shape.kind",
        "fluids.0.concentration.kind",
        "fluids.0.temperature.kind",
        "boundaries.0.kind",
        "boundaries.1.kind",
    ] {
        assert!(enums.iter().any(|e| e == expected), "{expected}: {enums:?}");
    }
    // A tagged table without its tag names the tag and its values.
    let e = apply_override(&base, "fluids.0.shape={min=[0,0,0],max=[1,1,1]}")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`kind` must be `box` or `sphere`"), "{e}");
    let e = parse_settings("[[boundaries]]\nmin = [0, 0, 0]\n", "b.toml", "b").unwrap_err();
    assert!(
        e.to_string()
            .contains("`kind` must be one of `container`, `box`, `sphere`"),
        "{e}"
    );
}

fn string_paths(tree: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match tree {
        toml::Value::String(_) => out.push(prefix.to_string()),
        toml::Value::Table(t) => t.iter().for_each(|(k, v)| string_paths(v, &join(k), out)),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, v)| string_paths(v, &join(&i.to_string()), out)),
        _ => {}
    }
}

fn node_at<'a>(tree: &'a mut toml::Value, path: &str) -> &'a mut toml::Value {
    path.split('.').fold(tree, |node, part| match node {
        toml::Value::Table(t) => t.get_mut(part).unwrap(),
        toml::Value::Array(a) => &mut a[part.parse::<usize>().unwrap()],
        _ => panic!("{path}"),
    })
}

#[test]
fn runaway_lists_and_files_are_refused_before_any_work() {
    let block =
        "[[fluids]]\nshape = { kind = \"box\", min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] }\n";
    let at_cap = block.repeat(settings::MAX_LIST_ENTRIES);
    assert!(parse_settings(&at_cap, "cap.toml", "cap").is_ok());
    for (list, entry) in [
        ("fluids", block.to_string()),
        (
            "boundaries",
            "[[boundaries]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1.0\n".to_string(),
        ),
        ("materials", "[[materials]]\nname = \"water\"\n".to_string()),
    ] {
        let text = entry.repeat(settings::MAX_LIST_ENTRIES + 1);
        let e = parse_settings(&text, "many.toml", "many").unwrap_err();
        assert_eq!(e.field(), Some(list), "{e}");
        assert!(e.to_string().contains("257 entries"), "{e}");
        assert!(e.to_string().contains("256"), "{e}");
    }
    // 600 000 blocks (about 50 MB): refused by its size before it is parsed.
    let huge = block.repeat(600_000);
    let start = std::time::Instant::now();
    let e = parse_settings(&huge, "huge.toml", "huge").unwrap_err();
    let took = start.elapsed();
    assert!(e.to_string().contains("more than the 8 MB"), "{e}");
    assert!(took.as_millis() < 100, "{took:?}");
    // And from disk without reading it.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("huge.toml");
    std::fs::write(&file, &huge).unwrap();
    let e = scene::load(file.to_str().unwrap()).unwrap_err();
    assert!(e.to_string().contains("more than the 8 MB"), "{e}");
}
