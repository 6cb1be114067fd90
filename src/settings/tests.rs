//! `Settings::validate`: every check, its field path, its message and the order in which the
//! checks run (the first problem is the one reported, so a scene with several problems must
//! keep reporting the same one).

use super::*;
use crate::camera::{Keyframe, Orbit};

/// A valid tree with every optional branch present, so that every check has something to check.
fn everything_set() -> Settings {
    let mut s = Settings::default();
    s.simulation.central_gravity = Some(CentralGravity::default());
    s.simulation.stirrer = Some(Stirrer::default());
    s.simulation.dye_source = Some(DyeSource::default());
    s.materials.push(Material {
        name: "oil".into(),
        ..Material::default()
    });
    s.fluids = vec![
        FluidBlock {
            shape: Shape::Box {
                min: [0.0; 3],
                max: [0.1; 3],
            },
            concentration: FieldInit::Checker {
                cell: 0.05,
                low: 0.0,
                high: 1.0,
                origin: [0.0; 3],
            },
            temperature: FieldInit::Radial {
                center: [0.0; 3],
                radius: 0.1,
                inner: 10.0,
                outer: 20.0,
            },
            ..FluidBlock::default()
        },
        FluidBlock {
            material: "oil".into(),
            shape: Shape::Sphere {
                center: [0.5; 3],
                radius: 0.05,
            },
            concentration: FieldInit::Linear {
                start: [0.0; 3],
                end: [1.0, 0.0, 0.0],
                start_value: 0.0,
                end_value: 1.0,
            },
            ..FluidBlock::default()
        },
    ];
    s.boundaries = vec![
        Boundary::Container {
            min: [0.0; 3],
            max: [1.0; 3],
            open_top: false,
            temperature: None,
            heat_conductivity: 1.0,
            thermal: Default::default(),
            density: 2500.0,
            heat_capacity: 840.0,
            texture: None,
        },
        Boundary::Box {
            min: [0.2; 3],
            max: [0.3; 3],
            temperature: Some(40.0),
            heat_conductivity: 1.0,
            thermal: Default::default(),
            density: 2500.0,
            heat_capacity: 840.0,
            texture: None,
        },
        Boundary::Sphere {
            center: [0.7; 3],
            radius: 0.1,
            temperature: None,
            heat_conductivity: 1.0,
            thermal: Default::default(),
            density: 2500.0,
            heat_capacity: 840.0,
            texture: None,
        },
    ];
    s.camera.orbit = Some(Orbit {
        center: [0.5; 3],
        radius: 2.0,
        elevation_deg: 20.0,
        turns: 1.0,
        duration: 4.0,
        start_deg: 0.0,
        fov_deg: 45.0,
    });
    s.air.enabled = true;
    s.air.cell_size = Some(0.12);
    s.air.heat_diffusivity = Some(2e-5);
    s.air.buoyancy.beta = Some(0.03);
    s.air.boundary.max_y = FaceKind::Open;
    s.air.inlets = vec![
        AirInletSettings {
            shape: InletShapeSettings::Box {
                min: [0.1; 3],
                max: [0.2; 3],
            },
            velocity: [0.0, 1.0, 0.0],
            temperature: None,
            relative_humidity: None,
        },
        AirInletSettings {
            shape: InletShapeSettings::Disc {
                center: [0.5; 3],
                normal: [0.0, 1.0, 0.0],
                radius: 0.05,
            },
            velocity: [0.0; 3],
            temperature: Some(30.0),
            relative_humidity: Some(0.9),
        },
    ];
    s.camera.keyframes = vec![
        Keyframe {
            time: 0.0,
            eye: [2.0, 1.0, 2.0],
            target: [0.5; 3],
            up: [0.0, 1.0, 0.0],
            fov_deg: 45.0,
        },
        Keyframe {
            time: 1.0,
            eye: [2.0, 1.0, -2.0],
            target: [0.5; 3],
            up: [0.0, 1.0, 0.0],
            fov_deg: 45.0,
        },
    ];
    s
}

type Break = fn(&mut Settings);

/// Every check in the order `validate` runs them: the field path and message it reports, and
/// an edit of a valid tree that fails this check and no other.
fn checks_in_order() -> Vec<(&'static str, &'static str, Break)> {
    fn gravity(s: &mut Settings) -> &mut CentralGravity {
        s.simulation.central_gravity.as_mut().unwrap()
    }
    fn stirrer(s: &mut Settings) -> &mut Stirrer {
        s.simulation.stirrer.as_mut().unwrap()
    }
    fn dye(s: &mut Settings) -> &mut DyeSource {
        s.simulation.dye_source.as_mut().unwrap()
    }
    fn seeds(s: &mut Settings) -> &mut SeedPlane {
        &mut s.feathers.seeds
    }
    vec![
        ("materials", "has 257 entries, more than the 256 sphlux allows", |s| {
            let m = s.materials[0].clone();
            s.materials.resize(257, m)
        }),
        // 258 with the block that the particle-count check below adds.
        ("fluids", "has 258 entries, more than the 256 sphlux allows", |s| {
            let f = s.fluids[0].clone();
            s.fluids.resize(257, f)
        }),
        (
            "boundaries",
            "has 257 entries, more than the 256 sphlux allows",
            |s| {
                let b = s.boundaries[2].clone();
                s.boundaries.resize(257, b)
            },
        ),
        ("air.inlets", "has 257 entries, more than the 256 sphlux allows", |s| {
            let i = s.air.inlets[0].clone();
            s.air.inlets.resize(257, i)
        }),
        // 259 with the two points that the opacity check below adds.
        (
            "render.volume.opacity",
            "has 259 entries, more than the 256 sphlux allows",
            |s| s.render.volume.opacity.resize(257, [0.0, 1.0]),
        ),
        (
            "camera.keyframes",
            "has 10001 entries, more than the 10000 sphlux allows",
            |s| {
                let mut k = s.camera.keyframes[1].clone();
                while s.camera.keyframes.len() < 10_001 {
                    k.time += 1.0;
                    s.camera.keyframes.push(k.clone());
                }
            },
        ),
        // Any float anywhere (`check_finite`; `tests::every_float_of_every_tree_must_be_finite`
        // visits each one).
        ("camera.orbit.start_deg", "must be a finite number, not nan", |s| {
            s.camera.orbit.as_mut().unwrap().start_deg = f32::NAN
        }),
        (
            "simulation.particle_spacing",
            "must be a positive number of metres",
            |s| s.simulation.particle_spacing = -0.02,
        ),
        ("simulation.smoothing_ratio", "must lie in [1, 4]", |s| {
            s.simulation.smoothing_ratio = 4.5
        }),
        (
            "simulation.central_gravity.softening",
            "must be a positive number of metres",
            |s| gravity(s).softening = 0.0,
        ),
        ("simulation.stirrer.axis", "must be a non-zero direction", |s| {
            stirrer(s).axis = [0.0; 3]
        }),
        (
            "simulation.stirrer.radius",
            "must be a positive number of metres",
            |s| stirrer(s).radius = -1.0,
        ),
        (
            "simulation.dye_source.radius",
            "must be a positive number of metres",
            |s| dye(s).radius = 0.0,
        ),
        (
            "simulation.time_step.max",
            "time step limits need 0 < min <= max",
            |s| s.simulation.time_step.max = 1e-6,
        ),
        ("simulation.time_step.cfl_velocity", "must be positive", |s| {
            s.simulation.time_step.cfl_velocity = 0.0
        }),
        ("simulation.time_step.cfl_acceleration", "must be positive", |s| {
            s.simulation.time_step.cfl_acceleration = -0.25
        }),
        ("simulation.pressure.eta", "must lie in (0, 1)", |s| {
            s.simulation.pressure.eta = 1.0
        }),
        (
            "simulation.pressure.max_iterations",
            "needs 1 <= min_iterations <= max_iterations <= 1000",
            |s| s.simulation.pressure.max_iterations = 2,
        ),
        (
            "simulation.pressure.max_density_error",
            "must lie in (0, 1)",
            |s| s.simulation.pressure.max_density_error = 0.0,
        ),
        ("materials.0.name", "must not be empty", |s| {
            s.materials[0].name.clear();
            // The fluid that uses it follows, so it stays known.
            s.fluids[0].material.clear();
        }),
        ("materials.0.rest_density", "must be positive", |s| {
            s.materials[0].rest_density = 0.0
        }),
        ("materials.0.heat_capacity", "must be positive", |s| {
            s.materials[0].heat_capacity = -4186.0
        }),
        ("materials.0.viscosity", "must not be negative", |s| {
            s.materials[0].viscosity = -1e-4
        }),
        ("materials.0.surface_tension", "must not be negative", |s| {
            s.materials[0].surface_tension = -1.0
        }),
        ("materials.0.adhesion", "must not be negative", |s| {
            s.materials[0].adhesion = -1.0
        }),
        ("materials.0.diffusivity", "must not be negative", |s| {
            s.materials[0].diffusivity = -1e-4
        }),
        ("materials.0.heat_conductivity", "must not be negative", |s| {
            s.materials[0].heat_conductivity = -0.6
        }),
        (
            "materials.1.name",
            "material \"water\" is defined twice",
            |s| {
                s.materials[1].name = "water".into();
                s.fluids[1].material = "water".into();
            },
        ),
        ("materials.1.rest_density", "must be positive", |s| {
            s.materials[1].rest_density = -1.0
        }),
        (
            "fluids.0.material",
            "unknown material \"honey\" (defined: water, oil)",
            |s| s.fluids[0].material = "honey".into(),
        ),
        (
            "fluids.0.shape.max",
            "max [0.1, 0.0, 0.1] must exceed min [0.0, 0.0, 0.0] in every axis",
            |s| {
                if let Shape::Box { max, .. } = &mut s.fluids[0].shape {
                    max[1] = 0.0;
                }
            },
        ),
        ("fluids.0.concentration.cell", "must be positive", |s| {
            s.fluids[0].concentration = FieldInit::Checker {
                cell: 0.0,
                low: 0.0,
                high: 1.0,
                origin: [0.0; 3],
            }
        }),
        ("fluids.0.temperature.radius", "must be positive", |s| {
            s.fluids[0].temperature = FieldInit::Radial {
                center: [0.0; 3],
                radius: -0.1,
                inner: 10.0,
                outer: 20.0,
            }
        }),
        ("fluids.1.material", "unknown material \"\" (defined: water, oil)", |s| {
            s.fluids[1].material.clear()
        }),
        ("fluids.1.shape.radius", "must be positive", |s| {
            if let Shape::Sphere { radius, .. } = &mut s.fluids[1].shape {
                *radius = -0.05;
            }
        }),
        ("fluids.1.concentration.end", "must differ from start", |s| {
            s.fluids[1].concentration = FieldInit::Linear {
                start: [0.0; 3],
                end: [0.0; 3],
                start_value: 0.0,
                end_value: 1.0,
            }
        }),
        (
            "fluids.1.temperature",
            "reaches -300 °C, below absolute zero (-273.15 °C)",
            |s| s.fluids[1].temperature = FieldInit::Constant { value: -300.0 },
        ),
        (
            "boundaries.0.temperature",
            "must not lie below absolute zero (-273.15 °C)",
            |s| {
                if let Boundary::Container { temperature, .. } = &mut s.boundaries[0] {
                    *temperature = Some(-300.0);
                }
            },
        ),
        (
            "boundaries.1.temperature",
            "is required with thermal = \"dynamic\" (the initial temperature in °C)",
            |s| {
                if let Boundary::Box {
                    thermal,
                    temperature,
                    ..
                } = &mut s.boundaries[1]
                {
                    *thermal = crate::settings::Thermal::Dynamic;
                    *temperature = None;
                }
            },
        ),
        ("boundaries.1.heat_capacity", "must be positive", |s| {
            if let Boundary::Box {
                thermal,
                heat_capacity,
                ..
            } = &mut s.boundaries[1]
            {
                *thermal = crate::settings::Thermal::Dynamic;
                *heat_capacity = -1.0;
            }
        }),
        ("boundaries.1.heat_conductivity", "must not be negative", |s| {
            if let Boundary::Box {
                heat_conductivity, ..
            } = &mut s.boundaries[1]
            {
                *heat_conductivity = -1.0;
            }
        }),
        (
            "boundaries.1.max",
            "max [0.3, 0.3, 0.2] must exceed min [0.2, 0.2, 0.2] in every axis",
            |s| {
                if let Boundary::Box { max, .. } = &mut s.boundaries[1] {
                    max[2] = 0.2;
                }
            },
        ),
        ("boundaries.2.radius", "must be positive", |s| {
            if let Boundary::Sphere { radius, .. } = &mut s.boundaries[2] {
                *radius = 0.0;
            }
        }),
        (
            "simulation.particle_spacing",
            "the fluid blocks would hold about 2.700e7 particles at this spacing, more than the \
             20000000 sphlux allows: increase the spacing or shrink the blocks",
            |s| {
                // A third block, so that the shapes edited above stay as they are.
                s.fluids.push(FluidBlock {
                    shape: Shape::Box {
                        min: [0.0; 3],
                        max: [6.0; 3],
                    },
                    ..FluidBlock::default()
                })
            },
        ),
        ("render.particle_scale", "must lie in (0, 10]", |s| {
            s.render.particle_scale = 0.0
        }),
        ("render.range", "needs [low, high] with low <= high", |s| {
            s.render.range = [1.0, 0.5]
        }),
        ("render.background", "components must lie in [0, 1]", |s| {
            s.render.background[2] = 1.5
        }),
        ("render.light_direction", "must be a non-zero direction", |s| {
            s.render.light_direction = [0.0; 3]
        }),
        ("render.ambient", "must lie in [0, 1]", |s| {
            s.render.ambient = -0.1
        }),
        ("render.specular", "must lie in [0, 1]", |s| {
            s.render.specular = 1.5
        }),
        ("render.boundary_color", "components must lie in [0, 1]", |s| {
            s.render.boundary_color[1] = -0.5
        }),
        (
            "render.colormap",
            "unknown colour map \"no_such_map\" (built in: viridis, inferno, coolwarm, grayscale, bands)",
            |s| s.render.colormap = "no_such_map".into(),
        ),
        ("feathers.step", "must be a positive number of seconds", |s| {
            s.feathers.step = 0.0
        }),
        (
            "feathers.duration",
            "must be positive and at most 100 000 steps",
            |s| s.feathers.duration = 1000.0,
        ),
        (
            "feathers.max_diffusive_speed",
            "must be a positive speed in m/s",
            |s| s.feathers.max_diffusive_speed = -0.05,
        ),
        ("feathers.epsilon", "must be in [0, 1]", |s| {
            s.feathers.epsilon = 1.1
        }),
        ("feathers.tube_radius", "must be a positive number", |s| {
            s.feathers.tube_radius = 0.0
        }),
        ("feathers.arrow_scale", "must be a positive number", |s| {
            s.feathers.arrow_scale = -2.0
        }),
        ("feathers.barb_scale", "must be a positive number", |s| {
            s.feathers.barb_scale = -1.0
        }),
        ("feathers.seeds.normal", "must be a non-zero vector", |s| {
            seeds(s).normal = [0.0; 3]
        }),
        ("feathers.seeds.size", "needs two positive lengths", |s| {
            seeds(s).size[1] = 0.0
        }),
        (
            "feathers.seeds.resolution",
            "needs two counts from 1 to 256",
            |s| seeds(s).resolution = [16, 257],
        ),
        (
            "render.surface.support_scale",
            "must be between 1 and 4",
            |s| s.render.surface.support_scale = 0.5,
        ),
        ("render.surface.iso", "must be in (0, 1)", |s| {
            s.render.surface.iso = 1.0
        }),
        ("render.surface.opacity", "must be in [0, 1]", |s| {
            s.render.surface.opacity = -0.1
        }),
        (
            "render.surface.color",
            "needs three sRGB components in [0, 1]",
            |s| s.render.surface.color[0] = 2.0,
        ),
        (
            "render.volume.absorption",
            "must be a finite number >= 0",
            |s| s.render.volume.absorption = -1.0,
        ),
        (
            "render.volume.opacity",
            "needs [value, opacity] points with increasing values and opacities in [0, 1]",
            |s| s.render.volume.opacity.extend([[0.5, 0.2], [0.1, 0.4]]),
        ),
        ("render.volume.bundle", "must be 4, 8 or 16", |s| {
            s.render.volume.bundle = 12
        }),
        (
            "render.volume.samples_per_cell",
            "must be a power of two from 2 to 32",
            |s| s.render.volume.samples_per_cell = 12,
        ),
        ("render.volume.sampling_rate", "must lie in (0, 16]", |s| {
            s.render.volume.sampling_rate = 17.0
        }),
        ("view.steps_per_frame", "must lie in [1, 256]", |s| {
            s.view.steps_per_frame = 0
        }),
        ("view.render_scale", "must lie in [0.1, 1]", |s| {
            s.view.render_scale = 0.05
        }),
        (
            "view.speed",
            "must be 0 (unlimited) or a positive factor of real time",
            |s| s.view.speed = -1.0,
        ),
        (
            "render.volume.error_tolerance",
            "must lie in [0, 1] (0 = off)",
            |s| s.render.volume.error_tolerance = 2.0,
        ),
        ("render.volume.relax", "must lie in [0, 1]", |s| {
            s.render.volume.relax = -0.5
        }),
        (
            "render.volume.max_depth_cells",
            "must lie in [1, 4096]",
            |s| s.render.volume.max_depth_cells = 0,
        ),
        ("render.rigid.color", "components must lie in [0, 1]", |s| {
            s.render.rigid.color[2] = 1.5
        }),
        ("render.rigid.colors", "entry 1: components must lie in [0, 1]", |s| {
            s.render.rigid.colors = vec![[0.5; 3], [0.5, -0.1, 0.5]]
        }),
        ("render.rigid.roughness", "needs [dry, wet] in (0, 1]", |s| {
            s.render.rigid.roughness = [0.0, 0.5]
        }),
        ("render.rigid.trail_time", "must be a finite number of seconds >= 0", |s| {
            s.render.rigid.trail_time = -1.0
        }),
        ("render.rigid.reference_film", "must be a finite mass per area > 0 (kg/m²)", |s| {
            s.render.rigid.reference_film = 0.0
        }),
        ("output.fps", "must lie in (0, 1000]", |s| s.output.fps = 0.0),
        ("output.width", "must lie in 8..=8192 pixels", |s| {
            s.output.width = 4
        }),
        ("output.height", "must lie in 8..=8192 pixels", |s| {
            s.output.height = 10_000
        }),
        ("output.frames", "at most 100000 frames", |s| {
            s.output.frames = 100_001
        }),
        ("camera.orbit.radius", "must be positive", |s| {
            s.camera.orbit.as_mut().unwrap().radius = 0.0
        }),
        ("camera.keyframes.1.target", "must differ from eye", |s| {
            s.camera.keyframes[1].target = s.camera.keyframes[1].eye
        }),
        ("air.cell_size", "must be a positive number of metres", |s| {
            s.air.cell_size = Some(-1.0)
        }),
        ("air.cells", "must lie in 4..=256", |s| s.air.cells = 2),
        (
            "air.temperature",
            "must not lie below absolute zero (-273.15 °C)",
            |s| s.air.temperature = -300.0,
        ),
        (
            "air.relative_humidity",
            "must lie in [0, 1] (a relative humidity, 1 = saturated)",
            |s| s.air.relative_humidity = 1.5,
        ),
        ("air.density", "must be positive", |s| s.air.density = 0.0),
        ("air.heat_capacity", "must be positive", |s| {
            s.air.heat_capacity = -1.0
        }),
        ("air.heat_conductivity", "must not be negative", |s| {
            s.air.heat_conductivity = -1.0
        }),
        ("air.heat_diffusivity", "must not be negative", |s| {
            s.air.heat_diffusivity = Some(-1.0)
        }),
        ("air.vapour_diffusivity", "must not be negative", |s| {
            s.air.vapour_diffusivity = -1.0
        }),
        ("air.vorticity", "must not be negative", |s| {
            s.air.vorticity = -0.1
        }),
        ("air.pressure.tolerance", "must lie in (0, 1)", |s| {
            s.air.pressure.tolerance = 0.0
        }),
        ("air.pressure.max_iterations", "must lie in 1..=10000", |s| {
            s.air.pressure.max_iterations = 0
        }),
        (
            "air.inlets.0.shape.max",
            "max [0.0, 0.0, 0.0] must exceed min [0.1, 0.1, 0.1] in every axis",
            |s| {
                if let InletShapeSettings::Box { max, .. } = &mut s.air.inlets[0].shape {
                    *max = [0.0; 3];
                }
            },
        ),
        (
            "air.inlets.1.shape.radius",
            "must be a positive number of metres",
            |s| {
                if let InletShapeSettings::Disc { radius, .. } = &mut s.air.inlets[1].shape {
                    *radius = 0.0;
                }
            },
        ),
        ("air.inlets.1.shape.normal", "must be a non-zero vector", |s| {
            if let InletShapeSettings::Disc { normal, .. } = &mut s.air.inlets[1].shape {
                *normal = [0.0; 3];
            }
        }),
        (
            "air.inlets.1.temperature",
            "must not lie below absolute zero (-273.15 °C)",
            |s| s.air.inlets[1].temperature = Some(-274.0),
        ),
        (
            "air.inlets.1.relative_humidity",
            "must lie in [0, 1] (a relative humidity, 1 = saturated)",
            |s| s.air.inlets[1].relative_humidity = Some(-0.5),
        ),
        // Against the scene (h = 0.04 here): only while the cell size is otherwise valid, so
        // that the positive-size check above stays the one reported when both are broken.
        (
            "air.cell_size",
            "0.05 m is less than 2h = 0.0800 m (the air cells must be at least twice the \
             support radius, Sec. 4.2.2)",
            |s| {
                if s.air.cell_size.is_some_and(|d| d > 0.0) {
                    s.air.cell_size = Some(0.05)
                }
            },
        ),
    ]
}

#[test]
fn validation_reports_each_problem_at_its_field_in_a_fixed_order() {
    let valid = everything_set();
    assert_eq!(valid.validate(), Ok(()));
    let checks = checks_in_order();
    for (k, (path, message, _)) in checks.iter().enumerate() {
        // This check and every later one broken: this one must be the one reported.
        let mut s = valid.clone();
        for (_, _, break_it) in &checks[k..] {
            break_it(&mut s);
        }
        let expected = Invalid {
            path: path.to_string(),
            message: message.to_string(),
        };
        assert_eq!(s.validate(), Err(expected), "check {k}");
        // And alone it fails too (each edit breaks exactly its own check).
        let mut alone = valid.clone();
        (checks[k].2)(&mut alone);
        assert_eq!(
            alone.validate().map_err(|e| e.path),
            Err(path.to_string()),
            "check {k} alone"
        );
    }
}

#[test]
fn a_colour_map_is_a_built_in_name_or_an_existing_file() {
    let mut s = Settings::default();
    s.render.colormap = "assets/transfer_functions/bands.toml".into();
    assert_eq!(s.validate(), Ok(()));
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mine.toml");
    s.render.colormap = file.to_string_lossy().into_owned();
    assert_eq!(
        s.validate().map_err(|e| e.path),
        Err("render.colormap".to_string())
    );
    // Whether its contents are a colour map is the renderer's to check.
    std::fs::write(&file, "colors = [\"#000000\", \"#ffffff\"]\n").unwrap();
    assert_eq!(s.validate(), Ok(()));
}

/// Dotted paths of every float in `tree` (array entries by index).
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

fn set_at(tree: &mut toml::Value, path: &str, value: f64) {
    let node = path.split('.').fold(tree, |node, part| match node {
        toml::Value::Table(t) => t.get_mut(part).unwrap(),
        toml::Value::Array(a) => &mut a[part.parse::<usize>().unwrap()],
        _ => panic!("{path}: not a table or array at {part}"),
    });
    *node = toml::Value::Float(value);
}

/// The trees whose every float is tried: the defaults, one with every optional branch set,
/// and every built-in scene.
fn trees() -> Vec<(String, Settings)> {
    let mut out = vec![
        ("default".to_string(), Settings::default()),
        ("everything_set".to_string(), everything_set()),
    ];
    for a in crate::assets::SCENES {
        let s = parse_settings(a.text, a.path, "x").unwrap();
        out.push((a.path.to_string(), s));
    }
    out
}

#[test]
fn every_float_of_every_tree_must_be_finite() {
    let mut tried = 0;
    for (name, settings) in trees() {
        let tree = toml::Value::try_from(&settings).unwrap();
        let mut paths = Vec::new();
        float_paths(&tree, "", &mut paths);
        assert!(paths.len() > 30, "{name}: only {} floats", paths.len());
        for path in &paths {
            for (bad, spelled) in [
                (f64::NAN, "nan"),
                (f64::INFINITY, "inf"),
                (f64::NEG_INFINITY, "-inf"),
            ] {
                // Through `--set`.
                let e = apply_override(&settings, &format!("{path}={spelled}"))
                    .expect_err(&format!("{name}: {path}={spelled} accepted"))
                    .to_string();
                assert!(
                    e.contains(&format!(
                        "field `{path}`: must be a finite number, not {spelled}"
                    )),
                    "{name}: {path}={spelled}: {e}"
                );
                // Through a scene file: the field and its line.
                let mut broken = tree.clone();
                set_at(&mut broken, path, bad);
                let text = toml::to_string(&broken).unwrap();
                let e = parse_settings(&text, "scene.toml", "x").unwrap_err();
                assert_eq!(e.field(), Some(path.as_str()), "{name}: {e}");
                let (line, _) = e.position().unwrap_or_else(|| panic!("{name}: {e}"));
                let line_text = text.lines().nth(line - 1).unwrap();
                assert!(line_text.contains(spelled), "{name}: {path} at {line_text}");
                tried += 1;
            }
        }
    }
    assert!(tried > 1000, "{tried}");
}

#[test]
fn video_settings_are_checked_and_spelled_as_documented() {
    let s = Settings::default();
    let e = apply_override(&s, "output.video.crf=52")
        .unwrap_err()
        .to_string();
    assert!(e.contains("output.video.crf"), "{e}");
    let s = apply_override(&s, "output.video.codec=\"libx265\"").unwrap();
    let s = apply_override(&s, "output.video.clock=\"real\"").unwrap();
    let s = apply_override(&s, "output.video.yuv444=true").unwrap();
    assert_eq!(s.output.video.codec, VideoCodec::Libx265);
    assert_eq!(s.output.video.clock, VideoClock::Real);
    assert!(s.output.video.yuv444);
    let e = apply_override(&s, "output.video.codec=\"h264\"")
        .unwrap_err()
        .to_string();
    assert!(e.contains("output.video.codec"), "{e}");
}

#[test]
fn a_dynamic_boundary_reads_and_round_trips() {
    let text = "kind = \"box\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\ntemperature = 80.0\n\
                thermal = \"dynamic\"\ndensity = 7800.0\nheat_capacity = 450.0\n";
    let b: Boundary = toml::from_str(text).unwrap();
    let th = b.thermal();
    assert_eq!(th.mode, crate::settings::Thermal::Dynamic);
    assert_eq!(
        (th.temperature, th.density, th.heat_capacity),
        (Some(80.0), 7800.0, 450.0)
    );
    assert_eq!(th.dynamic_capacity(), Some(7800.0 * 450.0));
    let again: Boundary = toml::from_str(&toml::to_string(&b).unwrap()).unwrap();
    assert_eq!(again, b);
    // Without the keys: a fixed wall, as before.
    let fixed: Boundary =
        toml::from_str("kind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n").unwrap();
    assert!(!fixed.is_dynamic());
    assert_eq!(fixed.thermal().dynamic_capacity(), None);
    assert!(toml::from_str::<Boundary>(&format!("{text}thermal2 = 1\n")).is_err());
    let mut light = b.clone();
    if let Boundary::Box { density, .. } = &mut light {
        *density = 0.0;
    }
    let e = light.validate("boundaries.3").unwrap_err();
    assert_eq!(
        (e.path.as_str(), e.message.as_str()),
        ("boundaries.3.density", "must be positive")
    );
}
