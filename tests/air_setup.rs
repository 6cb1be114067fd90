//! The air phase's set-up (ch. 4): humidity (Eq. 4.4, 4.5) against reference values, the
//! `[air]` settings (scene files, `--set`, errors), and the grid, solid cells, inlets and
//! initial state of the built-in air scenes against values worked out by hand from their
//! geometry. No GPU.

use glam::DVec3;
use sphlux::air::humidity::*;
use sphlux::air::setup::{cell_of, AirSetup};
use sphlux::air::{CellKind, FaceBoundary};
use sphlux::scene;
use sphlux::settings::{
    apply_override, parse_settings, AirSettings, FaceKind, InletShapeSettings, Settings,
};
use sphlux::sim::gpu::grid::NeighbourGrid;
use sphlux::sim::setup::{sample_boundaries, SolverParams};

/// IAPWS-IF97's saturation pressure (region 4, Eq. 30), T in K → Pa: an independent reference
/// for Magnus's formula (Wagner et al. 2000).
fn iapws_if97_psat(t_k: f64) -> f64 {
    let n = [
        0.116_705_214_527_67e4,
        -0.724_213_167_032_06e6,
        -0.170_738_469_400_92e2,
        0.120_208_247_024_70e5,
        -0.323_255_503_223_33e7,
        0.149_151_086_135_30e2,
        -0.482_326_573_615_91e4,
        0.405_113_405_420_57e6,
        -0.238_555_575_678_49,
        0.650_175_348_447_98e3,
    ];
    let th = t_k + n[8] / (t_k - n[9]);
    let a = th * th + n[0] * th + n[1];
    let b = n[2] * th * th + n[3] * th + n[4];
    let c = n[5] * th * th + n[6] * th + n[7];
    let x = 2.0 * c / (-b + (b * b - 4.0 * a * c).sqrt());
    x.powi(4) * 1e6
}

#[test]
fn magnus_against_iapws_reference_values() {
    // The reference itself, transcribed right: IAPWS tables give 2339.2 Pa at 20 °C and
    // 101 418 Pa at 100 °C.
    assert!((iapws_if97_psat(293.15) / 2339.2 - 1.0).abs() < 1e-4);
    assert!((iapws_if97_psat(373.15) / 101_418.0 - 1.0).abs() < 1e-4);
    // Eq. 4.5 at its constants' anchor: exactly 611.2 Pa at 0 °C.
    assert_eq!(saturation_pressure(0.0), 611.2);
    // Near room temperature Magnus is good to a few tenths of a percent (−0.28 % at 20 °C).
    let at20 = saturation_pressure(20.0) / 2339.2 - 1.0;
    assert!(at20.abs() < 4e-3, "20 °C: {:.3} %", 100.0 * at20);
    // Over 0…50 °C (its fitted range holds −45…60 °C): within 0.5 % everywhere.
    let worst = (0..=50)
        .map(|t| {
            let t = t as f64;
            (saturation_pressure(t) / iapws_if97_psat(t + 273.15) - 1.0).abs()
        })
        .fold(0.0, f64::max);
    assert!(worst < 5e-3, "worst {:.3} % over 0…50 °C", 100.0 * worst);
    // Outside it Magnus drifts: 2.5 % high at the boiling point (documented, design note A27).
    let at100 = saturation_pressure(100.0) / 101_325.0 - 1.0;
    assert!(
        at100 > 0.02 && at100 < 0.03,
        "100 °C: {:.2} %",
        100.0 * at100
    );
}

#[test]
fn ideal_gas_vapour_pressure_uses_kelvin() {
    // Eq. 4.4 corrected: p = ρ_c R_w (T + 273.15). One gram per m³ at 20 °C: 135.3 Pa.
    assert!((vapour_pressure(1e-3, 20.0) - 1e-3 * 461.5 * 293.15).abs() < 1e-9);
    // The misprinted (T − 273.15) would be negative here.
    assert!(vapour_pressure(1e-3, 20.0) > 0.0);
    // p ∝ T_K at fixed ρ_c: doubling the absolute temperature doubles the pressure.
    let ratio = vapour_pressure(0.01, 2.0 * 293.15 - 273.15) / vapour_pressure(0.01, 20.0);
    assert!((ratio - 2.0).abs() < 1e-12);
    // Saturation vapour density at 20 °C: tables give 17.3 g/m³ (17.29 from IAPWS 2339.2 Pa).
    let rho = saturation_density(20.0) * 1e3;
    assert!((rho / 17.3 - 1.0).abs() < 5e-3, "{rho} g/m³");
    let from_iapws = iapws_if97_psat(293.15) / (461.5 * 293.15) * 1e3;
    assert!(
        (rho / from_iapws - 1.0).abs() < 4e-3,
        "{rho} vs {from_iapws}"
    );
}

#[test]
fn relative_humidity_and_vapour_density_round_trip() {
    for t in [-10.0, 4.0, 20.0, 30.0, 45.0, 80.0] {
        for rh in [0.0, 0.05, 0.5, 0.95, 1.0] {
            let rho = vapour_density(rh, t);
            assert!(
                (relative_humidity(rho, t) - rh).abs() < 1e-12,
                "{t} °C {rh}"
            );
            assert!((vapour_pressure(rho, t) - rh * saturation_pressure(t)).abs() < 1e-9);
        }
    }
    // Warmer air holds more vapour: the same ρ_c is drier at a higher temperature.
    let rho = vapour_density(0.8, 20.0);
    assert!(relative_humidity(rho, 30.0) < 0.8 && relative_humidity(rho, 10.0) > 1.0);
}

fn load(name: &str) -> Settings {
    scene::load(name)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .settings
}

fn setup(s: &Settings) -> AirSetup {
    AirSetup::from_settings(s)
        .unwrap_or_else(|e| panic!("{}: {e:?}", s.name))
        .expect("air enabled")
}

const AIR_SCENES: [&str; 2] = ["warm_plume", "moist_inlet"];

#[test]
fn the_air_scenes_grids_are_aligned_with_the_sph_grid() {
    for name in AIR_SCENES {
        let s = load(name);
        let a = setup(&s);
        let p = SolverParams::from_settings(&s);
        let g = &a.grid;
        assert!(g.k >= 2, "{name}: k = {}", g.k);
        assert_eq!(g.dx, g.k as f64 * p.h, "{name}: Δx = k h");
        assert!(g.dims.max_element() <= 64, "{name}: {:?}", g.dims);
        // Origin = the SPH domain's lower corner = the SPH neighbour grid's origin (f32 on the
        // GPU: the same f32).
        assert_eq!(g.origin, p.domain_min, "{name}");
        let sph = NeighbourGrid::over_domain(&p).unwrap();
        assert_eq!(g.origin.as_vec3(), sph.origin, "{name}");
        // Whole SPH cells per air cell: air cell (3, 2, 1) starts at SPH cell k·(3, 2, 1) …
        let corner = g.origin + DVec3::new(3.0, 2.0, 1.0) * g.dx + 0.25 * p.h;
        let sph_cell = ((corner.as_vec3() - sph.origin) / sph.h).floor();
        assert_eq!(sph_cell.to_array(), [3.0, 2.0, 1.0].map(|c| c * g.k as f32));
        // … and the grid covers the domain (up to 1e-4 Δx of f32 rounding), with less than a
        // cell to spare.
        let over = g.max_corner() - p.domain_max;
        assert!(
            over.cmpge(DVec3::splat(-1e-4 * g.dx)).all() && over.cmplt(DVec3::splat(g.dx)).all(),
            "{name}: {over}"
        );
        assert!(a
            .describe()
            .contains(&format!("{}×{}×{} cells", g.dims.x, g.dims.y, g.dims.z)));
    }
}

#[test]
fn warm_plume_room_is_air_its_plate_solid_and_outside_solid() {
    let s = load("warm_plume");
    let a = setup(&s);
    let g = &a.grid;
    // Worked out from the scene file: h = 0.01, Δx = 0.02 from (−0.02, −0.02, −0.02); the
    // domain is the room (0.4 × 0.48 × 0.4) with 2h around and half its height on top.
    assert_eq!((g.k, g.dims.to_array()), (2, [22, 38, 22]));
    assert_eq!(g.faces, [FaceBoundary::Closed; 6]);
    // Cells i = 1..=20, j = 1..=24, k = 1..=20 are the room; the rest lies outside it (solid).
    let in_room = |i: usize, j: usize, k: usize| {
        (1..=20).contains(&i) && (1..=24).contains(&j) && (1..=20).contains(&k)
    };
    // The hot plate (0.14…0.26, 0…0.02, 0.14…0.26): cells 8..=13, 1, 8..=13.
    let plate =
        |i: usize, j: usize, k: usize| (8..=13).contains(&i) && j == 1 && (8..=13).contains(&k);
    // The inlet box (0.16…0.24, 0.04…0.06, 0.16…0.24): centres 0.17…0.23 at y 0.05.
    let inlet =
        |i: usize, j: usize, k: usize| (9..=12).contains(&i) && j == 3 && (9..=12).contains(&k);
    for c in 0..g.cell_count() {
        let (i, j, k) = g.cell_coords(c);
        let expected = if !in_room(i, j, k) || plate(i, j, k) {
            CellKind::Solid
        } else if inlet(i, j, k) {
            CellKind::Inlet
        } else {
            CellKind::Air
        };
        assert_eq!(a.fields.kind[c], expected, "cell ({i}, {j}, {k})");
        assert_eq!(a.solid[c], expected == CellKind::Solid);
    }
    assert_eq!(a.air_cell_count(), 20 * 24 * 20 - 36 - 16);
    assert_eq!(
        a.inlet_cells,
        vec![{
            let mut v: Vec<usize> = (0..g.cell_count())
                .filter(|&c| {
                    let (i, j, k) = g.cell_coords(c);
                    inlet(i, j, k)
                })
                .collect();
            v.sort();
            v
        }]
    );
    // Every cell holding one of the plate's boundary particles is solid.
    let p = SolverParams::from_settings(&s);
    for q in sample_boundaries(&s.boundaries[1..2], p.spacing, p.h) {
        let c = cell_of(g, q.as_dvec3()).unwrap();
        assert!(a.solid[c], "plate particle {q} in an air cell");
    }
}

#[test]
fn moist_inlet_is_open_but_its_floor_and_blows_from_a_disc() {
    let s = load("moist_inlet");
    let a = setup(&s);
    let g = &a.grid;
    // h = 0.01, Δx = 0.02; no container, so the domain has a margin of 2h + half the scene's
    // extent (0.2 m): x, z from −0.22 to 0.22, y from −0.13 to 0.185.
    assert_eq!((g.k, g.dims.to_array()), (2, [22, 16, 22]));
    let mut faces = [FaceBoundary::Open; 6];
    faces[2] = FaceBoundary::Closed;
    assert_eq!(g.faces, faces);
    assert!(
        a.describe().contains("open, closed min_y"),
        "{}",
        a.describe()
    );
    // The plate (±0.1, −0.01…0, ±0.1): cells 6..=15 × 6 × 6..=15, nothing else solid.
    for c in 0..g.cell_count() {
        let (i, j, k) = g.cell_coords(c);
        let plate = (6..=15).contains(&i) && j == 6 && (6..=15).contains(&k);
        assert_eq!(a.solid[c], plate, "cell ({i}, {j}, {k})");
    }
    // The disc (centre (0, 0.12, 0), radius 0.04, one cell thick): the 12 cells at j = 12
    // whose centres (±0.01, ±0.03) lie within 0.04 of the axis.
    assert_eq!(a.inlet_cells.len(), 1);
    assert_eq!(a.inlet_cells[0].len(), 12);
    for &c in &a.inlet_cells[0] {
        let (i, j, k) = g.cell_coords(c);
        assert_eq!(j, 12);
        let r = g.cell_centre(i, j, k) * DVec3::new(1.0, 0.0, 1.0);
        assert!(r.length() < 0.04, "{r}");
        assert_eq!(a.fields.kind[c], CellKind::Inlet);
        assert_eq!(a.fields.cell_velocity[c], [0.0, -0.30000001192092896, 0.0]);
    }
    // Inlet air: 30 °C at 95 % (the design note's ρ_sat(30 °C) = 30.26 g/m³).
    let inlet = &a.inlets[0];
    assert_eq!(inlet.temperature, 30.0);
    assert!((inlet.vapour * 1e3 / (0.95 * 30.26) - 1.0).abs() < 1e-3);
    let c = a.inlet_cells[0][0];
    assert_eq!(
        (a.fields.temperature[c], a.fields.vapour[c]),
        (30.0, inlet.vapour)
    );
}

#[test]
fn initial_air_and_parameters_follow_the_settings() {
    let s = load("warm_plume");
    let a = setup(&s);
    // Still air at 20 °C and 40 %: ρ_c = 0.4 × 17.24 g/m³ (design note's table).
    let c = a.fields.kind.iter().position(|k| k.is_air()).unwrap();
    assert_eq!(a.fields.temperature[c], 20.0);
    assert!((a.fields.vapour[c] * 1e3 / (0.4 * 17.24) - 1.0).abs() < 1e-3);
    assert!((relative_humidity(a.fields.vapour[c], 20.0) - 0.4).abs() < 1e-6);
    assert!(a.fields.velocity.iter().flatten().all(|v| *v == 0.0));
    let p = &a.params;
    assert_eq!(p.ambient_vapour, a.fields.vapour[c]);
    // β = |g| / T_amb(K) = 9.81 / 293.15; a_air = κ / (ρ C) = 0.0257 / (1.204 · 1005).
    assert!((p.beta - 9.81 / 293.15).abs() < 1e-6, "{}", p.beta);
    assert!((p.heat_diffusivity - 2.1240e-5).abs() < 1e-8);
    assert_eq!(p.gravity, [0.0, -9.8100004196167, 0.0]);
    assert!((p.vorticity - 0.2).abs() < 1e-7);
    assert_eq!(p.pressure_max_iterations, 200);
    // Given values win over the derived ones.
    let s = apply_override(&s, "air.buoyancy.beta=0.1").unwrap();
    let s = apply_override(&s, "air.heat_diffusivity=1e-3").unwrap();
    let b = setup(&s);
    assert!((b.params.beta - 0.1).abs() < 1e-7);
    assert!((b.params.heat_diffusivity - 1e-3).abs() < 1e-10);
    // Off: no air.
    let off = apply_override(&s, "air.enabled=false").unwrap();
    assert!(AirSetup::from_settings(&off).unwrap().is_none());
}

#[test]
fn the_default_cell_size_keeps_to_the_cell_count() {
    for (name, cells) in [("dam_break", 64u32), ("dam_break", 16), ("tiny", 64)] {
        let s = apply_override(&load(name), "air.enabled=true").unwrap();
        let s = apply_override(&s, &format!("air.cells={cells}")).unwrap();
        let a = setup(&s);
        let g = &a.grid;
        assert!(g.dims.max_element() <= cells, "{name}: {:?}", g.dims);
        assert!(g.k >= 2);
        // The smallest such k: one less would exceed the count (or break k ≥ 2).
        let p = SolverParams::from_settings(&s);
        let longest = (p.domain_max - p.domain_min).max_element();
        assert!(g.k == 2 || (longest / ((g.k - 1) as f64 * p.h)).ceil() > cells as f64);
    }
    // A given cell size is rounded to a whole multiple of h, with a warning.
    let s = apply_override(&load("warm_plume"), "air.cell_size=0.033").unwrap();
    assert_eq!(setup(&s).grid.k, 3);
    let w = s.warnings();
    assert!(
        w.iter()
            .any(|w| w.field == "air.cell_size" && w.message.contains("0.0300")),
        "{w:?}"
    );
    let s = apply_override(&s, "air.cell_size=0.03").unwrap();
    assert_eq!(setup(&s).grid.k, 3);
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
}

#[test]
fn air_settings_parse_from_a_scene_file_and_by_set() {
    let text = "[air]\nenabled = true\nboundary = \"open\"\ntemperature = 25\n\n\
                [[air.inlets]]\nshape = { kind = \"disc\", centre = [0, 0.1, 0], normal = [0, 1, 0], radius = 0.05 }\nvelocity = [0, 1, 0]\n";
    let s = parse_settings(text, "a.toml", "a").unwrap();
    assert!(s.air.enabled);
    assert_eq!(s.air.boundary.as_array(), [FaceKind::Open; 6]);
    assert_eq!(s.air.temperature, 25.0);
    assert!(matches!(
        s.air.inlets[0].shape,
        InletShapeSettings::Disc { radius, .. } if radius == 0.05
    ));
    // A table of faces: the missing ones closed.
    let s = parse_settings("[air]\nboundary = { max_y = \"open\" }\n", "b.toml", "b").unwrap();
    let mut faces = [FaceKind::Closed; 6];
    faces[3] = FaceKind::Open;
    assert_eq!(s.air.boundary.as_array(), faces);
    // `--set` one face, all faces, a nested value; the tree survives a scene file.
    let s = apply_override(&s, "air.boundary.min_x=open").unwrap();
    assert_eq!(s.air.boundary.min_x, FaceKind::Open);
    let s = apply_override(&s, "air.boundary=closed").unwrap();
    assert_eq!(s.air.boundary.as_array(), [FaceKind::Closed; 6]);
    let s = apply_override(&s, "air.pressure.max_iterations=50").unwrap();
    assert_eq!(s.air.pressure.max_iterations, 50);
    let s = apply_override(&s, "air.inlets=[{ shape = { kind = \"box\", min = [0, 0, 0], max = [0.1, 0.1, 0.1] }, relative_humidity = 0.9 }]").unwrap();
    assert_eq!(s.air.inlets[0].relative_humidity, Some(0.9));
    let written = toml::to_string(&s).unwrap();
    assert_eq!(parse_settings(&written, "w.toml", "w").unwrap().air, s.air);
    assert_eq!(Settings::default().air, AirSettings::default());
}

#[test]
fn bad_air_settings_name_their_field_and_line() {
    for (text, field, line, needle) in [
        ("[air]\nrelative_humidity = 1.5\n", "air.relative_humidity", 2, "[0, 1]"),
        ("[air]\ncell_size = -0.1\n", "air.cell_size", 2, "positive"),
        ("[air]\n\n[air.pressure]\ntolerance = 0\n", "air.pressure.tolerance", 4, "(0, 1)"),
        ("[air]\ntemperature = -300\n", "air.temperature", 2, "absolute zero"),
        ("[air]\nboundary = \"ajar\"\n", "air.boundary", 2, "`open`"),
        ("[air]\nboundary = { top = \"open\" }\n", "air.boundary", 2, "max_y"),
        (
            "[[air.inlets]]\nshape = { kind = \"box\", min = [0, 0, 0], max = [1, 1, 1] }\nrelative_humidity = -0.1\n",
            "air.inlets.0.relative_humidity",
            3,
            "[0, 1]",
        ),
        (
            "[[air.inlets]]\nshape = { kind = \"disc\", center = [0, 0, 0], normal = [0, 0, 0], radius = 1 }\n",
            "air.inlets.0.shape.normal",
            2,
            "non-zero",
        ),
        (
            "[simulation]\nparticle_spacing = 0.01\n[air]\nenabled = true\ncell_size = 0.03\n",
            "air.cell_size",
            5,
            "2h",
        ),
    ] {
        let e = parse_settings(text, "bad.toml", "bad").unwrap_err();
        let msg = e.to_string();
        assert!(
            e.field().is_some_and(|f| f.starts_with(field)),
            "{text}: {msg}"
        );
        assert_eq!(e.position().map(|p| p.0), Some(line), "{text}: {msg}");
        assert!(msg.contains(needle), "{text}: {msg}");
    }
    // The same through `--set`, naming the field.
    let base = load("warm_plume");
    for (assignment, needle) in [
        ("air.relative_humidity=2", "air.relative_humidity"),
        (
            "air.inlets.0.relative_humidity=1.01",
            "air.inlets.0.relative_humidity",
        ),
        ("air.cells=1", "air.cells"),
        ("air.boundary.top=open", "top"),
        ("air.density=0", "air.density"),
    ] {
        let e = apply_override(&base, assignment)
            .expect_err(assignment)
            .to_string();
        assert!(e.contains(needle), "{assignment}: {e}");
    }
    // What needs the solver's domain: the set-up names the field.
    let outside = apply_override(
        &base,
        "air.inlets.0.shape={ kind = \"box\", min = [5, 5, 5], max = [6, 6, 6] }",
    )
    .unwrap();
    let e = AirSetup::from_settings(&outside).unwrap_err();
    assert_eq!(e.path, "air.inlets.0.shape", "{e:?}");
    assert!(e.message.contains("no cell centre"), "{e:?}");
    // An inlet inside the hot plate blows nothing.
    let buried = apply_override(
        &base,
        "air.inlets.0.shape={ kind = \"box\", min = [0.15, 0.005, 0.15], max = [0.25, 0.015, 0.25] }",
    )
    .unwrap();
    let e = AirSetup::from_settings(&buried).unwrap_err();
    assert_eq!(e.path, "air.inlets.0.shape", "{e:?}");
    assert!(e.message.contains("solid"), "{e:?}");
}

#[test]
fn restarts_are_needed_for_the_grid_faces_inlet_count_and_heat_capacity_only() {
    let a = load("warm_plume").air;
    let edit = |f: &dyn Fn(&mut AirSettings)| {
        let mut b = a.clone();
        f(&mut b);
        AirSettings::needs_restart(&a, &b)
    };
    assert!(!edit(&|_| {}));
    assert!(edit(&|b| b.cells = 32));
    assert!(edit(&|b| b.cell_size = Some(0.04)));
    assert!(edit(&|b| b.boundary.max_y = FaceKind::Open));
    assert!(edit(&|b| b.inlets.clear()));
    assert!(edit(&|b| b.enabled = false));
    assert!(edit(&|b| b.density = 1.0));
    assert!(edit(&|b| b.heat_capacity = 700.0));
    assert!(edit(&|b| b.heat_conductivity = 0.03));
    assert!(!edit(&|b| b.temperature = 25.0));
    assert!(!edit(&|b| b.buoyancy.alpha = 1.0));
    assert!(!edit(&|b| b.vorticity = 0.0));
    assert!(!edit(&|b| b.inlets[0].velocity = [0.0, 1.0, 0.0]));
    assert!(!edit(&|b| b.inlets[0].relative_humidity = Some(1.0)));
}
