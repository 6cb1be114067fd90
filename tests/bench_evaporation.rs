//! `sphlux bench evaporation` (issue 18): the thesis's Table 4.1 as the bench carries it, the
//! arithmetic of its columns, and a tiny run (one step of `tests/data/bench_evaporation_tiny.toml`)
//! whose table and JSON hold every column, phase and count. No time is asserted.

mod common;
use common::run::sphlux;

use sphlux::bench::evaporation::{
    columns, run, thesis_rows, EvaporationBenchOptions, PhaseTime, DEFAULT_SCENES, THESIS_TABLE_4_1,
};

const TINY: &str = "tests/data/bench_evaporation_tiny.toml";

#[test]
fn the_thesis_rows_and_their_coupling() {
    let coupling: Vec<f64> = THESIS_TABLE_4_1.iter().map(|r| r.coupling_ms()).collect();
    // Neigh + Heat + Eva; the text's 9, 31, 56 and 95 ms (53 for "Drop", whose columns add to
    // 43).
    assert_eq!(coupling, [9.0, 43.0, 31.0, 56.0, 95.0]);
    let pct: Vec<Option<i64>> = THESIS_TABLE_4_1
        .iter()
        .map(|r| r.coupling_over_ptcl_pct().map(|p| p.round() as i64))
        .collect();
    assert_eq!(pct, [Some(50), Some(239), None, Some(431), Some(45)]);
    // Every default scene stands for a row; the drop for both of its.
    let n: Vec<usize> = DEFAULT_SCENES
        .iter()
        .map(|s| thesis_rows(s).len())
        .collect();
    assert_eq!(n, [2, 1, 1, 1]);
    assert!(thesis_rows("moist_inlet").is_empty());
}

#[test]
fn the_columns_group_the_phases_as_table_4_1() {
    let t = |names: &[(&str, f64)]| -> Vec<PhaseTime> {
        names
            .iter()
            .map(|&(phase, wall_ms)| PhaseTime {
                phase: phase.into(),
                wall_ms,
            })
            .collect()
    };
    let sph = t(&[
        ("time step", 1.0),
        ("grid", 2.0),
        ("density", 4.0),
        ("non-pressure", 8.0),
        ("pcisph", 16.0),
        ("integrate", 32.0),
    ]);
    let air = t(&[
        ("step args", 1.0),
        ("classify", 2.0),
        ("forces", 4.0),
        ("advection", 8.0),
        ("diffusion", 16.0),
        ("projection", 32.0),
        ("heat", 64.0),
    ]);
    let phase = t(&[
        ("texel temperature", 1.0),
        ("wetting history", 2.0),
        ("particle evaporation", 4.0),
        ("texel exchange", 8.0),
        ("emission", 16.0),
        ("merge", 32.0),
    ]);
    let c = columns(&sph, &air, &phase, 0.5);
    assert_eq!(c.ptcl_ms, 63.0);
    assert_eq!(c.neigh_ms, 2.0);
    assert_eq!(c.grid_ms, 63.0);
    assert_eq!(c.heat_ms, 65.0);
    assert_eq!(c.eva_ms, 62.0);
    assert_eq!(c.dtau_ms, 0.5);
}

#[test]
fn a_tiny_run_times_every_phase_and_its_json_parses() {
    let opts = EvaporationBenchOptions {
        scenes: vec![TINY.into()],
        steps: 1,
        warmup_steps: 1,
        ..Default::default()
    };
    let report = run(&Default::default(), &opts, false).unwrap();
    let v = serde_json::to_value(&report).unwrap();
    let row = &v["scenes"][0];
    assert_eq!(row["scene"], "bench_evaporation_tiny", "{row}");
    let names = |key: &str| -> Vec<String> {
        row[key]
            .as_array()
            .unwrap_or_else(|| panic!("{key}: {row}"))
            .iter()
            .map(|p| {
                let ms = p["wall_ms"].as_f64().unwrap();
                assert!(ms.is_finite() && ms > 0.0, "{p}");
                p["phase"].as_str().unwrap().to_string()
            })
            .collect()
    };
    assert_eq!(
        names("sph_phases"),
        [
            "time step",
            "grid",
            "density",
            "non-pressure",
            "pcisph",
            "integrate"
        ]
    );
    assert_eq!(names("air_phases").len(), 7);
    assert_eq!(
        names("phase_stages"),
        [
            "texel temperature",
            "wetting history",
            "particle evaporation",
            "texel exchange",
            "emission",
            "merge"
        ]
    );
    for key in [
        "ptcl_ms", "grid_ms", "neigh_ms", "heat_ms", "eva_ms", "dtau_ms",
    ] {
        let x = row["columns"][key].as_f64().unwrap_or(f64::NAN);
        assert!(x.is_finite() && x > 0.0, "{key}: {row}");
    }
    for key in [
        "coupling_ms",
        "coupling_over_sph_pct",
        "air_phase_ms",
        "air_phase_over_sph_pct",
        "sph_step_batch_ms",
        "air_step_batch_ms",
        "phase_step_batch_ms",
    ] {
        let x = row[key].as_f64().unwrap_or(f64::NAN);
        assert!(x.is_finite() && x > 0.0, "{key}: {row}");
    }
    let r = &report.scenes[0];
    let c = &r.columns;
    // Within rounding: the JSON's parse need not round-trip the last bit.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    assert!(close(r.coupling_ms, c.heat_ms + c.eva_ms), "{row}");
    assert!(close(r.air_phase_ms, c.grid_ms + r.coupling_ms), "{row}");
    let pct = 100.0 * r.coupling_ms / c.ptcl_ms;
    assert!(close(r.coupling_over_sph_pct, pct), "{row}");
    let sph_sum: f64 = r.sph_phases.iter().map(|p| p.wall_ms).sum();
    assert!((c.ptcl_ms - sph_sum).abs() <= 1e-9 * sph_sum);
    // Counts: the scene's drop, plate and 8-cell grid; the plate is textured and seeded.
    assert!(r.particles > 0 && r.boundary_particles > 0);
    assert!(r.particle_capacity >= r.particles + r.seeds as u32);
    assert_eq!(r.air_dims, [8, 8, 8]);
    assert_eq!(r.air_cells_total, 512);
    assert!(r.air_cells > 0 && r.air_cells <= 512);
    assert!(r.texels > 0 && r.charts > 0 && r.seeds > 0, "{row}");
    assert!(r.thesis.is_empty());
}

#[test]
fn the_command_prints_the_table_and_writes_json_to_stdout_or_a_file() {
    let args = [
        "bench",
        "evaporation",
        "--scenes",
        TINY,
        "--steps",
        "1",
        "--warmup",
        "0",
    ];
    let o = sphlux().args(args).arg("--json").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["scenes"][0]["air_dims"],
        serde_json::json!([8, 8, 8]),
        "{v}"
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("evaporation.json");
    let o = sphlux()
        .args(args)
        .arg("--json")
        .arg(&path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    for column in [
        "Ptcl", "Grid", "Neigh", "Heat", "Eva", "dτ", "coupling", "/Ptcl",
    ] {
        assert!(text.contains(column), "{column}: {text}");
    }
    assert!(
        text.contains("texel exchange") && text.contains("air + phase"),
        "{text}"
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    assert!(
        v["scenes"][0]["columns"]["eva_ms"].as_f64().is_some(),
        "{v}"
    );
    // A scene without the phase coupling is refused with a message naming it.
    let o = sphlux()
        .args([
            "bench",
            "evaporation",
            "--scenes",
            "moist_inlet",
            "--steps",
            "1",
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("phase.enabled"), "{stderr}");
}
