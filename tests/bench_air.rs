//! `sphlux bench air` (issue 17 item 9): the arithmetic of the report (medians, ratios, sums),
//! the hardware-independent counts of its scene against the scene's construction, and a tiny
//! run (8³, one step) whose every phase gets a finite time and whose JSON parses. No time is
//! asserted.

mod common;
use common::run::sphlux;

use sphlux::air::setup::AirSetup;
use sphlux::bench::air::{plume_settings, run, AirBenchOptions};
use sphlux::bench::{median, ratio};

#[test]
fn median_and_ratio() {
    assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
    // Even count: the mean of the middle two, whatever the order.
    assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
    assert_eq!(median(&[7.5]), 7.5);
    // One outlier does not move it.
    assert_eq!(median(&[1.0, 1e9, 2.0]), 2.0);
    assert_eq!(median(&[]), 0.0);
    assert_eq!(ratio(6.0, 3.0), 2.0);
    assert_eq!(ratio(1.0, 0.0), 0.0);
    assert_eq!(ratio(1.0, -1.0), 0.0);
}

#[test]
fn the_plume_scenes_air_grid_is_n_cubed_cells_of_2h() {
    for n in [8u32, 16, 32] {
        let s = plume_settings(n).unwrap();
        let a = AirSetup::from_settings(&s).unwrap().expect("air enabled");
        assert_eq!(a.grid.dims.to_array(), [n; 3], "n = {n}");
        assert_eq!(a.grid.k, 2);
        assert!((a.grid.dx - 0.02).abs() < 1e-6, "{}", a.grid.dx);
        // The inlet is there, and the room (open top) is air apart from the plate.
        assert_eq!(a.inlets.len(), 1);
        assert!(!a.inlet_cells[0].is_empty(), "n = {n}");
        assert!(a.air_cell_count() > a.grid.cell_count() / 2, "n = {n}");
    }
}

#[test]
fn a_tiny_run_times_every_phase_and_its_json_parses() {
    let opts = AirBenchOptions {
        sizes: vec![8],
        steps: 1,
        warmup_steps: 1,
        ..Default::default()
    };
    let report = run(&Default::default(), &opts, false).unwrap();
    let text = serde_json::to_string(&report).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let row = &v["steps"][0];
    let phases = row["phases"].as_array().unwrap();
    let names: Vec<&str> = phases
        .iter()
        .map(|p| p["phase"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "step args",
            "classify",
            "forces",
            "advection",
            "diffusion",
            "projection",
            "heat"
        ]
    );
    let finite = |x: &serde_json::Value, what: &str| {
        let x = x
            .as_f64()
            .unwrap_or_else(|| panic!("{what}: {x} is no number"));
        assert!(x.is_finite() && x > 0.0, "{what}: {x}");
        x
    };
    let mut sum = 0.0;
    for p in phases {
        sum += finite(&p["wall_ms"], p["phase"].as_str().unwrap());
        if report.timestamps {
            assert!(p["gpu_ms"].as_f64().is_some_and(f64::is_finite), "{p}");
        } else {
            assert!(p.get("gpu_ms").is_none(), "{p}");
        }
    }
    let r = &report.steps[0];
    // The sums and ratios are of the medians printed beside them.
    assert!((finite(&row["phase_sum_ms"], "sum") - sum).abs() <= 1e-9 * sum);
    finite(&row["air_step_ms"], "air step");
    finite(&row["sph_step_ms"], "SPH step");
    finite(&row["air_over_sph"], "air / SPH");
    assert_eq!(r.air_over_sph, r.air_step_ms / r.sph_step_ms);
    for g in [r.air_step_gpu_ms, r.sph_step_gpu_ms] {
        assert_eq!(g.is_some(), report.timestamps, "{g:?}");
        assert!(g.is_none_or(|g| g.is_finite() && g > 0.0), "{g:?}");
    }
    // Counts: 8³ cells, 3 · 9 · 8² faces; the shared fields hold one f32 per face and five
    // f32 (T_c, ρ_c, kind, solid, φ) and one vec4 (boundary velocity) per cell, plus a few
    // small uniforms and the dispatch arguments.
    assert_eq!(r.dims, [8, 8, 8]);
    assert_eq!((r.cells, r.faces), (512, 3 * 9 * 64));
    let fields = 4 * r.faces + 512 * (5 * 4 + 16);
    assert!(
        r.air_buffer_bytes >= fields && r.air_buffer_bytes < fields + 4096,
        "{} vs {fields}",
        r.air_buffer_bytes
    );
    assert!(r.multigrid_levels >= 2, "{}", r.multigrid_levels);
    assert!(r.particles > 0 && r.boundary_particles > 0);
    // The scene's step converges: the projection stops under the tolerance.
    assert!(r.projection_residual < AirBenchOptions::default().tolerance);
    assert!(r.projection_iterations > 0.0);
    // The recording policy: a few more than the last solve needed, at most the maximum (the
    // extra row records the maximum).
    assert!(r.projection_max_recorded_ms.is_finite() && r.projection_max_recorded_ms > 0.0);
    assert!(
        r.projection_recorded as f64 >= r.projection_iterations
            && r.projection_recorded as f64 <= r.projection_max_recorded,
        "{} {}",
        r.projection_recorded,
        r.projection_max_recorded
    );
    // The solve table keeps both preconditioners.
    let variants: Vec<&str> = report.solves[0]
        .solves
        .iter()
        .map(|s| s.variant.as_str())
        .collect();
    assert_eq!(variants, ["CG", "MG-PCG"]);
}

#[test]
fn the_command_writes_json_to_stdout_or_a_file() {
    let o = sphlux()
        .args(["bench", "air", "--sizes", "8", "--steps", "1", "--json"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["steps"][0]["dims"], serde_json::json!([8, 8, 8]), "{v}");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("air.json");
    let o = sphlux()
        .args(["bench", "air", "--sizes", "8", "--steps", "1", "--json"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("air step (one batch)"), "{text}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(v["solves"][0]["solves"][1]["variant"], "MG-PCG", "{v}");
}
