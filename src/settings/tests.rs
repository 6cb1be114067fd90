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
        },
        Boundary::Box {
            min: [0.2; 3],
            max: [0.3; 3],
            temperature: Some(40.0),
            heat_conductivity: 1.0,
        },
        Boundary::Sphere {
            center: [0.7; 3],
            radius: 0.1,
            temperature: None,
            heat_conductivity: 1.0,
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
        (
            "simulation.particle_spacing",
            "must be a positive number of metres",
            |s| s.simulation.particle_spacing = -0.02,
        ),
        ("simulation.smoothing_ratio", "must lie in [1, 4]", |s| {
            s.simulation.smoothing_ratio = 4.5
        }),
        ("simulation.gravity", "must be finite", |s| {
            s.simulation.gravity[1] = f32::NAN
        }),
        ("simulation.central_gravity.center", "must be finite", |s| {
            gravity(s).center[0] = f32::INFINITY
        }),
        ("simulation.central_gravity.strength", "must be finite", |s| {
            gravity(s).strength = f32::NAN
        }),
        (
            "simulation.central_gravity.softening",
            "must be a positive number of metres",
            |s| gravity(s).softening = 0.0,
        ),
        ("simulation.stirrer.center", "must be finite", |s| {
            stirrer(s).center[2] = f32::NAN
        }),
        (
            "simulation.stirrer.axis",
            "must be a finite, non-zero direction",
            |s| stirrer(s).axis = [0.0; 3],
        ),
        (
            "simulation.stirrer.radius",
            "must be a positive number of metres",
            |s| stirrer(s).radius = -1.0,
        ),
        ("simulation.stirrer.strength", "must be finite", |s| {
            stirrer(s).strength = f32::INFINITY
        }),
        ("simulation.dye_source.center", "must be finite", |s| {
            dye(s).center[1] = f32::NAN
        }),
        (
            "simulation.dye_source.radius",
            "must be a positive number of metres",
            |s| dye(s).radius = 0.0,
        ),
        ("simulation.dye_source.value", "must be finite", |s| {
            dye(s).value = f32::NAN
        }),
        (
            "simulation.time_step.max",
            "time step limits need 0 < min <= max",
            |s| s.simulation.time_step.max = 1e-6,
        ),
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
            s.materials[0].heat_capacity = f32::NAN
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
            s.materials[0].diffusivity = f32::NAN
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
        ("fluids.0.shape.min", "must be finite", |s| {
            if let Shape::Box { min, .. } = &mut s.fluids[0].shape {
                min[0] = f32::NAN;
            }
        }),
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
        ("fluids.1.shape.center", "must be finite", |s| {
            if let Shape::Sphere { center, .. } = &mut s.fluids[1].shape {
                center[2] = f32::NAN;
            }
        }),
        ("fluids.1.shape.radius", "must be positive", |s| {
            if let Shape::Sphere { radius, .. } = &mut s.fluids[1].shape {
                *radius = f32::INFINITY;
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
        ("boundaries.0.min", "must be finite", |s| {
            s.boundaries[0] = Boundary::Container {
                min: [0.0, f32::NAN, 0.0],
                max: [1.0; 3],
                open_top: true,
                temperature: None,
                heat_conductivity: 1.0,
            }
        }),
        (
            "boundaries.1.max",
            "max [0.3, 0.3, 0.2] must exceed min [0.2, 0.2, 0.2] in every axis",
            |s| {
                s.boundaries[1] = Boundary::Box {
                    min: [0.2; 3],
                    max: [0.3, 0.3, 0.2],
                    temperature: None,
                    heat_conductivity: 1.0,
                }
            },
        ),
        ("boundaries.2.radius", "must be positive", |s| {
            s.boundaries[2] = Boundary::Sphere {
                center: [0.7; 3],
                radius: 0.0,
                temperature: None,
                heat_conductivity: 1.0,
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
            s.feathers.arrow_scale = f32::NAN
        }),
        ("feathers.barb_scale", "must be a positive number", |s| {
            s.feathers.barb_scale = -1.0
        }),
        ("feathers.seeds.center", "must be finite", |s| {
            seeds(s).center[0] = f32::NAN
        }),
        (
            "feathers.seeds.normal",
            "must be a finite, non-zero vector",
            |s| seeds(s).normal = [0.0; 3],
        ),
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
            |s| s.render.volume.opacity = vec![[0.5, 0.2], [0.1, 0.4]],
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
