//! Validation of the GPU SPH solver against analytic solutions and experiment (dissertation
//! ch. 3; issue 3). Sizes are chosen so that each test takes seconds on the software GPU; the
//! measured errors are printed (run with `--nocapture`) for the closing notes.

use glam::{DVec3, Vec4};

mod common;
use sphlux::gpu::GpuContext;
use sphlux::settings::parse_settings;
use sphlux::sim::gpu::{GpuSolver, SimError, Snapshot};
use sphlux::sim::setup::SolverSetup;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

fn setup(text: &str) -> SolverSetup {
    SolverSetup::from_settings(&parse_settings(text, "validation.toml", "validation").unwrap())
}

fn erf(x: f64) -> f64 {
    // Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7).
    let t = 1.0 / (1.0 + 0.3275911 * x.abs());
    let y = 1.0
        - (((((1.061405429 * t - 1.453152027) * t) + 1.421413741) * t - 0.284496736) * t
            + 0.254829592)
            * t
            * (-x * x).exp();
    if x >= 0.0 {
        y
    } else {
        -y
    }
}

#[test]
fn hydrostatic_tank_settles_with_linear_pressure() {
    // 10×10×10 particles in a 0.2 m tank. Viscosity 3.2e-3 m²/s damps the collapse of the cubic
    // start lattice within the settling second; no surface tension (its cohesion adds a
    // Laplace-like pressure that the hydrostatic law does not have).
    let s = 0.02;
    let setup = setup(
        r#"
[simulation]
particle_spacing = 0.02
[[materials]]
name = "water"
viscosity = 3.2e-3
surface_tension = 0.0
[[fluids]]
shape = { kind = "box", min = [0, 0, 0], max = [0.2, 0.2, 0.2] }
[[boundaries]]
kind = "container"
min = [0, 0, 0]
max = [0.2, 0.3, 0.2]
open_top = true
"#,
    );
    let ctx = gpu();
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let last = solver.advance_to(&ctx, 1.5).unwrap();
    // Average the interior pressure profile over 0.5 s of further snapshots.
    let rho0 = 1000.0;
    let g = 9.81;
    // Per height bin: Σ p, Σ y, count (the expected pressure is taken at the bin's mean height,
    // not its centre: a particle layer off the centre by s/4 would read 5 % off).
    let mut bins = [(0.0f64, 0.0f64, 0usize); 10];
    let mut surface_y = Vec::new();
    let (mut err_avg, mut err_max) = (0.0f64, 0.0f64);
    let snapshots = 10;
    for k in 1..=snapshots {
        let stats = solver.advance_to(&ctx, 1.5 + 0.05 * k as f32).unwrap();
        err_avg = err_avg.max(stats.avg_density_error as f64);
        err_max = err_max.max(stats.max_density_error as f64);
        let snap = solver.snapshot(&ctx).unwrap();
        for (x, f) in snap.position.iter().zip(&snap.fields) {
            // Away from the walls: the central 0.1 m × 0.1 m column.
            if !((0.05..0.15).contains(&x.x) && (0.05..0.15).contains(&x.z)) {
                continue;
            }
            if f.w > 0.5 && x.y > 0.1 {
                surface_y.push(x.y as f64);
            }
            let b = ((x.y as f64 / s) as usize).min(9);
            bins[b].0 += f.y as f64;
            bins[b].1 += x.y as f64;
            bins[b].2 += 1;
        }
        for x in &snap.position {
            assert!(
                x.y > -0.005
                    && x.y < 0.3
                    && (-0.005..0.205).contains(&x.x)
                    && (-0.005..0.205).contains(&x.z),
                "a particle left the tank: {x}"
            );
        }
    }
    assert_eq!(
        last.clamped_total, 0,
        "particles were clamped to the domain"
    );
    // The free surface lies half a spacing above the top particle layer.
    let top = surface_y.iter().sum::<f64>() / surface_y.len() as f64 + 0.5 * s;
    let mut worst = 0.0f64;
    let mut rows = Vec::new();
    let mut profile = Vec::new();
    for (b, (p, sum_y, n)) in bins.iter().enumerate() {
        let centre = (b as f64 + 0.5) * s;
        // Away from the floor (one support radius) and below the surface layers.
        if *n == 0 || centre < 2.0 * s || top - centre < 3.0 * s {
            continue;
        }
        let y = sum_y / *n as f64;
        let depth = top - y;
        let measured = p / *n as f64;
        profile.push((y, measured));
        let expected = rho0 * g * depth;
        let rel = (measured - expected).abs() / expected;
        rows.push(format!(
            "y {y:.3}: p {measured:7.1} Pa, ρ0 g (H − y) {expected:7.1} Pa, {:+.1} %",
            100.0 * (measured / expected - 1.0)
        ));
        worst = worst.max(rel);
    }
    eprintln!(
        "hydrostatic: surface H = {top:.4} m, mean compression {:.3} %, max {:.2} %, worst pressure deviation {:.1} %\n  {}",
        100.0 * err_avg,
        100.0 * err_max,
        100.0 * worst,
        rows.join("\n  ")
    );
    // The law itself, free of the surface estimate: dp/dy = −ρ g with the fluid's mean density
    // (ρ0 times the mean compression).
    let (slope, _) = fit_line(&profile);
    let rho_g = rho0 * (1.0 + err_avg) * g;
    let gradient_err = -slope / rho_g - 1.0;
    eprintln!(
        "hydrostatic: dp/dy = {slope:.0} Pa/m, −ρ g = {:.0} Pa/m ({:+.1} %)",
        -rho_g,
        100.0 * gradient_err
    );
    assert!(rows.len() >= 4, "too few depth bins compared");
    // Measured +1.1 %; without the pressure-gradient correction the column needs 5.6 % more.
    assert!(
        gradient_err.abs() < 0.03,
        "dp/dy deviates {:.1} % from −ρ g",
        100.0 * gradient_err
    );
    assert!(err_avg < 0.01, "mean compression {err_avg} above η");
    assert!(err_max < 0.05, "max compression {err_max}");
    // Measured 4.7 % at worst: the settled column keeps a layered pressure pattern of ±2 %
    // around a surface estimate that is good to a millimetre (1 % at the shallowest bin).
    assert!(
        worst < 0.05,
        "pressure deviates {:.1} % from ρ0 g (H − y)",
        100.0 * worst
    );
}

#[test]
fn dam_break_front_follows_martin_moyce() {
    // The Martin & Moyce (1952) column: a = 0.05715 m wide, 2a high, here 10 particles across
    // (s = a/10) and 10 deep, in a tank 5a long: 2000 particles, about 50 steps.
    let a = 0.05715f64;
    let s = a / 10.0;
    let depth = 10.0 * s;
    let text = format!(
        r#"
[simulation]
particle_spacing = {s}
[[materials]]
name = "water"
viscosity = {nu}
[[fluids]]
shape = {{ kind = "box", min = [0, 0, 0], max = [{a}, {h}, {depth}] }}
[[boundaries]]
kind = "container"
min = [0, 0, 0]
max = [{len}, {top}, {depth}]
open_top = true
"#,
        h = 2.0 * a,
        // Viscosity of 1.6e-4 m²/s: with the default 6.5e-4 the front lags the
        // experiment by 8–12 % for T > 2 (wall and floor friction at this coarse resolution).
        nu = 1.6e-4,
        len = 5.0 * a,
        top = 3.0 * a
    );
    // A copy of ../shared/data/martin_moyce_1952.csv, so that CI's clean clone has it.
    let data = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/martin_moyce_1952.csv"),
    )
    .expect("tests/data/martin_moyce_1952.csv");
    let front: Vec<(f64, f64)> = data
        .lines()
        .filter_map(|l| l.strip_prefix("front,"))
        .map(|l| {
            let (t, z) = l.split_once(',').unwrap();
            (t.parse().unwrap(), z.parse().unwrap())
        })
        .filter(|(t, _)| *t <= 2.5)
        .collect();
    assert!(front.len() >= 8);
    let ctx = gpu();
    let setup = setup(&text);
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let g = 9.81f64;
    let scale = (2.0 * g / a).sqrt();
    let mut worst = 0.0f64;
    let mut rows = Vec::new();
    for (t_nd, z_measured) in &front {
        solver.advance_to(&ctx, (t_nd / scale) as f32).unwrap();
        let snap = solver.snapshot(&ctx).unwrap();
        // Front: the largest x of the fluid, plus half a spacing.
        let x_front = snap.position.iter().map(|p| p.x as f64).fold(0.0, f64::max) + 0.5 * s;
        let z = x_front / a;
        let rel = (z - z_measured).abs() / z_measured;
        worst = worst.max(rel);
        rows.push(format!(
            "T {t_nd:.2}: Z sim {z:.2}, measured {z_measured:.2} ({:+.1} %)",
            100.0 * (z / z_measured - 1.0)
        ));
    }
    eprintln!(
        "dam break front (s = a/10, {} particles): worst {:.1} %\n  {}",
        solver.particle_count(),
        100.0 * worst,
        rows.join("\n  ")
    );
    assert!(
        worst < 0.10,
        "front deviates {:.1} % from Martin & Moyce",
        100.0 * worst
    );
}

/// A fluid block at rest without gravity or walls: nothing moves, only transport acts.
fn still_block(extra_material: &str, fluids: &str, steps_dt: f32) -> String {
    format!(
        r#"
[simulation]
particle_spacing = 0.01
gravity = [0, 0, 0]
time_step = {{ max = {steps_dt} }}
{extra_material}
{fluids}
"#
    )
}

fn concentration_total(s: &Snapshot) -> f64 {
    // Σ v_i c_i with v_i = w_i v (the conserved amount).
    s.position
        .iter()
        .zip(&s.concentration)
        .map(|(p, &c)| p.w as f64 * c as f64)
        .sum()
}

#[test]
fn concentration_step_diffuses_like_erf_and_is_conserved() {
    let d = 1e-3;
    let text = still_block(
        &format!("[[materials]]\nname = \"water\"\nsurface_tension = 0.0\ndiffusivity = {d}\n"),
        "[[fluids]]\nshape = { kind = \"box\", min = [0, 0, 0], max = [0.16, 0.06, 0.06] }\nconcentration = { kind = \"constant\", value = 0.0 }\n\
         [[fluids]]\nshape = { kind = \"box\", min = [0.16, 0, 0], max = [0.32, 0.06, 0.06] }\nconcentration = { kind = \"constant\", value = 1.0 }\n",
        0.004,
    );
    let ctx = gpu();
    let setup = setup(&text);
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let start = solver.snapshot(&ctx).unwrap();
    let total0 = concentration_total(&start);
    let t = 1.0f64;
    let stats = solver.advance_to(&ctx, t as f32).unwrap();
    let snap = solver.snapshot(&ctx).unwrap();
    // Compare the profile along x (interior particles, away from the block's y/z faces, where
    // the neighbourhood is complete) with the erf solution.
    let x0 = 0.16;
    let (mut num, mut den) = (0.0, 0.0);
    let mut max_abs = 0.0f64;
    for (p, &c) in snap.position.iter().zip(&snap.concentration) {
        let interior = (0.02..0.04).contains(&p.y)
            && (0.02..0.04).contains(&p.z)
            && (0.04..0.28).contains(&p.x);
        if !interior {
            continue;
        }
        let exact = 0.5 + 0.5 * erf((p.x as f64 - x0) / (2.0 * (d * t).sqrt()));
        num += (c as f64 - exact).powi(2);
        den += exact.powi(2);
        max_abs = max_abs.max((c as f64 - exact).abs());
    }
    let l2 = (num / den).sqrt();
    let moved = snap.velocity.iter().map(|v| v.length()).fold(0.0, f32::max);
    // Conservation over 1000 steps (t = 4 s at Δt = 4 ms).
    let more = solver.advance_to(&ctx, 4.0).unwrap();
    let total = concentration_total(&solver.snapshot(&ctx).unwrap());
    let drift = (total - total0).abs() / total0;
    eprintln!(
        "diffusion: {} steps to t = 1 s, L2 error {:.2} %, max |Δc| {max_abs:.3}, max speed {moved:.1e} m/s; \
         Σ v c drift after {} steps {drift:.1e}",
        stats.steps,
        100.0 * l2,
        stats.steps + more.steps
    );
    assert!(stats.steps + more.steps >= 1000);
    assert!(l2 < 0.03, "L2 error {l2} against erf");
    assert!(drift < 1e-5, "total concentration drifts by {drift}");
}

#[test]
fn heat_contact_temperature_and_total_heat() {
    // Two blocks at 0 °C and 30 °C with conductivities 1000 and 4000 W/(m K) (artificially
    // large so that diffusion lengths reach several spacings in 0.5 s), C = 1000 J/(kg K): the
    // contact temperature of two semi-infinite bodies is (e1 T1 + e2 T2) / (e1 + e2) with
    // effusivity e = √(κ ρ C), here exactly 20 °C.
    let text = still_block(
        "[[materials]]\nname = \"a\"\nsurface_tension = 0.0\nheat_conductivity = 1000.0\nheat_capacity = 1000.0\n\
         [[materials]]\nname = \"b\"\nsurface_tension = 0.0\nheat_conductivity = 4000.0\nheat_capacity = 1000.0\n",
        "[[fluids]]\nmaterial = \"a\"\nshape = { kind = \"box\", min = [0, 0, 0], max = [0.2, 0.06, 0.06] }\ntemperature = { kind = \"constant\", value = 0.0 }\n\
         [[fluids]]\nmaterial = \"b\"\nshape = { kind = \"box\", min = [0.2, 0, 0], max = [0.4, 0.06, 0.06] }\ntemperature = { kind = \"constant\", value = 30.0 }\n",
        0.004,
    );
    let ctx = gpu();
    let setup = setup(&text);
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let heat = |s: &Snapshot| -> f64 {
        // Σ m C T, m = w ρ0 v (same ρ0 and C for both materials here).
        s.position
            .iter()
            .zip(&s.temperature)
            .map(|(p, &t)| p.w as f64 * t as f64)
            .sum()
    };
    let q0 = heat(&solver.snapshot(&ctx).unwrap());
    solver.advance_to(&ctx, 0.5).unwrap();
    let snap = solver.snapshot(&ctx).unwrap();
    // Interface temperature: the mean of the two particle layers next to x = 0.2, interior only.
    let (mut sum, mut n) = (0.0, 0);
    for (p, &t) in snap.position.iter().zip(&snap.temperature) {
        if (p.x - 0.2).abs() < 0.01 && (0.02..0.04).contains(&p.y) && (0.02..0.04).contains(&p.z) {
            sum += t as f64;
            n += 1;
        }
    }
    let t_contact = sum / n as f64;
    let drift = (heat(&snap) - q0).abs() / q0;
    eprintln!("heat: contact temperature {t_contact:.2} °C (analytic 20.00), total heat drift {drift:.1e}");
    assert!(n >= 4);
    assert!(
        (t_contact - 20.0).abs() < 1.0,
        "contact temperature {t_contact}"
    );
    assert!(drift < 1e-5, "total heat drifts by {drift}");
}

#[test]
fn a_heated_wall_warms_the_fluid_like_the_analytic_solution() {
    // A resting fluid slab (no gravity) on a plate held at 60 °C, fluid at 20 °C. The plate's
    // conductivity equals the fluid's, so Eq. 3.20's harmonic mean couples them like fluid to
    // fluid. Semi-infinite solid with a fixed surface temperature: heat taken up per area
    // Q/A = 2 (T_w − T_0) √(κ ρ C t / π).
    let (kappa, c, rho) = (1000.0f64, 1000.0f64, 1000.0f64);
    let text = format!(
        r#"
[simulation]
particle_spacing = 0.01
gravity = [0, 0, 0]
[[materials]]
name = "water"
surface_tension = 0.0
heat_conductivity = {kappa}
heat_capacity = {c}
[[fluids]]
shape = {{ kind = "box", min = [0, 0, 0], max = [0.1, 0.2, 0.1] }}
temperature = {{ kind = "constant", value = 20.0 }}
[[boundaries]]
kind = "box"
min = [-0.05, -0.03, -0.05]
max = [0.15, 0.0, 0.15]
temperature = 60.0
heat_conductivity = {kappa}
"#
    );
    let ctx = gpu();
    let setup = setup(&text);
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let t = 0.5f64;
    solver.advance_to(&ctx, t as f32).unwrap();
    let snap = solver.snapshot(&ctx).unwrap();
    let v = setup.params.rest_volume();
    let q: f64 = snap
        .temperature
        .iter()
        .zip(&snap.position)
        .map(|(&temp, p)| p.w as f64 * v * rho * c * (temp as f64 - 20.0))
        .sum();
    let area = 0.1 * 0.1;
    let exact = 2.0 * 40.0 * (kappa * rho * c * t / std::f64::consts::PI).sqrt() * area;
    // Temperatures fall monotonically with height (layer means).
    let mut layers = [(0.0f64, 0usize); 20];
    for (p, &temp) in snap.position.iter().zip(&snap.temperature) {
        let k = ((p.y / 0.01) as usize).min(19);
        layers[k].0 += temp as f64;
        layers[k].1 += 1;
    }
    let means: Vec<f64> = layers.iter().map(|(s, n)| s / *n as f64).collect();
    eprintln!(
        "heated wall: heat taken up {q:.1} J, semi-infinite analytic {exact:.1} J ({:+.1} %); layer means {:.1?}",
        100.0 * (q / exact - 1.0),
        &means[..8]
    );
    assert!(
        means.windows(2).take(10).all(|w| w[0] >= w[1] - 1e-3),
        "{means:?}"
    );
    assert!(means[0] > 30.0 && means[0] < 60.0);
    assert!(
        means[19] < 20.5,
        "the top of the slab warmed: {}",
        means[19]
    );
    assert!(
        (q / exact - 1.0).abs() < 0.25,
        "heat taken up {q} vs {exact}"
    );
}

#[test]
fn momentum_is_conserved_without_gravity_and_walls() {
    let text = still_block(
        "[[materials]]\nname = \"water\"\n",
        "[[fluids]]\nshape = { kind = \"box\", min = [0, 0, 0], max = [0.08, 0.06, 0.06] }\nvelocity = [0.3, 0.05, 0]\n\
         [[fluids]]\nshape = { kind = \"box\", min = [0.1, 0, 0], max = [0.18, 0.06, 0.06] }\nvelocity = [-0.3, -0.05, 0]\n",
        0.002,
    );
    let ctx = gpu();
    let setup = setup(&text);
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let momentum = |s: &Snapshot| -> (DVec3, f64) {
        s.position.iter().zip(&s.velocity).fold(
            (DVec3::ZERO, 0.0),
            |(p, a), (x, v): (&Vec4, &Vec4)| {
                let m = x.w as f64;
                (
                    p + m * v.truncate().as_dvec3(),
                    a + m * v.truncate().length() as f64,
                )
            },
        )
    };
    let (p0, a0) = momentum(&solver.snapshot(&ctx).unwrap());
    let stats = solver.advance_to(&ctx, 0.15).unwrap();
    let snap = solver.snapshot(&ctx).unwrap();
    let (p1, _) = momentum(&snap);
    let rel = (p1 - p0).length() / a0;
    let touched = snap.velocity.iter().filter(|v| v.x.abs() < 0.15).count();
    eprintln!("momentum: |ΔP| / Σ m|v| = {rel:.1e} after {} steps ({touched} particles slowed by the collision)", stats.steps);
    assert_eq!(stats.clamped_total, 0, "particles reached the domain edge");
    assert!(touched > 50, "the blocks did not collide");
    assert!(rel < 1e-5, "momentum changed by {rel}");
}

#[test]
fn a_blow_up_stops_the_run_with_a_message() {
    // CFL numbers far beyond stability, a 50 ms step cap, and the adaptive time step switched
    // off (it would otherwise halve the steps until the run survives): the dam break explodes.
    let text = common::run::EXPLODING_SCENE;
    let ctx = gpu();
    let setup = setup(text);
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let mut failure = None;
    for k in 1..=40 {
        match solver.advance_to(&ctx, 0.1 * k as f32) {
            Ok(_) => {}
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
    }
    let e = failure.expect("the run should have been stopped");
    let msg = e.to_string();
    eprintln!("blow-up message: {msg}");
    assert!(matches!(e, SimError::BlewUp { .. }), "{msg}");
    assert!(
        msg.contains("step") && msg.contains("time_step.max"),
        "{msg}"
    );
}

/// Least-squares slope and intercept of y over x.
fn fit_line(pts: &[(f64, f64)]) -> (f64, f64) {
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (x, y) in pts {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx) * (x - mx);
    }
    let slope = sxy / sxx;
    (slope, my - slope * mx)
}

#[test]
fn a_shear_wave_decays_at_the_set_viscosity() {
    // A free block without gravity, u_x = U cos(π y / L_y): the lowest shear mode with
    // stress-free faces at y = 0 and L_y, which decays as e^(−ν k² t), k = π / L_y. Only the
    // viscosity acts (no surface tension, no compression: the flow is divergence-free); the
    // amplitude is projected on the mode in the middle of the block, away from its sheared ends,
    // and fitted over 0.4 s.
    // ν Δt / s² = 0.06 keeps the explicit viscosity stable.
    let nu = 1.5e-3f64;
    let (lx, ly, lz) = (0.3f64, 0.16f64, 0.06f64);
    let text = format!(
        r#"
[simulation]
particle_spacing = 0.01
gravity = [0, 0, 0]
[[materials]]
name = "water"
viscosity = {nu}
surface_tension = 0.0
[[fluids]]
shape = {{ kind = "box", min = [0, 0, 0], max = [{lx}, {ly}, {lz}] }}
"#
    );
    let mut setup = setup(&text);
    let k = std::f64::consts::PI / ly;
    let u0 = 0.02f64;
    for (p, v) in setup
        .fluid
        .position
        .iter()
        .zip(setup.fluid.velocity.iter_mut())
    {
        v.x = (u0 * (k * p.y as f64).cos()) as f32;
    }
    let ctx = gpu();
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let amplitude = |s: &Snapshot| {
        let (mut num, mut den) = (0.0f64, 0.0f64);
        for (p, v) in s.position.iter().zip(&s.velocity) {
            if (p.x as f64 - 0.5 * lx).abs() > 0.05 {
                continue;
            }
            let m = (k * p.y as f64).cos();
            num += v.x as f64 * m;
            den += m * m;
        }
        num / den
    };
    let mut pts = vec![(0.0, amplitude(&solver.snapshot(&ctx).unwrap()).ln())];
    // The bulk's initial rate: after one step on the undisturbed lattice, particles at least h
    // from the free faces decelerate at ∂u/∂t = −ν k² u (the lattice sum of the cos mode is
    // within 1 % of its Taylor term at k h = 0.39).
    let first = solver.advance_to(&ctx, 0.004).unwrap();
    let snap = solver.snapshot(&ctx).unwrap();
    let h = setup.params.h;
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (p, v) in snap.position.iter().zip(&snap.velocity) {
        let y = p.y as f64;
        let z = p.z as f64;
        if (p.x as f64 - 0.5 * lx).abs() > 0.05 || y < h || y > ly - h || z < h || z > lz - h {
            continue;
        }
        let u_start = u0 * (k * y).cos();
        num -= (v.x as f64 - u_start) / first.last_dt as f64 * u_start;
        den += k * k * u_start * u_start;
    }
    let bulk = num / den;
    for i in 1..=8 {
        let t = 0.05 * i as f64;
        solver.advance_to(&ctx, t as f32).unwrap();
        pts.push((t, amplitude(&solver.snapshot(&ctx).unwrap()).ln()));
    }
    let (slope, _) = fit_line(&pts);
    let fitted = -slope / (k * k);
    let decay = (pts.last().unwrap().1 - pts[0].1).exp();
    eprintln!(
        "shear wave: fitted ν {fitted:.4e} m²/s for ν = {nu:.1e} ({:+.1} %), amplitude ×{decay:.3} in 0.4 s; \
         bulk's initial rate gives ν {bulk:.4e} ({:+.1} %)",
        100.0 * (fitted / nu - 1.0),
        100.0 * (bulk / nu - 1.0)
    );
    // The bulk feels exactly ν (measured −0.2 %; ν × 1.1 gives +10 %, the unscaled 2(d+2) form
    // −67 %). The whole wave decays 6.4 % slower: its free faces (y, and z at 6 layers deep)
    // have particles with half a neighbourhood.
    assert!(
        (bulk / nu - 1.0).abs() < 0.03,
        "the bulk's initial rate gives ν {bulk:.3e} vs {nu:.1e}"
    );
    assert!(
        (fitted / nu - 1.0).abs() < 0.12,
        "fitted ν {fitted:.3e} vs {nu:.1e}"
    );
}

#[test]
fn steady_conduction_through_two_layers_meets_the_series_formula() {
    // Two resting layers, conductivities κa and κb = 4κa, between walls held at 0 °C (below a)
    // and 40 °C (above b), each wall as conductive as the layer it touches. In the steady state
    // each layer's profile is linear and the heat flux is continuous: the interface temperature
    // follows from any two bulk points by the series-conductor formula
    //   T_int = (κa/la T_A + κb/lb T_B) / (κa/la + κb/lb),
    // with la, lb their distances to the interface. The pair conductivity across the interface
    // decides whether the bulk lines meet there: the harmonic mean (Eq. 3.20) is the series
    // conductance of a pair half in a, half in b; the arithmetic mean conducts 56 % more and
    // leaves a jump. Starts from the steady profile predicted with the walls' first particle
    // layers (half a spacing outside) as the fixed-temperature planes, so that 1.6 s settles it.
    let (ka, kb) = (625.0f64, 2500.0f64);
    let (s, n) = (0.01f64, 8usize);
    let y_int = n as f64 * s;
    let top = 2.0 * y_int;
    let (t_lo, t_hi) = (0.0f64, 40.0f64);
    // Series conductors from the planes y = −s/2 and top + s/2 to the interface.
    let t_int0 = (ka * t_lo + kb * t_hi) / (ka + kb);
    let g_a = (t_int0 - t_lo) / (y_int + 0.5 * s);
    let (t_start, t_end) = (
        t_lo + 0.5 * s * g_a,
        t_hi - 0.5 * s * (t_hi - t_int0) / (y_int + 0.5 * s),
    );
    let text = format!(
        r#"
[simulation]
particle_spacing = {s}
gravity = [0, 0, 0]
[[materials]]
name = "a"
surface_tension = 0.0
heat_conductivity = {ka}
heat_capacity = 1000.0
[[materials]]
name = "b"
surface_tension = 0.0
heat_conductivity = {kb}
heat_capacity = 1000.0
[[fluids]]
material = "a"
shape = {{ kind = "box", min = [0, 0, 0], max = [0.06, {y_int}, 0.06] }}
temperature = {{ kind = "linear", start = [0, 0, 0], end = [0, {y_int}, 0], start_value = {t_start}, end_value = {t_int0} }}
[[fluids]]
material = "b"
shape = {{ kind = "box", min = [0, {y_int}, 0], max = [0.06, {top}, 0.06] }}
temperature = {{ kind = "linear", start = [0, {y_int}, 0], end = [0, {top}, 0], start_value = {t_int0}, end_value = {t_end} }}
[[boundaries]]
kind = "box"
min = [0, -0.03, 0]
max = [0.06, 0, 0.06]
temperature = {t_lo}
heat_conductivity = {ka}
[[boundaries]]
kind = "box"
min = [0, {top}, 0]
max = [0.06, {wall_top}, 0.06]
temperature = {t_hi}
heat_conductivity = {kb}
"#,
        wall_top = top + 0.03
    );
    let ctx = gpu();
    let setup = setup(&text);
    assert_eq!(setup.fluid.len(), 2 * 6 * 6 * n);
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let layer_means = |snap: &Snapshot| -> Vec<f64> {
        let mut layers = vec![(0.0f64, 0usize); 2 * n];
        for (p, &t) in snap.position.iter().zip(&snap.temperature) {
            let k = ((p.y as f64 / s).floor() as usize).min(2 * n - 1);
            layers[k].0 += t as f64;
            layers[k].1 += 1;
        }
        layers.iter().map(|(sum, c)| sum / *c as f64).collect()
    };
    solver.advance_to(&ctx, 1.2).unwrap();
    let earlier = layer_means(&solver.snapshot(&ctx).unwrap());
    solver.advance_to(&ctx, 1.6).unwrap();
    let snap = solver.snapshot(&ctx).unwrap();
    let means = layer_means(&snap);
    let settling = means
        .iter()
        .zip(&earlier)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // Bulk lines: two layers away from the walls and from the interface.
    let y = |k: usize| (k as f64 + 0.5) * s;
    let line =
        |ks: std::ops::Range<usize>| fit_line(&ks.map(|k| (y(k), means[k])).collect::<Vec<_>>());
    let (ga, ca) = line(2..n - 2);
    let (gb, cb) = line(n + 2..2 * n - 2);
    let (ya, yb) = (y(2), y(2 * n - 3));
    let (ta, tb) = (ga * ya + ca, gb * yb + cb);
    let (la, lb) = (y_int - ya, yb - y_int);
    let series = (ka / la * ta + kb / lb * tb) / (ka / la + kb / lb);
    let (from_a, from_b) = (ga * y_int + ca, gb * y_int + cb);
    let flux_ratio = (ka * ga) / (kb * gb);
    eprintln!(
        "two layers: interface {from_a:.3} °C (from a), {from_b:.3} °C (from b), series formula {series:.3} °C; \
         flux κa g_a / κb g_b = {flux_ratio:.4}; largest change of a layer mean over the last 0.4 s {settling:.3} K\n  layers {means:.2?}"
    );
    // Measured: harmonic mean 31.900 / 31.954 °C against 31.969 °C (jump 0.05 K), settling
    // 0.035 K; the arithmetic mean 32.427 / 31.689 °C against 31.916 °C (jump 0.74 K).
    assert!(settling < 0.06, "not steady: layers moved {settling} K");
    assert!((flux_ratio - 1.0).abs() < 0.015, "flux ratio {flux_ratio}");
    assert!(
        (from_a - from_b).abs() < 0.2,
        "the bulk lines jump by {:.3} K at the interface",
        from_a - from_b
    );
    for (what, t) in [("a", from_a), ("b", from_b)] {
        assert!(
            (t - series).abs() < 0.15,
            "layer {what} meets the interface at {t:.3} °C, the series formula gives {series:.3} °C"
        );
    }
}

#[test]
fn the_solver_s_diffusive_flux_is_minus_d_grad_c_on_a_resting_gradient() {
    // j_d (Eq. 6.13) of a resting block with c = x / 0.16: −D ∇c = (−D / 0.16, 0, 0) wherever the
    // neighbourhood is complete, after the first step (j_d of its start positions).
    let d = 1e-3f64;
    let text = still_block(
        &format!("[[materials]]\nname = \"water\"\nsurface_tension = 0.0\ndiffusivity = {d}\n"),
        "[[fluids]]\nshape = { kind = \"box\", min = [0, 0, 0], max = [0.16, 0.1, 0.1] }\n\
         concentration = { kind = \"linear\", start = [0, 0, 0], end = [0.16, 0, 0], start_value = 0.0, end_value = 1.0 }\n",
        0.004,
    );
    let ctx = gpu();
    let setup = setup(&text);
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    solver.advance_to(&ctx, 0.004).unwrap();
    let snap = solver.snapshot(&ctx).unwrap();
    let expected = glam::DVec3::new(-d / 0.16, 0.0, 0.0);
    let h = setup.params.h as f32;
    let (mut worst, mut checked) = (0.0f64, 0);
    for (p, j) in snap.position.iter().zip(&snap.jd) {
        let inside =
            p.x > h && p.x < 0.16 - h && p.y > h && p.y < 0.1 - h && p.z > h && p.z < 0.1 - h;
        if !inside {
            continue;
        }
        let err = (j.truncate().as_dvec3() - expected).length() / expected.length();
        worst = worst.max(err);
        checked += 1;
    }
    eprintln!(
        "j_d on a linear gradient: worst relative error {worst:.2e} over {checked} particles"
    );
    assert!(checked > 100);
    // Measured 3e-4 (f32 and the flux encoding); without the lattice correction 5.3 %.
    assert!(worst < 0.01, "j_d deviates {worst} from −D∇c");
}

/// A lone particle (spacing 0.01, h = 0.02) with `velocity` under `gravity`, default time-step
/// settings.
fn lone_particle(velocity: [f64; 3], gravity: [f64; 3]) -> SolverSetup {
    setup(&format!(
        "[simulation]\nparticle_spacing = 0.01\ngravity = {gravity:?}\n\n[[fluids]]\n\
         shape = {{ kind = \"box\", min = [0.195, 0.195, 0.195], max = [0.205, 0.205, 0.205] }}\n\
         velocity = {velocity:?}\n"
    ))
}

#[test]
fn the_time_step_follows_eq_2_13_where_each_cfl_limit_binds() {
    // Eq. 2.13 with the dissertation's λv = 0.4 and λa = 0.25, by hand: a lone particle keeps
    // its speed (no force), or falls at |g| (a_max = |g| from the first step on), so the CFL step
    // is the same every step. A target 4.5 CFL steps away is reached in 5 equal steps of
    // T / 5 (the time left is spread evenly; λ × 1.5 would take 3).
    let h = 0.02f64;
    let cases = [
        ("velocity", [5.0, 0.0, 0.0], [0.0; 3], 0.4 * h / 5.0),
        (
            "acceleration",
            [0.0; 3],
            [0.0, -100.0, 0.0],
            0.25 * (h / 100.0).sqrt(),
        ),
    ];
    let ctx = gpu();
    for (limit, v, g, dt) in cases {
        let setup = lone_particle(v, g);
        assert_eq!(setup.fluid.len(), 1);
        assert!(dt < setup.params.dt_max, "{limit}: Δt_max binds");
        let target = 4.5 * dt;
        let cpu = sphlux::sim::reference::CpuSolver::new(&setup);
        let cpu_dt = cpu.time_step(target);
        let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
        let stats = solver.advance_to(&ctx, target as f32).unwrap();
        eprintln!(
            "{limit} limit: Eq. 2.13 Δt {dt:.4e} s, GPU {} steps of {:.4e} s, CPU first step {cpu_dt:.4e} s",
            stats.steps, stats.last_dt
        );
        assert_eq!(stats.steps, 5, "{limit}: GPU steps to 4.5 Δt");
        let spread = target / 5.0;
        assert!(
            (stats.last_dt as f64 / spread - 1.0).abs() < 1e-5,
            "{limit}: GPU Δt {} vs {spread}",
            stats.last_dt
        );
        assert!(
            (cpu_dt / spread - 1.0).abs() < 1e-9,
            "{limit}: CPU Δt {cpu_dt} vs {spread}"
        );
    }
}

/// A resting fluid block on dynamic solid slabs (design note §2.3): fluid 20 °C, slab `a`
/// (dynamic, 60 °C) below it, slab `b` (dynamic, 0 °C, other κ and C) beside `a`, and an
/// optional thermostat `c` at 80 °C beside `b`. Every pair kind of Eq. 3.20 meets: fluid ↔
/// dynamic, dynamic ↔ dynamic across boundaries, dynamic ↔ fixed.
fn rigid_scene(thermostat: bool, fixed_dt: f32) -> String {
    rigid_scene_with(thermostat, fixed_dt, 2000.0)
}

/// [`rigid_scene`] with slab `a`'s heat capacity `c_a` [J/(kg K)].
fn rigid_scene_with(thermostat: bool, fixed_dt: f32, c_a: f64) -> String {
    let c = if thermostat {
        "[[boundaries]]\nkind = \"box\"\nmin = [0.1, -0.03, 0.0]\nmax = [0.14, 0.0, 0.04]\ntemperature = 80.0\nheat_conductivity = 800.0\n"
    } else {
        ""
    };
    format!(
        r#"
[simulation]
particle_spacing = 0.01
gravity = [0, 0, 0]
time_step = {{ max = {fixed_dt}, min = {fixed_dt} }}
[[materials]]
name = "water"
surface_tension = 0.0
heat_conductivity = 1000.0
heat_capacity = 1000.0
[[fluids]]
shape = {{ kind = "box", min = [0, 0, 0], max = [0.04, 0.04, 0.04] }}
temperature = {{ kind = "constant", value = 20.0 }}
[[boundaries]]
kind = "box"
min = [0.0, -0.03, 0.0]
max = [0.06, 0.0, 0.04]
thermal = "dynamic"
temperature = 60.0
heat_conductivity = 1000.0
density = 1000.0
heat_capacity = {c_a}
[[boundaries]]
kind = "box"
min = [0.06, -0.03, 0.0]
max = [0.1, 0.0, 0.04]
thermal = "dynamic"
temperature = 0.0
heat_conductivity = 500.0
density = 2000.0
heat_capacity = 500.0
{c}"#
    )
}

/// Σ m C T [J] of the fluid (m = w ρ0 v, one material) and of the dynamic solids (m_k C_k T_k).
fn fluid_and_rigid_heat(setup: &SolverSetup, snap: &Snapshot, rigid_t: &[f32]) -> (f64, f64) {
    let m = &setup.params.materials[0];
    let v = setup.params.rest_volume();
    let fluid = snap
        .position
        .iter()
        .zip(&snap.temperature)
        .map(|(p, &t)| p.w as f64 * m.rest_density * v * m.heat_capacity * t as f64)
        .sum();
    let rigid = setup
        .boundary
        .rigid
        .iter()
        .zip(rigid_t)
        .map(|(r, &t)| r[0] as f64 * t as f64)
        .sum();
    (fluid, rigid)
}

#[test]
fn dynamic_solid_rates_match_the_cpu_twin_and_repeat_bit_for_bit() {
    use sphlux::sim::reference::CpuSolver;
    let dt = 0.002f32;
    let setup = setup(&rigid_scene(true, dt));
    assert!(setup.boundary.has_dynamic());
    let ctx = gpu();
    let run = || {
        let mut gpu = GpuSolver::new(&ctx, &setup).unwrap();
        gpu.advance_to(&ctx, dt).unwrap();
        (
            gpu.boundary_temperatures(&ctx).unwrap(),
            gpu.snapshot(&ctx).unwrap(),
        )
    };
    let (t_gpu, snap) = run();
    let (again, _) = run();
    assert!(
        t_gpu
            .iter()
            .zip(&again)
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "two GPU runs differ"
    );
    let t0: Vec<f64> = setup.boundary.thermal.iter().map(|t| t[0] as f64).collect();
    let mut cpu = CpuSolver::new(&setup);
    let stats = cpu.step(dt as f64);
    assert!((stats.dt - dt as f64).abs() < 1e-9);
    // dT_k over the step, GPU against CPU, relative to the largest change.
    let mut worst = 0.0f64;
    let mut largest = 0.0f64;
    let mut moved = 0;
    for k in 0..t0.len() {
        let d_cpu = cpu.boundary_thermal[k][0] - t0[k];
        let d_gpu = t_gpu[k] as f64 - t0[k];
        largest = largest.max(d_cpu.abs());
        worst = worst.max((d_gpu - d_cpu).abs());
        if setup.boundary.rigid[k][0] == 0.0 {
            assert_eq!(t_gpu[k] as f64, t0[k], "a thermostat particle changed");
        } else if d_cpu.abs() > 1e-3 {
            moved += 1;
        }
    }
    // The fluid's side of the same pairs.
    let mut worst_fluid = 0.0f64;
    for (p, &t) in snap.position.iter().zip(&snap.temperature) {
        let i = (0..cpu.state.x.len())
            .min_by(|&a, &b| {
                let da = (cpu.state.x[a] - p.truncate().as_dvec3()).length();
                let db = (cpu.state.x[b] - p.truncate().as_dvec3()).length();
                da.total_cmp(&db)
            })
            .unwrap();
        worst_fluid = worst_fluid.max((t as f64 - cpu.state.t[i]).abs());
    }
    eprintln!(
        "dynamic solids, one step: {moved} particles changed by > 1 mK, largest |dT| {largest:.3} K, \
         GPU − CPU max {worst:.2e} K ({:.1e} rel); fluid T max |GPU − CPU| {worst_fluid:.2e} K",
        worst / largest
    );
    assert!(moved > 50, "only {moved} solid particles changed");
    assert!(worst / largest < 1e-3, "GPU − CPU {worst} of {largest}");
    assert!(worst_fluid < 1e-3 * 40.0, "fluid GPU − CPU {worst_fluid}");
}

#[test]
fn h1_heat_of_fluid_and_dynamic_solids_is_conserved_over_1000_steps() {
    use sphlux::sim::reference::CpuSolver;
    let dt = 0.002f32;
    let setup = setup(&rigid_scene(false, dt));
    // CPU twin (f64): 100 steps.
    let mut cpu = CpuSolver::new(&setup);
    let q_cpu0 = cpu.total_heat();
    for _ in 0..100 {
        cpu.step(dt as f64);
    }
    let drift_cpu = (cpu.total_heat() - q_cpu0).abs() / q_cpu0;
    // GPU: 1000 steps.
    let ctx = gpu();
    let mut gpu = GpuSolver::new(&ctx, &setup).unwrap();
    let (f0, r0) = fluid_and_rigid_heat(
        &setup,
        &gpu.snapshot(&ctx).unwrap(),
        &gpu.boundary_temperatures(&ctx).unwrap(),
    );
    let stats = gpu.advance_to(&ctx, 1000.0 * dt).unwrap();
    let snap = gpu.snapshot(&ctx).unwrap();
    let (f1, r1) = fluid_and_rigid_heat(&setup, &snap, &gpu.boundary_temperatures(&ctx).unwrap());
    let drift = ((f1 + r1) - (f0 + r0)).abs() / (f0 + r0);
    let mean_fluid =
        snap.temperature.iter().map(|&t| t as f64).sum::<f64>() / snap.temperature.len() as f64;
    eprintln!(
        "H1 (fluid + dynamic solids): {} GPU steps, fluid mean {mean_fluid:.2} °C, heat moved {:.1} J \
         of {:.1} J; drift {drift:.1e} (GPU f32), {drift_cpu:.1e} after 100 CPU steps (f64)",
        stats.steps,
        f1 - f0,
        f0 + r0
    );
    assert!(stats.steps >= 1000);
    assert!(mean_fluid > 25.0, "the fluid barely warmed: {mean_fluid}");
    assert!(drift < 1e-5, "Σ m C T drifts by {drift}");
    assert!(drift_cpu < 1e-12, "CPU Σ m C T drifts by {drift_cpu}");
}

#[test]
fn h6_a_dynamic_slab_warms_the_fluid_like_two_semi_infinite_bodies() {
    // The heated-wall test with a dynamic solid slab instead of the thermostat: fluid
    // (κ ρ C = 1e9) at 20 °C on a slab (κ = 1000, ρ = 1000, C = 4000: e_s = 2 e_f) at 60 °C.
    // Two semi-infinite bodies in contact: Q/A = 2 ΔT e_f e_s / (e_f + e_s) √(t/π). The slab is
    // 10 layers (10 cm) thick, ~9 diffusion lengths √(κ t / ρC) = 1.1 cm at t = 0.5 s, and the
    // fluid 20 cm tall (√(D t) = 2.2 cm), so both stay semi-infinite over the test.
    let (kappa, c, rho) = (1000.0f64, 1000.0f64, 1000.0f64);
    let (kappa_s, c_s, rho_s) = (1000.0f64, 4000.0f64, 1000.0f64);
    let text = format!(
        r#"
[simulation]
particle_spacing = 0.01
gravity = [0, 0, 0]
[[materials]]
name = "water"
surface_tension = 0.0
heat_conductivity = {kappa}
heat_capacity = {c}
[[fluids]]
shape = {{ kind = "box", min = [0, 0, 0], max = [0.1, 0.2, 0.1] }}
temperature = {{ kind = "constant", value = 20.0 }}
[[boundaries]]
kind = "box"
min = [-0.05, -0.1, -0.05]
max = [0.15, 0.0, 0.15]
thermal = "dynamic"
temperature = 60.0
heat_conductivity = {kappa_s}
density = {rho_s}
heat_capacity = {c_s}
"#
    );
    let ctx = gpu();
    let setup = setup(&text);
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let t = 0.5f64;
    solver.advance_to(&ctx, t as f32).unwrap();
    let snap = solver.snapshot(&ctx).unwrap();
    let rigid_t = solver.boundary_temperatures(&ctx).unwrap();
    let v = setup.params.rest_volume();
    let q: f64 = snap
        .temperature
        .iter()
        .zip(&snap.position)
        .map(|(&temp, p)| p.w as f64 * v * rho * c * (temp as f64 - 20.0))
        .sum();
    let lost: f64 = setup
        .boundary
        .rigid
        .iter()
        .zip(&rigid_t)
        .map(|(r, &temp)| r[0] as f64 * (60.0 - temp as f64))
        .sum();
    let (e_f, e_s) = ((kappa * rho * c).sqrt(), (kappa_s * rho_s * c_s).sqrt());
    let area = 0.1 * 0.1;
    let exact = 2.0 * 40.0 * e_f * e_s / (e_f + e_s) * (t / std::f64::consts::PI).sqrt() * area;
    // The slab's top layer under the fluid: near the contact temperature
    // (e_f T_f + e_s T_s) / (e_f + e_s) = 46.7 °C, the bottom layer still at 60 °C.
    let layer_mean = |y: f32| {
        let (mut s, mut n) = (0.0, 0);
        for (p, &temp) in setup.boundary.position.iter().zip(&rigid_t) {
            if (p.y - y).abs() < 1e-3 && (0.02..0.08).contains(&p.x) && (0.02..0.08).contains(&p.z)
            {
                s += temp as f64;
                n += 1;
            }
        }
        s / n as f64
    };
    let (top, bottom) = (layer_mean(-0.005), layer_mean(-0.095));
    eprintln!(
        "H6 dynamic slab: fluid took up {q:.1} J, slab lost {lost:.1} J, analytic {exact:.1} J \
         ({:+.1} %); slab top layer {top:.2} °C (contact 46.67), bottom {bottom:.3} °C",
        100.0 * (q / exact - 1.0)
    );
    assert!(
        (q / exact - 1.0).abs() < 0.25,
        "heat taken up {q} vs {exact}"
    );
    assert!(
        (lost - q).abs() < 1e-4 * q,
        "slab lost {lost}, fluid gained {q}"
    );
    assert!(top > 40.0 && top < 55.0, "slab top {top}");
    assert!(bottom > 59.9, "the slab's far side warmed: {bottom}");
}

#[test]
fn a_solid_of_tiny_heat_capacity_stays_bounded_under_the_stability_clamp() {
    // Slab a with C = 0.01 J/(kg K): explicit Euler at Δt = 2 ms would multiply its deviations
    // by ~10³ per step; the clamp (setup::rigid_stable_dt) scales its pair flows by τ/Δt.
    let dt = 0.002f32;
    let setup = setup(&rigid_scene_with(false, dt, 0.01));
    let tau = setup.boundary.rigid_stable_dt;
    assert!(tau > 0.0 && tau < 0.01 * dt as f64, "τ = {tau}");
    let ctx = gpu();
    let mut gpu = GpuSolver::new(&ctx, &setup).unwrap();
    let (f0, r0) = fluid_and_rigid_heat(
        &setup,
        &gpu.snapshot(&ctx).unwrap(),
        &gpu.boundary_temperatures(&ctx).unwrap(),
    );
    gpu.advance_to(&ctx, 100.0 * dt).unwrap();
    let t = gpu.boundary_temperatures(&ctx).unwrap();
    let snap = gpu.snapshot(&ctx).unwrap();
    let (f1, r1) = fluid_and_rigid_heat(&setup, &snap, &t);
    let drift = ((f1 + r1) - (f0 + r0)).abs() / (f0 + r0);
    let (lo, hi) = t
        .iter()
        .chain(&snap.temperature)
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let slab_a: Vec<f32> = setup
        .boundary
        .position
        .iter()
        .zip(&t)
        .filter(|(p, _)| p.x < 0.06)
        .map(|(_, &t)| t)
        .collect();
    let moved = slab_a.iter().map(|&t| (60.0 - t).abs()).fold(0.0, f32::max);
    eprintln!(
        "clamp: τ = {tau:.1e} s at Δt = {dt} s; after 100 steps T in [{lo:.3}, {hi:.3}] °C, slab a moved up to {moved:.2} K, \
         Σ m C T drift {drift:.1e}"
    );
    assert!(
        lo >= -1e-3 && hi <= 60.0 + 1e-3,
        "T left [0, 60]: [{lo}, {hi}]"
    );
    assert!(moved > 1.0, "slab a did not move: {moved}");
    assert!(drift < 1e-5, "Σ m C T drifts by {drift}");
}
