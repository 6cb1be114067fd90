//! The ch. 4 air scenes end to end, through the binary: the headless frames show the air moving
//! and `run.json` says what it did, against the inlet's analytic vapour budget.

mod common;
use common::run::sphlux;

use sphlux::air::humidity::vapour_density;

/// Runs `scene` headless at 64×48 for frames 0 and `last` and returns run.json and the two
/// frames' pixels.
fn run(scene: &str, last: u32) -> (serde_json::Value, Vec<u8>, Vec<u8>) {
    let dir = tempfile::tempdir().unwrap();
    let out = sphlux()
        .args([scene, "--headless", "--out"])
        .arg(dir.path())
        .args(["--set", "output.width=64", "--set", "output.height=48"])
        .args([
            "--frame-step",
            &last.to_string(),
            "--frame-end",
            &last.to_string(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{scene}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("run.json")).unwrap()).unwrap();
    let pixels = |i: u32| {
        image::open(dir.path().join(format!("frame_{i:05}.png")))
            .unwrap()
            .to_rgb8()
            .into_raw()
    };
    (report, pixels(0), pixels(last))
}

fn air_stat(report: &serde_json::Value, frame: usize, key: &str) -> f64 {
    report["frames"][frame]["air"][key]
        .as_f64()
        .unwrap_or_else(|| panic!("frames.{frame}.air.{key} in {report}"))
}

/// Pixels that differ by more than 8 of 255 in some channel.
fn changed_pixels(a: &[u8], b: &[u8]) -> usize {
    a.chunks(3)
        .zip(b.chunks(3))
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 8))
        .count()
}

/// `moist_inlet`: a disc inlet of radius 4 cm on 2 cm cells holds the 12 cells whose centres lie
/// within 4 cm of its centre (4 at 1.4 cm, 8 at 3.2 cm): 12 × (2 cm)² = 4.8e-3 m² of outlet
/// blowing 0.3 m/s of 30 °C / 95 % air. Until the jet reaches an open face (it reaches the
/// plate 12 cm below after ~0.4 s, the sides later), the air leaving the domain is the room's
/// 20 °C / 50 % air, and the air the inlet draws in at its top is too, so the vapour in the
/// grid grows by Q (ρ_in − ρ_room) per second with Q = 4.8e-3 m² · 0.3 m/s (the advection's
/// inflow/outflow accounting, Alg. 4.1 line 9). What else moves the count: the cells the cold
/// drop's particles enter or leave turn liquid or air, and a liquid cell keeps its vapour out of
/// the air's total (design note A9) until it is air again; 1–3 cells of room air are
/// 0.07–0.2 µg, 1–4 % of the 0.1 s budget (measured −1.4 % at 0.1 s, −4.7 % at 0.2 s, −0.5 %
/// after 1 s, when the parked cells are a small part).
#[test]
fn moist_inlet_blows_the_vapour_its_outlet_area_carries() {
    // Frame 3 at 30 fps: 0.1 s.
    let (report, first, last) = run("moist_inlet", 3);
    let t = report["frames"][1]["time_s"].as_f64().unwrap();
    assert!((t - 0.1).abs() < 1e-6, "{t}");
    let q = 12.0 * 0.02 * 0.02 * 0.3;
    let rate = q * (vapour_density(0.95, 30.0) - vapour_density(0.5, 20.0));
    let gained = air_stat(&report, 1, "vapour_mass_kg") - air_stat(&report, 0, "vapour_mass_kg");
    let expected = rate * t;
    eprintln!(
        "moist_inlet: vapour gained {gained:.4e} kg in {t} s, inlet budget {expected:.4e} kg ({:+.2} %)",
        100.0 * (gained / expected - 1.0)
    );
    assert!(
        (gained / expected - 1.0).abs() < 0.05,
        "vapour gained {gained:.4e} kg, the inlet's budget {expected:.4e} kg"
    );
    // The jet leaves the inlet at its speed, and the projection converged on the last step.
    let speed = air_stat(&report, 1, "speed_max_m_s");
    assert!((speed - 0.3).abs() < 0.03, "fastest face {speed} m/s");
    assert_eq!(
        report["frames"][1]["air"]["pressure"]["converged"],
        serde_json::Value::Bool(true),
        "{}",
        report["frames"][1]["air"]
    );
    // The humid air shows: more of the picture changes than the drop could change alone.
    let changed = changed_pixels(&first, &last);
    assert!(
        changed > 40,
        "{changed} pixels changed between t = 0 and 0.2 s"
    );
}

/// `warm_plume`: the inlet blows 45 °C air into a 20 °C room and the plume rises: the air warms
/// (the mean temperature of the air cells grows), the hottest air is the inlet's, and the
/// picture changes above the plate.
#[test]
fn warm_plume_rises_and_warms_the_room() {
    let (report, first, last) = run("warm_plume", 6);
    let t0 = air_stat(&report, 0, "temperature_mean_c");
    let t1 = air_stat(&report, 1, "temperature_mean_c");
    assert!((t0 - 20.0).abs() < 1e-4, "{t0}");
    assert!(t1 > t0 + 1e-3, "mean air temperature {t0} → {t1} °C");
    let hottest = air_stat(&report, 1, "temperature_max_c");
    assert!(
        hottest > 30.0 && hottest <= 45.0 + 1e-3,
        "hottest air {hottest} °C"
    );
    assert!(air_stat(&report, 1, "speed_max_m_s") > 0.05);
    let changed = changed_pixels(&first, &last);
    assert!(
        changed > 20,
        "{changed} pixels changed between t = 0 and 0.2 s"
    );
}
