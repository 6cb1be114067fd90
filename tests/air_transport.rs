//! The air's transport passes (Alg. 4.1 lines 9–10): semi-Lagrangian advection with the
//! conservation correction (design note A10) and diffusion, on the GPU against their f64 twin
//! (`sphlux::air::reference::transport`) and against analytic results: the design note's G4
//! (a Gaussian blob's centroid in uniform flow), G5 (vapour mass per step in a closed box) and
//! G6 (1-D diffusion of a step against erf), the balance of an open domain with an inlet, and
//! two GPU runs bit-identical.

use glam::{DVec3, UVec3};
use sphlux::air::gpu::transport::{Advection, Diffusion};
use sphlux::air::gpu::AirBuffers;
use sphlux::air::reference::transport as reference;
use sphlux::air::{AirFields, AirGrid, AirParams, Axis, CellKind, FaceBoundary};
use sphlux::gpu::GpuContext;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

const DX: f64 = 0.02;

/// A grid of `n` cells of Δx = 0.02 m (h = 0.01, k = 2).
fn grid(n: [u32; 3], faces: [FaceBoundary; 6]) -> AirGrid {
    let g = AirGrid::new(
        DVec3::ZERO,
        UVec3::from_array(n).as_dvec3() * DX,
        0.01,
        2,
        faces,
    );
    assert_eq!(g.dims, UVec3::from_array(n));
    g
}

/// GPU state for `fields` (rounded to f32) with Δτ = `dt`.
fn upload(
    ctx: &GpuContext,
    g: &AirGrid,
    params: &AirParams,
    fields: &AirFields<f64>,
    dt: f64,
) -> AirBuffers {
    let b = AirBuffers::new(ctx, g, params, &[], &fields.to_f32());
    b.write_dt(ctx, dt as f32);
    b
}

fn submit(ctx: &GpuContext, record: impl FnOnce(&mut wgpu::CommandEncoder)) {
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
    record(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
}

fn download(ctx: &GpuContext, b: &AirBuffers) -> AirFields<f64> {
    b.download(ctx).expect("read back the air fields").to_f64()
}

/// max |a − b| / max |b| over `b`.
fn relative_error(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-30);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// Σ of `field` over the air cells, in f64.
fn air_sum(f: &AirFields<f64>, field: &[f64]) -> f64 {
    field
        .iter()
        .zip(&f.kind)
        .filter(|(_, k)| k.is_air())
        .map(|(v, _)| v)
        .sum()
}

/// A cheap deterministic pseudo-random value in [0, 1) from an index.
fn hash(i: usize) -> f64 {
    let mut x = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5851_F42D_4C95_7F2D;
    x ^= x >> 29;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 32;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// A 12³ grid open at −x and +x with a solid block, a row of inlet cells and a liquid cell;
/// smooth but uneven T_c and ρ_c and a rough velocity field of up to ~1.5 cells per step.
fn mixed_scene() -> (AirGrid, AirFields<f64>, f64) {
    let mut faces = [FaceBoundary::Closed; 6];
    faces[0] = FaceBoundary::Open;
    faces[1] = FaceBoundary::Open;
    let g = grid([12, 12, 12], faces);
    let mut f = AirFields::<f64>::uniform(&g, 20.0, 0.01);
    for c in 0..g.cell_count() {
        let (i, j, k) = g.cell_coords(c);
        let p = DVec3::new(i as f64, j as f64, k as f64);
        f.temperature[c] = 20.0 + 5.0 * (0.5 * p.x).sin() * (0.3 * p.y).cos() + p.z * 0.2;
        f.vapour[c] =
            0.01 + 0.008 * (-(p - DVec3::new(5.0, 6.0, 4.0)).length_squared() / 8.0).exp();
        if (4..7).contains(&i) && (3..6).contains(&j) && (5..9).contains(&k) {
            f.kind[c] = CellKind::Solid;
            f.temperature[c] = 80.0;
            f.vapour[c] = 1.0;
        }
        if i == 2 && j == 10 && (2..10).contains(&k) {
            f.kind[c] = CellKind::Inlet;
            f.temperature[c] = 35.0;
            f.vapour[c] = 0.03;
        }
    }
    let liquid = g.cell_index(9, 1, 6);
    f.kind[liquid] = CellKind::Liquid;
    f.vapour[liquid] = 0.5;
    let dt = 0.01;
    let speed = 1.5 * DX / dt;
    for (a, u) in f.velocity.iter_mut().enumerate() {
        for (fi, v) in u.iter_mut().enumerate() {
            let (i, j, k) = g.face_coords(Axis::ALL[a], fi);
            let smooth = (0.4 * i as f64 + a as f64).sin() * (0.3 * j as f64).cos()
                + 0.5 * (0.2 * k as f64 + 1.0).sin();
            *v = speed * (0.6 * smooth + 0.4 * (hash(fi * 3 + a) - 0.5));
        }
    }
    (g, f, dt)
}

#[test]
fn advection_matches_the_f64_twin() {
    let ctx = gpu();
    let (g, f, dt) = mixed_scene();
    let f = f.to_f32().to_f64();
    let params = AirParams::default();
    let b = upload(&ctx, &g, &params, &f, dt);
    let adv = Advection::new(&ctx, &b).expect("advection pass");
    submit(&ctx, |e| adv.encode(e));
    let got = download(&ctx, &b);
    let report = adv.read_report(&ctx).unwrap();
    let mut want = f.clone();
    let want_report = reference::advect_conservative(&g, &mut want, dt);
    let mut worst: f64 = 0.0;
    for a in 0..3 {
        let e = relative_error(&got.velocity[a], &want.velocity[a]);
        println!("velocity {a}: {e:.2e}");
        worst = worst.max(e);
    }
    let et = relative_error(&got.temperature, &want.temperature);
    let ev = relative_error(&got.vapour, &want.vapour);
    println!("T_c {et:.2e}, rho_c {ev:.2e}");
    assert!(
        worst.max(et).max(ev) < 1e-5,
        "GPU vs f64: {worst:e} {et:e} {ev:e}"
    );
    // The velocity changed (the test compares something) and non-free faces did not.
    assert!(relative_error(&f.velocity[0], &want.velocity[0]) > 1e-2);
    assert_eq!(got.kind, f.kind);
    for c in 0..g.cell_count() {
        if !f.kind[c].is_air() {
            assert_eq!(got.vapour[c], f.vapour[c], "non-air cell {c} changed");
        }
    }
    println!("report GPU {report:?}\nreport f64 {want_report:?}");
    for (gb, wb) in [
        (report.vapour, want_report.vapour),
        (report.temperature, want_report.temperature),
    ] {
        let scale = wb.before.abs();
        for (x, y) in [
            (gb.before, wb.before),
            (gb.after, wb.after),
            (gb.target, wb.target),
        ] {
            assert!((x - y).abs() <= 1e-5 * scale, "{gb:?} vs {wb:?}");
        }
        for (x, y) in [(gb.inflow, wb.inflow), (gb.outflow, wb.outflow)] {
            assert!(y > 0.0 && (x - y).abs() <= 1e-5 * y, "{gb:?} vs {wb:?}");
        }
        // The correction is the defect; its f32 value agrees to the accuracy of the change.
        assert!(
            (gb.correction - wb.correction).abs() <= 1e-5 * scale,
            "{gb:?} vs {wb:?}"
        );
    }
}

/// Diffusivities that make λ = Δτ D/Δx² about 0.9 and 0.6 per step in [`mixed_scene`].
fn diffusive_params(dt: f64) -> AirParams {
    AirParams {
        heat_diffusivity: 0.9 * DX * DX / dt,
        vapour_diffusivity: 0.6 * DX * DX / dt,
        ..Default::default()
    }
}

#[test]
fn diffusion_matches_the_f64_twin() {
    let ctx = gpu();
    let (g, f, dt) = mixed_scene();
    let f = f.to_f32().to_f64();
    let params = diffusive_params(dt);
    let b = upload(&ctx, &g, &params, &f, dt);
    let diff = Diffusion::new(&ctx, &b).expect("diffusion pass");
    submit(&ctx, |e| diff.encode(e));
    let got = download(&ctx, &b);
    let plan = diff.read_plan(&ctx).unwrap();
    let mut want = f.clone();
    let want_plan = reference::diffuse(&g, &mut want, &params, dt);
    println!("plan GPU {plan:?}, f64 {want_plan:?}");
    assert_eq!(plan.substeps, want_plan.substeps);
    assert_eq!(plan.substeps, 8);
    assert!(!plan.limited);
    let et = relative_error(&got.temperature, &want.temperature);
    let ev = relative_error(&got.vapour, &want.vapour);
    println!("T_c {et:.2e}, rho_c {ev:.2e}");
    assert!(et.max(ev) < 1e-5, "GPU vs f64: {et:e} {ev:e}");
    assert!(
        relative_error(&f.vapour, &want.vapour) > 1e-3,
        "nothing diffused"
    );
    for c in 0..g.cell_count() {
        if !f.kind[c].is_air() {
            assert_eq!(
                got.temperature[c], f.temperature[c],
                "non-air cell {c} changed"
            );
        }
    }
}

/// G4: a Gaussian blob of ρ_c in uniform flow travels 20 cells along x (and 3 along y); its
/// centroid lands within 0.25 Δx of the exact one, on the GPU and in the f64 twin. (Trilinear
/// SL spreads the blob, σ² grows by c(1 − c) cells² per step at c cells per step, to σ ≈ 3.6
/// cells along x; the grid keeps it ≥ 3.3 σ from every wall, where clamping would bias it.)
#[test]
fn g4_a_blob_in_uniform_flow_keeps_its_centroid() {
    let ctx = gpu();
    let g = grid([48, 20, 12], [FaceBoundary::Closed; 6]);
    let mut f = AirFields::<f64>::uniform(&g, 20.0, 0.0);
    let start = DVec3::new(12.0, 8.5, 6.0);
    for c in 0..g.cell_count() {
        let (i, j, k) = g.cell_coords(c);
        let p = DVec3::new(i as f64, j as f64, k as f64) + 0.5;
        f.vapour[c] = 0.02 * (-(p - start).length_squared() / (2.0 * 1.5 * 1.5)).exp();
    }
    // 0.45 cells per step along x: 20 cells in 44.4 steps; Δτ chosen for exactly 44 steps.
    let steps = 44;
    let dt = 0.01;
    let travel = DVec3::new(20.0, 3.0, 0.0);
    let u = travel * DX / (steps as f64 * dt);
    for (a, v) in f.velocity.iter_mut().enumerate() {
        v.fill(u[a]);
    }
    let params = AirParams::default();
    let b = upload(&ctx, &g, &params, &f, dt);
    let adv = Advection::new(&ctx, &b).unwrap();
    submit(&ctx, |e| {
        for _ in 0..steps {
            adv.encode(e);
        }
    });
    let got = download(&ctx, &b);
    let mut cpu = f.clone();
    for _ in 0..steps {
        reference::advect_conservative(&g, &mut cpu, dt);
    }
    let centroid = |f: &AirFields<f64>| {
        let (mut m, mut x) = (0.0, DVec3::ZERO);
        for c in 0..g.cell_count() {
            let (i, j, k) = g.cell_coords(c);
            let p = DVec3::new(i as f64, j as f64, k as f64) + 0.5;
            m += f.vapour[c];
            x += f.vapour[c] * p;
        }
        x / m
    };
    let exact = start + travel;
    for (name, fields) in [("GPU", &got), ("f64", &cpu)] {
        let c = centroid(fields);
        let err = (c - exact).length();
        println!("G4 {name}: centroid {c:.4} vs exact {exact}, error {err:.4} cells");
        assert!(err <= 0.25, "{name}: centroid {c} vs {exact}");
    }
    // The blob really moved (and diffused, as trilinear SL does).
    let peak = got.vapour.iter().fold(0.0f64, |m, v| m.max(*v));
    assert!(peak < 0.015 && peak > 0.002, "peak {peak}");
}

/// A closed 16³ box with a swirl exactly divergence-free on the MAC grid (the discrete curl of
/// a stream function that vanishes on the walls) and up to ~1.2 cells per step.
fn swirl_scene() -> (AirGrid, AirFields<f64>, f64) {
    let g = grid([16, 16, 16], [FaceBoundary::Closed; 6]);
    let (nx, ny, nz) = (g.nx(), g.ny(), g.nz());
    let dt = 0.01;
    let amp = 8.0 * DX / dt / nx as f64;
    let psi = |i: usize, j: usize, k: usize| {
        amp * (std::f64::consts::PI * i as f64 / nx as f64).sin()
            * (std::f64::consts::PI * j as f64 / ny as f64).sin()
            * (1.0 + 0.3 * (std::f64::consts::PI * (k as f64 + 0.5) / nz as f64).sin())
    };
    let mut f = AirFields::<f64>::uniform(&g, 20.0, 0.0);
    for (fi, v) in f.velocity[0].iter_mut().enumerate() {
        let (i, j, k) = g.face_coords(Axis::X, fi);
        *v = psi(i, j + 1, k) - psi(i, j, k);
    }
    for (fi, v) in f.velocity[1].iter_mut().enumerate() {
        let (i, j, k) = g.face_coords(Axis::Y, fi);
        *v = -(psi(i + 1, j, k) - psi(i, j, k));
    }
    for c in 0..g.cell_count() {
        let (i, j, k) = g.cell_coords(c);
        let p = DVec3::new(i as f64, j as f64, k as f64) + 0.5;
        f.vapour[c] =
            0.004 + 0.01 * (-(p - DVec3::new(5.0, 8.0, 7.0)).length_squared() / 6.0).exp();
        f.temperature[c] =
            20.0 + 8.0 * (-(p - DVec3::new(11.0, 6.0, 9.0)).length_squared() / 10.0).exp();
    }
    let div = sphlux::air::pressure::divergence(&g, &f);
    assert!(
        div.iter().all(|d| d.abs() * DX < 1e-12),
        "the swirl is not divergence-free"
    );
    (g, f, dt)
}

/// G5: Σρ_c over the air cells after every advection step in a closed box with a swirl equals
/// the total before to 1e-6 (GPU, f32 fields summed in f64), and T_c likewise; the uncorrected
/// SL error is reported beside it.
#[test]
fn g5_vapour_mass_is_conserved_per_step_in_a_closed_box() {
    let ctx = gpu();
    let (g, f, dt) = swirl_scene();
    let params = AirParams::default();
    let b = upload(&ctx, &g, &params, &f, dt);
    let adv = Advection::new(&ctx, &b).unwrap();
    let mut cpu = f.clone();
    let mut before = download(&ctx, &b);
    let (mut worst, mut worst_t, mut worst_raw, mut worst_cpu_raw): (f64, f64, f64, f64) =
        (0.0, 0.0, 0.0, 0.0);
    for step in 0..10 {
        submit(&ctx, |e| adv.encode(e));
        let after = download(&ctx, &b);
        let report = adv.read_report(&ctx).unwrap();
        let (m0, m1) = (
            air_sum(&before, &before.vapour),
            air_sum(&after, &after.vapour),
        );
        let (t0, t1) = (
            air_sum(&before, &before.temperature),
            air_sum(&after, &after.temperature),
        );
        let err = (m1 - m0).abs() / m0;
        let err_t = (t1 - t0).abs() / t0;
        let raw = (report.vapour.after - report.vapour.before).abs() / report.vapour.before;
        let uncorrected = reference::advect(&g, &cpu, dt);
        let cpu_raw = (air_sum(&uncorrected, &uncorrected.vapour) - air_sum(&cpu, &cpu.vapour))
            .abs()
            / air_sum(&cpu, &cpu.vapour);
        let r = reference::advect_conservative(&g, &mut cpu, dt);
        let cpu_err = (air_sum(&cpu, &cpu.vapour) - r.vapour.before).abs() / r.vapour.before;
        println!(
            "step {step}: GPU Σρ_c error {err:.2e} (uncorrected {raw:.2e}), Σ T_c {err_t:.2e}; \
             f64 {cpu_err:.2e} (uncorrected {cpu_raw:.2e})"
        );
        assert!(cpu_err < 1e-13, "f64 twin step {step}: {cpu_err:e}");
        assert_eq!(report.vapour.inflow, 0.0);
        assert_eq!(report.vapour.outflow, 0.0);
        worst = worst.max(err);
        worst_t = worst_t.max(err_t);
        worst_raw = worst_raw.max(raw);
        worst_cpu_raw = worst_cpu_raw.max(cpu_raw);
        before = after;
    }
    println!(
        "G5: worst per-step error {worst:.2e} (ρ_c), {worst_t:.2e} (T_c); uncorrected SL \
         {worst_raw:.2e} (GPU) / {worst_cpu_raw:.2e} (f64)"
    );
    assert!(worst <= 1e-6, "Σρ_c per step: {worst:e}");
    assert!(worst_t <= 1e-6, "Σ T_c per step: {worst_t:e}");
    // The correction has work to do: SL alone misses by far more than the tolerance.
    assert!(
        worst_cpu_raw > 1e-5,
        "uncorrected SL error {worst_cpu_raw:e}"
    );
}

/// An open domain fed by inlet cells: each step the report's inflow is the analytic upwind
/// flux of the inlet (u Δτ/Δx ρ_in per face), its outflow that of the last column, and the
/// total after the step is before + inflow − outflow to 1e-6.
#[test]
fn an_inlet_and_an_open_face_are_accounted() {
    let ctx = gpu();
    let mut faces = [FaceBoundary::Closed; 6];
    faces[1] = FaceBoundary::Open;
    let g = grid([16, 6, 6], faces);
    let mut f = AirFields::<f64>::uniform(&g, 20.0, 0.005);
    let (rho_in, t_in) = (0.02, 40.0);
    for c in 0..g.cell_count() {
        let (i, _, _) = g.cell_coords(c);
        if i == 0 {
            f.kind[c] = CellKind::Inlet;
            f.vapour[c] = rho_in;
            f.temperature[c] = t_in;
        }
    }
    let dt = 0.01;
    let cfl = 0.4;
    f.velocity[0].fill(cfl * DX / dt);
    let params = AirParams::default();
    let b = upload(&ctx, &g, &params, &f, dt);
    let adv = Advection::new(&ctx, &b).unwrap();
    let faces_per_column = (g.ny() * g.nz()) as f64;
    let mut before = download(&ctx, &b);
    for step in 0..6 {
        submit(&ctx, |e| adv.encode(e));
        let after = download(&ctx, &b);
        let r = adv.read_report(&ctx).unwrap();
        let inflow = faces_per_column * cfl * rho_in;
        let last: f64 = (0..g.cell_count())
            .filter(|&c| g.cell_coords(c).0 == g.nx() - 1)
            .map(|c| before.vapour[c])
            .sum();
        let outflow = cfl * last;
        println!(
            "step {step}: inflow {:.6e} (exact {inflow:.6e}), outflow {:.6e} (exact {outflow:.6e}), correction {:.3e}",
            r.vapour.inflow, r.vapour.outflow, r.vapour.correction
        );
        assert!((r.vapour.inflow - inflow).abs() <= 1e-6 * inflow);
        assert!((r.vapour.outflow - outflow).abs() <= 1e-5 * outflow);
        let t_inflow = faces_per_column * cfl * t_in;
        assert!((r.temperature.inflow - t_inflow).abs() <= 1e-6 * t_inflow);
        let (m0, m1) = (
            air_sum(&before, &before.vapour),
            air_sum(&after, &after.vapour),
        );
        let expect = m0 + inflow - outflow;
        let err = (m1 - expect).abs() / m1;
        println!("  Σρ_c {m1:.6e} vs before + in − out {expect:.6e}: {err:.2e}");
        assert!(err <= 1e-6, "step {step}: {err:e}");
        // The inlet's air enters: the first air column gets wetter.
        assert!(after.vapour[g.cell_index(1, 3, 3)] > before.vapour[g.cell_index(1, 3, 3)] - 1e-9);
        before = after;
    }
    assert!(before.vapour[g.cell_index(1, 3, 3)] > 0.015);
}

/// erf(x) (Abramowitz & Stegun 7.1.26, |error| < 1.5e-7).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let y = 1.0
        - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736) * t
            + 0.254_829_592)
            * t
            * (-x * x).exp();
    y.copysign(x)
}

/// G6: a step of T_c (and of ρ_c) along a closed 64-cell column diffuses as the erf solution
/// ½(1 + erf((x − x₀)/(2√(Dt)))) of the infinite line: at a t = (4Δx)² (and D_v t = 8Δx²) the
/// largest error is under 2 % of the step, and Σ is conserved to 1e-6.
#[test]
fn g6_a_step_diffuses_as_erf() {
    let ctx = gpu();
    let g = grid([64, 1, 1], [FaceBoundary::Closed; 6]);
    let mut f = AirFields::<f64>::uniform(&g, 10.0, 0.001);
    for c in 32..64 {
        f.temperature[c] = 30.0;
        f.vapour[c] = 0.011;
    }
    // λ = a Δτ/Δx² = 1 per step (8 sub-steps), 16 steps: a t = 16 Δx².
    let dt = 0.4;
    let params = AirParams {
        heat_diffusivity: DX * DX / dt,
        vapour_diffusivity: 0.5 * DX * DX / dt,
        ..Default::default()
    };
    let steps = 16;
    let b = upload(&ctx, &g, &params, &f, dt);
    let diff = Diffusion::new(&ctx, &b).unwrap();
    submit(&ctx, |e| {
        for _ in 0..steps {
            diff.encode(e);
        }
    });
    let got = download(&ctx, &b);
    let t = steps as f64 * dt;
    for (name, field, low, step, d, initial) in [
        (
            "T_c",
            &got.temperature,
            10.0,
            20.0,
            params.heat_diffusivity,
            &f.temperature,
        ),
        (
            "ρ_c",
            &got.vapour,
            0.001,
            0.01,
            params.vapour_diffusivity,
            &f.vapour,
        ),
    ] {
        let mut worst: f64 = 0.0;
        for (c, v) in field.iter().enumerate() {
            let x = (c as f64 + 0.5 - 32.0) * DX;
            let exact = low + 0.5 * step * (1.0 + erf(x / (2.0 * (d * t).sqrt())));
            worst = worst.max((v - exact).abs() / step);
        }
        let s0: f64 = initial.iter().sum();
        let s1: f64 = field.iter().sum();
        let drift = (s1 - s0).abs() / s0;
        println!(
            "G6 {name}: max error {:.3} % of the step, Σ drift {drift:.2e}",
            100.0 * worst
        );
        assert!(worst < 0.02, "{name}: {worst}");
        assert!(drift < 1e-6, "{name}: Σ drift {drift:e}");
        // It did diffuse: the cell next to the step is well away from its initial value.
        assert!((field[31] - initial[31]).abs() > 0.2 * step);
    }
}

/// Two GPU runs of three advection + diffusion steps of the mixed scene are bit-identical.
#[test]
fn two_gpu_runs_are_bit_identical() {
    let ctx = gpu();
    let (g, f, dt) = mixed_scene();
    let params = diffusive_params(dt);
    let run = || {
        let b = upload(&ctx, &g, &params, &f, dt);
        let adv = Advection::new(&ctx, &b).unwrap();
        let diff = Diffusion::new(&ctx, &b).unwrap();
        submit(&ctx, |e| {
            for _ in 0..3 {
                adv.encode(e);
                diff.encode(e);
            }
        });
        let fields = b.download(&ctx).unwrap();
        let report = sphlux::gpu::read_buffer(&ctx, adv.report_buffer(), 64).unwrap();
        (fields, report)
    };
    let (a, ra) = run();
    let (b, rb) = run();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
    for axis in 0..3 {
        assert_eq!(bits(&a.velocity[axis]), bits(&b.velocity[axis]));
    }
    assert_eq!(bits(&a.temperature), bits(&b.temperature));
    assert_eq!(bits(&a.vapour), bits(&b.vapour));
    assert_eq!(ra, rb);
}
