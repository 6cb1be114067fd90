//! The ch. 4 scenes (Fig. 4.5–4.8: `evaporating_drop`, `steamed_mirror`, `mirror_condensation`,
//! `cold_glass`) and their mask asset: they parse and validate within the CI limits, their atlases
//! build (the mirror's mask really masks, the emitting scenes can emit), the embedded mask is the
//! fallback for a mask path without a file, and a scene file's relative mask is found beside it.
//! No GPU: everything here is set-up.

use std::path::Path;

use sphlux::air::humidity::saturation_pressure;
use sphlux::air::setup::AirSetup;
use sphlux::phase::atlas::{TexelAtlas, WATER_DENSITY};
use sphlux::scene::{self, replay, LoadedScene};
use sphlux::settings::{Boundary, Settings, TextureSettings, Thermal};
use sphlux::sim::setup::SolverSetup;

const SCENES: [&str; 4] = [
    "evaporating_drop",
    "steamed_mirror",
    "mirror_condensation",
    "cold_glass",
];

/// Most fluid particles and air cells per axis a ch. 4 scene may have (llvmpipe in CI).
const MAX_PARTICLES: usize = 1500;
const MAX_AIR_CELLS: u32 = 24;

fn load(name: &str) -> Settings {
    scene::load(name)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .settings
}

/// The scene's atlas over its set-up's rigid particles (masks from the embedded assets: the
/// tests run in the repository root, where `masks/` is no folder).
fn scene_atlas(settings: &Settings, scene_dir: Option<&Path>) -> (TexelAtlas, SolverSetup) {
    let setup = SolverSetup::from_settings(settings);
    let (s, h) = (setup.params.spacing, setup.params.h);
    let atlas = TexelAtlas::build(&settings.boundaries, s, h, scene_dir, &setup.boundary)
        .unwrap_or_else(|e| panic!("{}: {e}", settings.name));
    (atlas, setup)
}

/// w_emit m0: the mass a footprint must hold to emit (m0 = ρ0 v, the rest volume).
fn emission_threshold(settings: &Settings, setup: &SolverSetup) -> f64 {
    settings.phase.emit_weight as f64
        * settings.materials[0].rest_density as f64
        * setup.params.rest_volume()
}

#[test]
fn the_ch4_scenes_are_built_in_valid_and_within_the_ci_limits() {
    let names: Vec<String> = scene::list_builtin().into_iter().map(|(n, _)| n).collect();
    assert_eq!(names[0], "dam_break");
    for name in SCENES {
        assert!(names.iter().any(|n| n == name), "{name} is not built in");
        let s = load(name);
        s.validate().unwrap_or_else(|e| panic!("{name}: {e:?}"));
        assert!(s.warnings().is_empty(), "{name}: {:?}", s.warnings());
        assert!(
            s.air.enabled && s.phase.enabled && s.render.rigid.show,
            "{name}"
        );
        let particles = scene::sample_particles(&s).len();
        assert!(
            particles > 0 && particles <= MAX_PARTICLES,
            "{name}: {particles} particles"
        );
        let air = AirSetup::from_settings(&s)
            .unwrap_or_else(|e| panic!("{name}: {e:?}"))
            .expect("air enabled");
        let dims = air.grid.dims;
        assert!(dims.max_element() <= MAX_AIR_CELLS, "{name}: {dims}");
        for (i, cells) in air.inlet_cells.iter().enumerate() {
            assert!(!cells.is_empty(), "{name}: inlet {i} holds no cell");
        }
        let setup = SolverSetup::from_settings(&s);
        eprintln!(
            "{name}: {particles} particles, {} rigid, air {}×{}×{} cells of {:.4} m (k = {}), \
             exaggeration {}",
            setup.boundary.position.len(),
            dims.x,
            dims.y,
            dims.z,
            air.grid.dx,
            air.grid.k,
            s.phase.exaggeration
        );
    }
}

#[test]
fn the_ch4_scenes_atlases_build_and_the_mirror_is_masked() {
    for name in SCENES {
        let s = load(name);
        let (atlas, setup) = scene_atlas(&s, None);
        let n = atlas.texel_count();
        assert!(n > 0 && n < 200_000, "{name}: {n} texels");
        let threshold = emission_threshold(&s, &setup);
        eprintln!(
            "{name}: {n} texels, {} seeds, fullest footprint {:.3e} kg, emits at {threshold:.3e} kg",
            atlas.seeds.len(),
            atlas.max_footprint_mass()
        );
        if s.phase.emission {
            let warnings = atlas.emission_warnings(threshold);
            assert!(warnings.is_empty(), "{name}: {warnings:?}");
            // Not only the fullest: most footprints off the logo can emit.
            let masses = atlas.footprint_max_masses();
            let can = masses.iter().filter(|&&m| m >= threshold).count();
            eprintln!("{name}: {can} of {} footprints can emit", masses.len());
            assert!(2 * can >= masses.len(), "{name}: {can} of {}", masses.len());
        }
    }
    // The mirror's front holds the logo: texels of m^max 0 (or below full) and full ones; the
    // other faces are unmasked, the underside (on the counter) holds nothing.
    for name in ["steamed_mirror", "mirror_condensation"] {
        let s = load(name);
        let (atlas, _) = scene_atlas(&s, None);
        let delta = s.boundaries[0].texture().unwrap().film_thickness as f64;
        let (mut clear, mut full, mut front) = (0, 0, 0);
        for t in 0..atlas.texel_count() {
            if atlas.boundaries[t] != 0 {
                continue;
            }
            let max = WATER_DENSITY * atlas.areas[t] * delta;
            let ratio = atlas.max_masses[t] / max;
            if atlas.normals[t].z > 0.99 {
                front += 1;
                if ratio < 0.5 {
                    clear += 1;
                } else if (ratio - 1.0).abs() < 1e-9 {
                    full += 1;
                }
            } else if atlas.normals[t].y < -0.99 {
                // The underside stands on the counter: no film.
                assert_eq!(ratio, 0.0, "{name}: texel {t} under the mirror");
            } else if ratio == 0.0 {
                // Or in the footprint of a seed under the mirror, within r_P of its edge.
                let r = atlas.seed_radii[0];
                assert!(atlas.positions[t].y < r, "{name}: texel {t} cleared");
            } else {
                assert!(
                    (ratio - 1.0).abs() < 1e-9,
                    "{name}: texel {t} off the front at {} n {} ratio {ratio}",
                    atlas.positions[t],
                    atlas.normals[t]
                );
            }
        }
        // The logo (letters and frame) covers about a third of the mask.
        let share = clear as f64 / front as f64;
        assert!(
            share > 0.15 && share < 0.6,
            "{name}: {clear} of {front} clear"
        );
        assert!(full + clear == front, "{name}: {full} + {clear} of {front}");
    }
    // The films-only mirror emits nothing.
    assert!(!load("steamed_mirror").phase.emission);
}

/// No seed that can emit lies inside another body, and no texel pressed against one holds film:
/// the mirror's underside stands on the counter (a particle emitted there, inside the counter,
/// blew the scene up).
#[test]
fn no_film_or_emission_where_a_face_touches_another_body() {
    for name in SCENES {
        let s = load(name);
        let (atlas, setup) = scene_atlas(&s, None);
        let spacing = setup.params.spacing;
        let inside_other = |own: u32, p: glam::DVec3| {
            s.boundaries
                .iter()
                .enumerate()
                .any(|(b, other)| b != own as usize && scene::inside_boundary(other, p.as_vec3()))
        };
        let footprint_max = atlas.footprint_max_masses();
        for (k, seed) in atlas.seeds.iter().enumerate() {
            if inside_other(seed.boundary, seed.position) {
                assert_eq!(
                    footprint_max[k], 0.0,
                    "{name}: seed {k} at {}",
                    seed.position
                );
            }
        }
        let mut covered = 0;
        for t in 0..atlas.texel_count() {
            let off = atlas.positions[t] + 0.5 * spacing * atlas.normals[t];
            if inside_other(atlas.boundaries[t], off) {
                assert_eq!(atlas.max_masses[t], 0.0, "{name}: texel {t}");
                covered += 1;
            }
        }
        eprintln!("{name}: {covered} texels pressed against another body");
        if name.contains("mirror") {
            // The underside: 12 cm × 8 mm of 0.75 mm texels, at least.
            assert!(covered >= 160 * 10, "{name}: {covered}");
        }
    }
}

#[test]
fn the_cold_glass_water_cannot_evaporate_and_the_drop_can() {
    // cold_glass: p_sat at the water's 4 °C lies below the room's and the inlet's vapour pressure.
    let s = load("cold_glass");
    let p_room = s.air.relative_humidity as f64 * saturation_pressure(s.air.temperature as f64);
    let inlet = &s.air.inlets[0];
    let p_inlet = inlet.relative_humidity.unwrap() as f64
        * saturation_pressure(inlet.temperature.unwrap() as f64);
    let p_water = saturation_pressure(4.0);
    assert!(
        p_water < p_room && p_room < p_inlet,
        "{p_water} {p_room} {p_inlet}"
    );
    assert!(matches!(
        s.boundaries[0],
        Boundary::Cup {
            thermal: Thermal::Dynamic,
            ..
        }
    ));
    // The glass's outside is textured (its charts include the outer side).
    let (atlas, _) = scene_atlas(&s, None);
    assert!((0..atlas.texel_count()).any(|t| {
        let p = atlas.positions[t];
        atlas.boundaries[t] == 0 && p.x.hypot(p.z) > 0.0235 && atlas.normals[t].y.abs() < 0.1
    }));
    // evaporating_drop: the hot plate's saturation pressure is far above the dry air's.
    let s = load("evaporating_drop");
    let plate = s.boundaries[0].heat().0.unwrap() as f64;
    assert!(saturation_pressure(plate) > 50.0 * s.air.relative_humidity as f64 * 2337.0);
}

/// A white-or-black greyscale PNG of w × h.
fn write_png(path: &Path, w: u32, h: u32, value: u8) {
    image::GrayImage::from_pixel(w, h, image::Luma([value]))
        .save(path)
        .unwrap();
}

fn masked_box(mask: &str) -> Boundary {
    Boundary::Box {
        min: [0.0, 0.0, 0.0],
        max: [0.1, 0.05, 0.01],
        temperature: Some(4.0),
        heat_conductivity: 1.0,
        thermal: Thermal::Fixed,
        density: 2500.0,
        heat_capacity: 840.0,
        texture: Some(TextureSettings {
            texel_size: 0.002,
            mask: Some(mask.into()),
            mask_normal: Some([0.0, 0.0, 1.0]),
            ..Default::default()
        }),
    }
}

/// The fraction of the +z face's texels that hold no film.
fn clear_share(atlas: &TexelAtlas) -> f64 {
    let front: Vec<usize> = (0..atlas.texel_count())
        .filter(|&t| atlas.normals[t].z > 0.99)
        .collect();
    front
        .iter()
        .filter(|&&t| atlas.max_masses[t] == 0.0)
        .count() as f64
        / front.len() as f64
}

#[test]
fn a_mask_without_a_file_falls_back_to_the_embedded_asset_and_a_missing_one_is_named() {
    let build = |b: Boundary, dir: Option<&Path>| {
        TexelAtlas::build(&[b], 0.01, 0.02, dir, &Default::default())
    };
    // No `masks/` in the working directory (the repository root) nor in an empty folder: the
    // embedded logo, also spelt with its `assets/` prefix.
    let dir = tempfile::tempdir().unwrap();
    for path in ["masks/sphlux_logo.png", "assets/masks/sphlux_logo.png"] {
        for scene_dir in [None, Some(dir.path())] {
            let a = build(masked_box(path), scene_dir).unwrap();
            let share = clear_share(&a);
            assert!(share > 0.15 && share < 0.6, "{path}: {share}");
        }
    }
    // A file on disk wins over the embedded one of the same path.
    std::fs::create_dir(dir.path().join("masks")).unwrap();
    write_png(&dir.path().join("masks/sphlux_logo.png"), 4, 2, 0);
    let a = build(masked_box("masks/sphlux_logo.png"), Some(dir.path())).unwrap();
    assert_eq!(clear_share(&a), 1.0);
    // Neither a file nor an embedded asset: the error names the key and the file.
    let e = build(masked_box("masks/no_such_logo.png"), Some(dir.path())).unwrap_err();
    assert_eq!(e.path, "boundaries.0.texture.mask", "{e}");
    assert!(e.message.contains("no_such_logo.png"), "{e}");
    // A broken file on disk is not replaced by the embedded one either.
    std::fs::write(dir.path().join("masks/sphlux_logo.png"), b"not a png").unwrap();
    let e = build(masked_box("masks/sphlux_logo.png"), Some(dir.path())).unwrap_err();
    assert_eq!(e.path, "boundaries.0.texture.mask", "{e}");
    assert!(e.message.contains("sphlux_logo.png"), "{e}");
}

const MIRROR_SCENE: &str = r#"
[simulation]
particle_spacing = 0.01

[[fluids]]
shape = { kind = "sphere", center = [0.0, 0.2, 0.0], radius = 0.02 }

[[boundaries]]
kind = "box"
min = [0.0, 0.0, 0.0]
max = [0.1, 0.05, 0.02]
temperature = 4.0
texture = { texel_size = 0.002, mask = "MASK", mask_normal = [0.0, 0.0, 1.0] }
"#;

#[test]
fn a_scene_files_relative_mask_is_found_beside_it_and_replays() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("scenes");
    std::fs::create_dir_all(folder.join("img")).unwrap();
    // An all-black mask beside the scene: every front texel clear.
    write_png(&folder.join("img/logo.png"), 8, 4, 0);
    let file = folder.join("mirror.toml");
    std::fs::write(&file, MIRROR_SCENE.replace("MASK", "img/logo.png")).unwrap();
    let loaded = scene::load(file.to_str().unwrap()).unwrap();
    let mask = loaded.settings.boundaries[0]
        .texture()
        .unwrap()
        .mask
        .clone()
        .unwrap();
    assert!(Path::new(&mask).is_absolute(), "{mask}");
    assert!(Path::new(&mask).is_file(), "{mask}");
    assert!(mask.ends_with("logo.png"), "{mask}");
    // The atlas finds it whatever folder it is given (the scene's, none = the working one).
    for scene_dir in [None, loaded.base_dir.as_deref()] {
        let (atlas, _) = scene_atlas(&loaded.settings, scene_dir);
        assert_eq!(clear_share(&atlas), 1.0);
    }
    // A run's run.json records the resolved path and replays with it.
    let path = loaded.camera_path().unwrap();
    let settings = replay::replayable(&loaded.settings, &path);
    let record = serde_json::json!({ "scene": "mirror", "settings": settings });
    let run = dir.path().join("out/run.json");
    std::fs::create_dir_all(run.parent().unwrap()).unwrap();
    std::fs::write(&run, serde_json::to_vec_pretty(&record).unwrap()).unwrap();
    let replayed: LoadedScene = scene::load(run.to_str().unwrap()).unwrap();
    assert_eq!(replayed.settings.boundaries, loaded.settings.boundaries);
    let (atlas, _) = scene_atlas(&replayed.settings, replayed.base_dir.as_deref());
    assert_eq!(clear_share(&atlas), 1.0);
    // A mask that is not beside the scene is left as written (the embedded logo here) …
    std::fs::write(&file, MIRROR_SCENE.replace("MASK", "masks/sphlux_logo.png")).unwrap();
    let loaded = scene::load(file.to_str().unwrap()).unwrap();
    assert_eq!(
        loaded.settings.boundaries[0]
            .texture()
            .unwrap()
            .mask
            .as_deref(),
        Some("masks/sphlux_logo.png")
    );
    let (atlas, _) = scene_atlas(&loaded.settings, loaded.base_dir.as_deref());
    let share = clear_share(&atlas);
    assert!(share > 0.15 && share < 0.6, "{share}");
    // … and one that is nowhere is refused at its key, naming the file.
    std::fs::write(&file, MIRROR_SCENE.replace("MASK", "img/missing.png")).unwrap();
    let loaded = scene::load(file.to_str().unwrap()).unwrap();
    let setup = SolverSetup::from_settings(&loaded.settings);
    let e = TexelAtlas::build(
        &loaded.settings.boundaries,
        setup.params.spacing,
        setup.params.h,
        loaded.base_dir.as_deref(),
        &setup.boundary,
    )
    .unwrap_err();
    assert_eq!(e.path, "boundaries.0.texture.mask", "{e}");
    assert!(e.message.contains("missing.png"), "{e}");
}
