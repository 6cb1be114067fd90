//! Heat exchange air ↔ particles (Sec. 4.3.1, Eq. 4.7–4.9; design note §2.2, §3.3 H1–H4): the
//! f64 reference `air::heat` against analytic references, and the GPU passes
//! (`air::gpu::heat`) against it.
//!
//! The scene: a cube of 8³ liquid particles (s = 1 cm, h = 2s, Eq. 3.18 areas from the CPU
//! solver) in the middle of a 16 cm air box of 4³ cells (Δx = 2h); the cube fills the middle
//! 2³ cells (liquid), the rest is air. No air transport: the exchange alone.

use glam::{DVec3, UVec3, Vec3};
use sphlux::air::gpu::heat::{rigid_area, HeatCoupling, HeatMaterial, HeatSources, RigidSources};
use sphlux::air::gpu::AirBuffers;
use sphlux::air::heat::{
    area_calibration, exchange, stencil, total_heat, transfer_coefficient, HeatParams, HeatParticle,
};
use sphlux::air::{AirFields, AirGrid, AirParams, CellKind, FaceBoundary};
use sphlux::gpu::{read_buffer, GpuContext};
use sphlux::settings::parse_settings;
use sphlux::sim::reference::CpuSolver;
use sphlux::sim::setup::SolverSetup;
use wgpu::util::DeviceExt;

const T_AIR: f64 = 20.0;
const T_BLOCK: f64 = 60.0;
/// A small heat capacity for the liquid [J/(kg K)], so that the block and the air hold heat of
/// the same order and both sides move.
const C_LIQUID: f64 = 10.0;
const KAPPA_LIQUID: f64 = 0.6;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

/// The particles in the SPH grid's sorted order, with what the GPU reads.
struct Scene {
    grid: AirGrid,
    kind: Vec<CellKind>,
    sph_origin: Vec3,
    h: f64,
    sph_dims: UVec3,
    /// Sorted order: position + mass weight, A (Eq. 3.18, uncalibrated), end of each SPH cell.
    position: Vec<[f32; 4]>,
    area_raw: Vec<f32>,
    cells: Vec<u32>,
    material: HeatMaterial,
    c_a: f64,
    params: HeatParams,
}

fn scene() -> Scene {
    let text = r#"
[simulation]
particle_spacing = 0.01

[[fluids]]
shape = { kind = "box", min = [0.04, 0.04, 0.04], max = [0.12, 0.12, 0.12] }

[[boundaries]]
kind = "container"
min = [0.0, 0.0, 0.0]
max = [0.16, 0.16, 0.16]
"#;
    let settings = parse_settings(text, "air_heat.toml", "air_heat").unwrap();
    let setup = SolverSetup::from_settings(&settings);
    let mut cpu = CpuSolver::new(&setup);
    cpu.update_density();
    cpu.surface_area();
    let p = &setup.params;
    let (h, s) = (p.h, p.spacing);
    let st = &cpu.state;
    assert_eq!(st.x.len(), 512, "the cube of 8³ particles");
    let lo = DVec3::ZERO;
    // Four cells of 2h (h from the f32 spacing: not exactly 0.02).
    let hi = DVec3::splat(8.0 * h);
    let grid = AirGrid::new(lo, hi, h, 2, [FaceBoundary::Closed; 6]);
    assert_eq!(grid.dims, UVec3::splat(4));
    // The SPH grid: cells of edge h from the domain's corner.
    let sph_dims = ((hi - lo) / h).ceil().as_uvec3();
    let cell_of = |x: DVec3| {
        let q = ((x - lo) / h)
            .floor()
            .clamp(DVec3::ZERO, (sph_dims - 1).as_dvec3());
        (q.x as u32 + sph_dims.x * (q.y as u32 + sph_dims.y * q.z as u32)) as usize
    };
    let mut order: Vec<usize> = (0..st.x.len()).collect();
    order.sort_by_key(|&i| (cell_of(st.x[i].as_vec3().as_dvec3()), i));
    let n_cells = (sph_dims.x * sph_dims.y * sph_dims.z) as usize;
    let mut count = vec![0u32; n_cells];
    for &i in &order {
        count[cell_of(st.x[i].as_vec3().as_dvec3())] += 1;
    }
    let mut cells = vec![0u32; n_cells];
    let mut end = 0;
    for (c, n) in count.iter().enumerate() {
        end += n;
        cells[c] = end;
    }
    let position: Vec<[f32; 4]> = order
        .iter()
        .map(|&i| {
            let x = st.x[i].as_vec3();
            [x.x, x.y, x.z, st.w[i] as f32]
        })
        .collect();
    let area_raw: Vec<f32> = order.iter().map(|&i| st.area[i] as f32).collect();
    // Cell kinds as the classify pass makes them: liquid where a particle is.
    let mut kind = vec![CellKind::Air; grid.cell_count()];
    for q in &position {
        let u = ((DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64) - grid.origin) / grid.dx)
            .floor()
            .as_uvec3();
        kind[grid.cell_index(u.x as usize, u.y as usize, u.z as usize)] = CellKind::Liquid;
    }
    assert_eq!(kind.iter().filter(|k| **k == CellKind::Liquid).count(), 8);
    Scene {
        grid,
        kind,
        sph_origin: lo.as_vec3(),
        h,
        sph_dims,
        position,
        area_raw,
        cells,
        material: HeatMaterial {
            mass: 1000.0 * p.rest_volume(),
            heat_capacity: C_LIQUID,
            conductivity: KAPPA_LIQUID,
        },
        c_a: area_calibration(s, h),
        params: HeatParams::air(AirParams::default().density, h),
    }
}

impl Scene {
    /// The CPU twin's particles from exactly what the GPU gets (f32 positions and areas).
    fn particles(&self, t: &[f32]) -> Vec<HeatParticle> {
        self.position
            .iter()
            .zip(&self.area_raw)
            .zip(t)
            .map(|((q, &a), &t)| HeatParticle {
                x: DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64),
                capacity: q[3] as f64 * self.material.mass * self.material.heat_capacity,
                conductivity: self.material.conductivity,
                area: a as f64 / self.c_a,
                t: t as f64,
                fixed: false,
            })
            .collect()
    }

    fn air(&self, t: f64) -> AirFields<f64> {
        let mut f = AirFields::uniform(&self.grid, t, 0.0);
        f.kind = self.kind.clone();
        f
    }

    /// Block temperatures: T_BLOCK plus a gradient along x (so that pairs differ).
    fn block_temperatures(&self) -> Vec<f32> {
        self.position
            .iter()
            .map(|q| (T_BLOCK + 100.0 * (q[0] as f64 - 0.08)) as f32)
            .collect()
    }

    fn u(&self) -> f64 {
        transfer_coefficient(KAPPA_LIQUID, self.params.air_conductivity, self.h)
    }
}

/// The GPU side of one scene: the particle buffers, the air and the passes.
struct Gpu {
    air: AirBuffers,
    coupling: HeatCoupling,
    temperature: wgpu::Buffer,
    n: usize,
}

fn storage(ctx: &GpuContext, label: &str, bytes: &[u8]) -> wgpu::Buffer {
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytes,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        })
}

fn upload(ctx: &GpuContext, sc: &Scene, t_particles: &[f32], air: &AirFields<f64>, dt: f32) -> Gpu {
    upload_with(ctx, sc, t_particles, air, dt, None)
}

fn upload_with(
    ctx: &GpuContext,
    sc: &Scene,
    t_particles: &[f32],
    air: &AirFields<f64>,
    dt: f32,
    plate: Option<&Plate>,
) -> Gpu {
    upload_full(ctx, sc, t_particles, air, dt, plate, None).0
}

/// [`upload_with`] whose plate may be a dynamic solid (`rigid`: (m_k C_k, air-facing) per
/// plate particle); also returns the plate's (T, κ) buffer, which the exchange updates.
fn upload_full(
    ctx: &GpuContext,
    sc: &Scene,
    t_particles: &[f32],
    air: &AirFields<f64>,
    dt: f32,
    plate: Option<&Plate>,
    rigid: Option<&[[f32; 2]]>,
) -> (Gpu, Option<wgpu::Buffer>) {
    let n = sc.position.len();
    let velocity = vec![[0.0f32; 4]; n]; // material 0 in w
    let fields: Vec<[f32; 4]> = sc.area_raw.iter().map(|&a| [1000.0, 0.0, 0.0, a]).collect();
    let cells = storage(ctx, "cells", bytemuck::cast_slice(&sc.cells));
    let position = storage(ctx, "position", bytemuck::cast_slice(&sc.position));
    let velocity = storage(ctx, "velocity", bytemuck::cast_slice(&velocity));
    let fields = storage(ctx, "fields", bytemuck::cast_slice(&fields));
    let temperature = storage(ctx, "temperature", bytemuck::cast_slice(t_particles));
    let live = storage(
        ctx,
        "live",
        bytemuck::cast_slice(&[n as u32, n as u32, 0, 0]),
    );
    let air_buffers = AirBuffers::new(ctx, &sc.grid, &AirParams::default(), &[], &air.to_f32());
    air_buffers.write_dt(ctx, dt);
    let sources = HeatSources {
        cells: &cells,
        position: &position,
        velocity: &velocity,
        fields: &fields,
        temperature: &temperature,
        live: &live,
        grid_origin: sc.sph_origin,
        h: sc.h as f32,
        grid_dims: sc.sph_dims,
        capacity: n as u32,
        rigid: None,
    };
    let rigid_buffers = plate.map(|p| {
        (
            storage(ctx, "boundary cells", bytemuck::cast_slice(&p.cells)),
            storage(ctx, "boundary", bytemuck::cast_slice(&p.packed)),
            storage(ctx, "boundary thermal", bytemuck::cast_slice(&p.thermal)),
            rigid.map(|r| storage(ctx, "boundary rigid", bytemuck::cast_slice(r))),
        )
    });
    let sources = HeatSources {
        rigid: plate
            .zip(rigid_buffers.as_ref())
            .map(|(p, b)| RigidSources {
                cells: &b.0,
                packed: &b.1,
                thermal: &b.2,
                origin: Vec3::ZERO,
                step: p.step,
                area: p.area as f32,
                dynamic: b.3.as_ref().map(|r| (r, p.x.len() as u32)),
            }),
        ..sources
    };
    let coupling = HeatCoupling::new(
        ctx,
        &air_buffers,
        &sources,
        &[sc.material],
        &sc.params,
        1.0 / sc.c_a,
    )
    .unwrap();
    // The bind groups hold the buffers; keep the temperature handles to read them back.
    (
        Gpu {
            air: air_buffers,
            coupling,
            temperature,
            n,
        },
        rigid_buffers.map(|b| b.2),
    )
}

impl Gpu {
    fn run(&self, ctx: &GpuContext, steps: usize) {
        for batch in 0..steps.div_ceil(100) {
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            {
                let mut c = enc.begin_compute_pass(&Default::default());
                for _ in 0..(steps - 100 * batch).min(100) {
                    self.coupling.encode(&mut c);
                }
            }
            ctx.queue.submit([enc.finish()]);
        }
    }

    /// (particle T, cell T_c).
    fn read(&self, ctx: &GpuContext) -> (Vec<f32>, Vec<f32>) {
        let p: Vec<f32> = bytemuck::pod_collect_to_vec(
            &read_buffer(ctx, &self.temperature, self.n as u64 * 4).unwrap(),
        );
        let n = self.air.grid.cell_count();
        let c: Vec<f32> = bytemuck::pod_collect_to_vec(
            &read_buffer(ctx, &self.air.temperature, n as u64 * 4).unwrap(),
        );
        (p, c)
    }
}

fn heat_of(sc: &Scene, t_particles: &[f32], t_cells: &[f32]) -> f64 {
    let mut air = sc.air(0.0);
    air.temperature = t_cells.iter().map(|&t| t as f64).collect();
    total_heat(&sc.grid, &air, &sc.particles(t_particles), &sc.params)
}

#[test]
fn h2_first_step_rates_are_the_formula() {
    let sc = scene();
    let t0 = sc.block_temperatures();
    let dt = 0.05;
    let u = sc.u();
    let air0 = sc.air(T_AIR);
    let mut air = air0.clone();
    let mut parts = sc.particles(&t0);
    let stats = exchange(&sc.grid, &mut air, &mut parts, &sc.params, dt);
    assert_eq!(
        stats.limited_pairs, 0,
        "a step far below the stability bound"
    );
    assert!(stats.exchanging > 100, "{stats:?}");
    // Eq. 4.8 with uniform T_c: dT_i/dτ = A_i U (T_c − T_i)/(m_i C_i), for the particles with
    // an air cell in their stencil; 0 for the others.
    let before = sc.particles(&t0);
    let mut expected_cells = 0.0;
    let mut worst_cpu = 0.0f64;
    let mut rates = Vec::new();
    for (q, after) in before.iter().zip(&parts) {
        let exposed = stencil(&sc.grid, &sc.kind, q.x).is_some();
        let rate = if exposed {
            q.area * u * (T_AIR - q.t) / q.capacity
        } else {
            0.0
        };
        expected_cells -= rate * q.capacity;
        rates.push(rate);
        let got = (after.t - q.t) / dt;
        worst_cpu = worst_cpu.max((got - rate).abs() / rate.abs().max(1e-30));
    }
    // Eq. 4.9 summed over the cells: Σ_c ρ C V dT_c/dτ = Σ_i A_i U (T_i − T_c).
    let cap = sc.params.cell_capacity(&sc.grid);
    let got_cells: f64 = air
        .temperature
        .iter()
        .zip(&air0.temperature)
        .map(|(a, b)| (a - b) * cap / dt)
        .sum();
    let cell_err = (got_cells - expected_cells).abs() / expected_cells.abs();
    println!("H2 CPU: particle rates worst rel. error {worst_cpu:.1e}, cells {cell_err:.1e}");
    assert!(worst_cpu < 1e-9, "CPU particle rates off by {worst_cpu:e}");
    assert!(cell_err < 1e-12, "CPU cell side off by {cell_err:e}");

    // The GPU: ΔT in f32 against the same formula; rates of the exposed particles.
    let ctx = gpu();
    let g = upload(&ctx, &sc, &t0, &air0, dt as f32);
    g.run(&ctx, 1);
    let (tp, tc) = g.read(&ctx);
    let max_rate = rates.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    let mut worst = 0.0f64;
    for ((after, before), rate) in tp.iter().zip(&t0).zip(&rates) {
        let got = (*after as f64 - *before as f64) / dt;
        worst = worst.max((got - rate).abs() / max_rate);
    }
    let got_cells: f64 = tc.iter().map(|&t| (t as f64 - T_AIR) * cap / dt).sum();
    let cell_err = (got_cells - expected_cells).abs() / expected_cells.abs();
    println!("H2 GPU: particle rates worst error {worst:.1e} of the largest, cells {cell_err:.1e}");
    // f32: T ≈ 60 carries 4e-6 K of rounding, the step moves the fastest particle by
    // max_rate·dτ ≈ 3e-3 K: 1e-3 of it is the resolution of the readback, not of the rate.
    assert!(
        worst < 2e-3,
        "GPU particle rates off by {worst:e} of the largest"
    );
    assert!(cell_err < 1e-3, "GPU cell side off by {cell_err:e}");
}

#[test]
fn h1_heat_is_conserved_over_1000_steps() {
    let sc = scene();
    let t0 = sc.block_temperatures();
    let dt = 0.5;
    let mut air = sc.air(T_AIR);
    let mut parts = sc.particles(&t0);
    let e0 = total_heat(&sc.grid, &air, &parts, &sc.params);
    for _ in 0..1000 {
        exchange(&sc.grid, &mut air, &mut parts, &sc.params, dt);
    }
    let e1 = total_heat(&sc.grid, &air, &parts, &sc.params);
    let drift = (e1 - e0).abs() / e0.abs();
    // The heat really moved: the block lost a good part of its excess.
    let mean_block: f64 = parts.iter().map(|q| q.t).sum::<f64>() / parts.len() as f64;
    println!("H1 CPU: drift {drift:.1e}, block mean {mean_block:.2} °C");
    assert!(
        mean_block < T_BLOCK - 5.0,
        "the block barely cooled: {mean_block}"
    );
    assert!(drift < 1e-12, "CPU f64 drift {drift:e}");

    let ctx = gpu();
    let g = upload(&ctx, &sc, &t0, &sc.air(T_AIR), dt as f32);
    let (tp0, tc0) = g.read(&ctx);
    let e0 = heat_of(&sc, &tp0, &tc0);
    g.run(&ctx, 1000);
    let (tp, tc) = g.read(&ctx);
    let e1 = heat_of(&sc, &tp, &tc);
    let drift = (e1 - e0).abs() / e0.abs();
    let mean_gpu: f64 = tp.iter().map(|&t| t as f64).sum::<f64>() / tp.len() as f64;
    println!("H1 GPU: drift {drift:.1e}, block mean {mean_gpu:.2} °C (CPU {mean_block:.2})");
    assert!(drift < 1e-5, "GPU f32 drift {drift:e}");
    assert!(
        (mean_gpu - mean_block).abs() < 0.01,
        "GPU {mean_gpu} vs CPU {mean_block}"
    );
}

/// Perfect internal conduction (κ → ∞, the lumped limit): every particle at the block's mean.
fn mix_block(parts: &mut [HeatParticle]) {
    let cap: f64 = parts.iter().map(|q| q.capacity).sum();
    let mean = parts.iter().map(|q| q.capacity * q.t).sum::<f64>() / cap;
    for q in parts {
        q.t = mean;
    }
}

#[test]
fn h3_lumped_newton_cooling_has_the_time_constant_of_the_calibrated_area() {
    let sc = scene();
    let t0 = vec![T_BLOCK as f32; sc.position.len()];
    let mut parts = sc.particles(&t0);
    let cap: f64 = parts.iter().map(|q| q.capacity).sum();
    let u = sc.u();
    let area_all: f64 = parts.iter().map(|q| q.area).sum();
    let mut air = sc.air(T_AIR);
    let probe = exchange(
        &sc.grid,
        &mut air.clone(),
        &mut parts.clone(),
        &sc.params,
        0.0,
    );
    let tau = cap / (u * probe.exposed_area);
    let geometric = 6.0 * 0.08 * 0.08;
    println!(
        "H3: calibrated ΣA / geometric {:.3}, exposed / all {:.3}, τ = {tau:.1} s",
        area_all / geometric,
        probe.exposed_area / area_all
    );
    let dt = tau / 200.0;
    let (mut ts, mut ys) = (Vec::new(), Vec::new());
    for step in 0..400 {
        // The air is a thermostat (a huge reservoir): T_c back to T_air after every step.
        for (t, k) in air.temperature.iter_mut().zip(&sc.kind) {
            if *k == CellKind::Air {
                *t = T_AIR;
            }
        }
        exchange(&sc.grid, &mut air, &mut parts, &sc.params, dt);
        mix_block(&mut parts);
        ts.push((step + 1) as f64 * dt);
        ys.push((parts[0].t - T_AIR).ln());
    }
    // Least-squares slope of ln(T − T_air) over t: −1/τ.
    let n = ts.len() as f64;
    let (mt, my) = (ts.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let slope = ts
        .iter()
        .zip(&ys)
        .map(|(t, y)| (t - mt) * (y - my))
        .sum::<f64>()
        / ts.iter().map(|t| (t - mt) * (t - mt)).sum::<f64>();
    let fitted = -1.0 / slope;
    let err = (fitted - tau).abs() / tau;
    println!(
        "H3: fitted τ {fitted:.2} s vs Σ m C / (U Σ A) = {tau:.2} s ({:.2} %)",
        100.0 * err
    );
    assert!(err < 0.05, "fitted τ {fitted} vs {tau}");
    // The exposed area is the calibrated one of the whole cube here (faces on cell faces).
    assert!(
        probe.exposed_area / area_all > 0.95,
        "{probe:?} of {area_all}"
    );
}

#[test]
fn h4_two_reservoirs_reach_the_mixed_temperature() {
    let sc = scene();
    let t0 = vec![T_BLOCK as f32; sc.position.len()];
    let mut parts = sc.particles(&t0);
    let mut air = sc.air(T_AIR);
    let cap_p: f64 = parts.iter().map(|q| q.capacity).sum();
    let air_cells = sc.kind.iter().filter(|k| **k == CellKind::Air).count();
    let cap_a = air_cells as f64 * sc.params.cell_capacity(&sc.grid);
    let want = (cap_p * T_BLOCK + cap_a * T_AIR) / (cap_p + cap_a);
    for _ in 0..3000 {
        exchange(&sc.grid, &mut air, &mut parts, &sc.params, 1.0);
        mix_block(&mut parts);
        // Well-mixed air (fast transport): every air cell at the air's mean.
        let mean = sc
            .kind
            .iter()
            .zip(&air.temperature)
            .filter(|(k, _)| **k == CellKind::Air)
            .map(|(_, t)| t)
            .sum::<f64>()
            / air_cells as f64;
        for (t, k) in air.temperature.iter_mut().zip(&sc.kind) {
            if *k == CellKind::Air {
                *t = mean;
            }
        }
    }
    let air_t = air.temperature[0];
    println!(
        "H4: block {:.4} °C, air {air_t:.4} °C, expected {want:.4} °C (C_p {cap_p:.2}, C_a {cap_a:.2} J/K)",
        parts[0].t
    );
    assert!((parts[0].t - want).abs() < 0.05 && (air_t - want).abs() < 0.05);
    assert!(
        (want - T_AIR).abs() > 5.0 && (T_BLOCK - want).abs() > 5.0,
        "both reservoirs matter"
    );
}

#[test]
fn the_stability_bound_keeps_the_step_bounded_and_conservative() {
    let sc = scene();
    let t0 = sc.block_temperatures();
    let mut air = sc.air(T_AIR);
    let mut parts = sc.particles(&t0);
    let e0 = total_heat(&sc.grid, &air, &parts, &sc.params);
    let (lo, hi) = (T_AIR, t0.iter().fold(0.0f64, |m, &t| m.max(t as f64)));
    for _ in 0..5 {
        let stats = exchange(&sc.grid, &mut air, &mut parts, &sc.params, 500.0);
        assert!(stats.limited_pairs > 0);
    }
    let e1 = total_heat(&sc.grid, &air, &parts, &sc.params);
    assert!((e1 - e0).abs() / e0 < 1e-12);
    // Without the bound a 500 s step would overshoot by far (τ of a particle ≈ 40 s).
    for t in parts
        .iter()
        .map(|q| q.t)
        .chain(air.temperature.iter().copied())
    {
        assert!(t >= lo - 1e-9 && t <= hi + 1e-9, "{t} outside [{lo}, {hi}]");
    }
}

#[test]
fn gpu_matches_the_cpu_twin_and_repeats_bit_for_bit() {
    let sc = scene();
    let t0 = sc.block_temperatures();
    let ctx = gpu();
    // 20 ordinary steps, then 3 far beyond the stability bound (the limits take part).
    for (dt, steps) in [(0.5, 20), (500.0, 3)] {
        let mut air = sc.air(T_AIR);
        let mut parts = sc.particles(&t0);
        for _ in 0..steps {
            exchange(&sc.grid, &mut air, &mut parts, &sc.params, dt);
        }
        let g = upload(&ctx, &sc, &t0, &sc.air(T_AIR), dt as f32);
        g.run(&ctx, steps);
        let (tp, tc) = g.read(&ctx);
        let moved = parts
            .iter()
            .zip(&t0)
            .map(|(q, &t)| (q.t - t as f64).abs())
            .fold(0.0, f64::max);
        let worst_p = parts
            .iter()
            .zip(&tp)
            .map(|(q, &t)| (q.t - t as f64).abs())
            .fold(0.0, f64::max);
        let worst_c = air
            .temperature
            .iter()
            .zip(&tc)
            .map(|(a, &b)| (a - b as f64).abs())
            .fold(0.0, f64::max);
        println!(
            "GPU vs CPU, Δτ {dt} s × {steps}: particles {worst_p:.1e} K, cells {worst_c:.1e} K \
             (largest change {moved:.2} K)"
        );
        assert!(moved > 0.1, "nothing moved");
        assert!(worst_p < 1e-3 * moved && worst_c < 1e-3 * moved);
        // A second run from the same state: the same bits.
        let g2 = upload(&ctx, &sc, &t0, &sc.air(T_AIR), dt as f32);
        g2.run(&ctx, steps);
        let (tp2, tc2) = g2.read(&ctx);
        assert!(tp.iter().zip(&tp2).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(tc.iter().zip(&tc2).all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}

#[test]
fn a_skipped_air_step_changes_nothing() {
    let sc = scene();
    let t0 = sc.block_temperatures();
    let ctx = gpu();
    let g = upload(&ctx, &sc, &t0, &sc.air(T_AIR), 0.5);
    // What air_step_args writes for a skipped step: every dispatch argument zero.
    ctx.queue
        .write_buffer(&g.air.args, 0, &vec![0u8; g.air.args.size() as usize]);
    let before = g.read(&ctx);
    g.run(&ctx, 3);
    let after = g.read(&ctx);
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&before.0), bits(&after.0));
    assert_eq!(bits(&before.1), bits(&after.1));
    // And with the arguments back, the same buffers do move.
    ctx.queue.write_buffer(
        &g.air.args,
        0,
        bytemuck::cast_slice(&sphlux::air::gpu_types::step_args(&sc.grid)),
    );
    g.run(&ctx, 1);
    assert_ne!(bits(&before.0), bits(&g.read(&ctx).0));
}

const T_WALL: f32 = 0.0;
const KAPPA_WALL: f32 = 1.0;

/// A plate of thermostat rigid particles filling the bottom row of cells (4 layers of s; the
/// top two reach the air cells above, the bottom two only the plate's own solid cells), as the
/// solver's boundary buffers hold it (packed positions sorted by SPH cell, (T, κ)).
struct Plate {
    x: Vec<DVec3>,
    packed: Vec<[u32; 2]>,
    cells: Vec<u32>,
    thermal: Vec<[f32; 2]>,
    step: f32,
    area: f64,
}

fn plate(sc: &Scene) -> Plate {
    let s = sc.grid.dx / 4.0;
    let step = (s / 8.0) as f32;
    let dims = sc.sph_dims;
    let mut items: Vec<(u32, [u32; 3])> = Vec::new();
    let across = sc.grid.dims.x * 4;
    for l in 0..4u32 {
        for k in 0..across {
            for i in 0..across {
                let q = [8 * i + 4, 8 * l + 4, 8 * k + 4];
                let x = q.map(|v| v as f32 * step);
                let c = x.map(|v| ((v as f64 / sc.h).floor() as u32).min(dims.x - 1));
                items.push((c[0] + dims.x * (c[1] + dims.y * c[2]), q));
            }
        }
    }
    items.sort_by_key(|(c, _)| *c);
    let mut cells = vec![0u32; (dims.x * dims.y * dims.z) as usize];
    for (c, _) in &items {
        cells[*c as usize] += 1;
    }
    let mut end = 0;
    for v in cells.iter_mut() {
        end += *v;
        *v = end;
    }
    Plate {
        x: items
            .iter()
            .map(|(_, q)| q.map(|v| (v as f32 * step) as f64).into())
            .collect(),
        packed: items
            .iter()
            .map(|(_, q)| [q[0] | (q[1] << 21), (q[1] >> 11) | (q[2] << 10)])
            .collect(),
        cells,
        thermal: vec![[T_WALL, KAPPA_WALL]; items.len()],
        step,
        area: rigid_area(s, sc.h),
    }
}

#[test]
fn thermostat_walls_exchange_with_the_air() {
    let mut sc = scene();
    let pl = plate(&sc);
    // The plate's cells are solid.
    for (c, k) in sc.kind.iter_mut().enumerate() {
        if sc.grid.cell_coords(c).1 == 0 {
            *k = CellKind::Solid;
        }
    }
    let t0 = sc.block_temperatures();
    let walls = |parts: &mut Vec<HeatParticle>| {
        parts.extend(pl.x.iter().map(|&x| HeatParticle {
            x,
            capacity: 1.0,
            conductivity: KAPPA_WALL as f64,
            area: pl.area,
            t: T_WALL as f64,
            fixed: true,
        }))
    };
    // First step (Eq. 4.9 summed over the cells): Σ_c ρ C V ΔT_c / dτ = Σ_j A_j U_j (T_j − T_c)
    // over the exposed liquid and wall particles.
    let dt = 0.05;
    let cap = sc.params.cell_capacity(&sc.grid);
    let mut parts = sc.particles(&t0);
    walls(&mut parts);
    let mut expected = 0.0;
    let mut exposed_walls = 0;
    for q in &parts {
        if stencil(&sc.grid, &sc.kind, q.x).is_some() {
            let u = transfer_coefficient(q.conductivity, sc.params.air_conductivity, sc.h);
            expected += q.area * u * (q.t - T_AIR);
            exposed_walls += q.fixed as usize;
        }
    }
    // The top two of four layers, less what the cube covers.
    assert!(
        exposed_walls > 256 && exposed_walls <= 512,
        "{exposed_walls}"
    );
    let mut air = sc.air(T_AIR);
    exchange(&sc.grid, &mut air, &mut parts, &sc.params, dt);
    let sum = |t: &[f64]| t.iter().map(|&t| (t - T_AIR) * cap / dt).sum::<f64>();
    let cpu_err = (sum(&air.temperature) - expected).abs() / expected.abs();
    assert!(parts
        .iter()
        .filter(|q| q.fixed)
        .all(|q| q.t == T_WALL as f64));

    let ctx = gpu();
    let g = upload_with(&ctx, &sc, &t0, &sc.air(T_AIR), dt as f32, Some(&pl));
    g.run(&ctx, 1);
    let (_, tc) = g.read(&ctx);
    let tc: Vec<f64> = tc.iter().map(|&t| t as f64).collect();
    let gpu_err = (sum(&tc) - expected).abs() / expected.abs();
    println!("walls: first-step cell heat vs formula: CPU {cpu_err:.1e}, GPU {gpu_err:.1e}");
    assert!(cpu_err < 1e-12 && gpu_err < 1e-3);

    // GPU vs CPU over 20 steps with the walls.
    let mut parts = sc.particles(&t0);
    walls(&mut parts);
    let mut air = sc.air(T_AIR);
    for _ in 0..20 {
        exchange(&sc.grid, &mut air, &mut parts, &sc.params, 0.5);
    }
    let g = upload_with(&ctx, &sc, &t0, &sc.air(T_AIR), 0.5, Some(&pl));
    g.run(&ctx, 20);
    let (tp, tc) = g.read(&ctx);
    let moved = air
        .temperature
        .iter()
        .map(|t| (t - T_AIR).abs())
        .fold(0.0, f64::max);
    let worst_c = air
        .temperature
        .iter()
        .zip(&tc)
        .map(|(a, &b)| (a - b as f64).abs())
        .fold(0.0, f64::max);
    let worst_p = parts
        .iter()
        .zip(&tp)
        .map(|(q, &t)| (q.t - t as f64).abs())
        .fold(0.0, f64::max);
    println!("walls: GPU vs CPU cells {worst_c:.1e} K, particles {worst_p:.1e} K (air moved {moved:.2} K)");
    assert!(moved > 0.5 && worst_c < 1e-3 * moved && worst_p < 1e-3 * moved);
}

/// The air step's start (Δτ and dispatch arguments from the SPH step) and the exchange, as a
/// coupled run records them after every SPH step.
struct Coupled {
    args: sphlux::air::gpu::step::StepArgsPass,
    heat: HeatCoupling,
}

impl sphlux::sim::gpu::StepExtension for Coupled {
    fn encode_step(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut c = encoder.begin_compute_pass(&Default::default());
        self.args.encode(&mut c);
        self.heat.encode(&mut c);
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

#[test]
fn couples_to_the_gpu_solver() {
    let text = r#"
[simulation]
particle_spacing = 0.02

[[materials]]
name = "warm"
heat_capacity = 50.0

[[fluids]]
material = "warm"
shape = { kind = "box", min = [0.06, 0.02, 0.06], max = [0.14, 0.1, 0.14] }
temperature = { kind = "constant", value = 60.0 }

[[boundaries]]
kind = "container"
min = [0.0, 0.0, 0.0]
max = [0.2, 0.2, 0.2]
temperature = 0.0
heat_conductivity = 1.0
"#;
    let settings = parse_settings(text, "air_heat_coupled.toml", "coupled").unwrap();
    let ctx = gpu();
    let mut solver = sphlux::sim::gpu::GpuSolver::from_settings(&ctx, &settings).unwrap();
    let p = solver.params;
    let h = p.h as f64;
    let grid = AirGrid::new(
        Vec3::from(p.domain_min).as_dvec3(),
        Vec3::from(p.domain_max).as_dvec3(),
        h,
        2,
        [FaceBoundary::Closed; 6],
    );
    let air = AirBuffers::new(
        &ctx,
        &grid,
        &AirParams::default(),
        &[],
        &AirFields::uniform(&grid, T_AIR as f32, 0.0),
    );
    let coupled = {
        let src = solver.coupling_sources();
        assert!(src.boundary_conducts);
        let sources = HeatSources::from_coupling(&src, solver.particles.capacity);
        Coupled {
            args: sphlux::air::gpu::step::StepArgsPass::new(&ctx, &air, src.state).unwrap(),
            heat: HeatCoupling::new(
                &ctx,
                &air,
                &sources,
                &sphlux::air::gpu::heat::solver_materials(&p),
                &HeatParams::air(AirParams::default().density, h),
                1.0 / area_calibration(p.spacing as f64, h),
            )
            .unwrap(),
        }
    };
    solver.attach(std::sync::Arc::new(coupled));
    solver.advance_to(&ctx, 0.05).unwrap();
    ctx.check_errors().unwrap();
    let t = air.download(&ctx).unwrap().temperature;
    let (lo, hi) = t
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    println!("coupled: air T in [{lo:.4}, {hi:.4}] °C after 0.05 s");
    // The warm block heats the air near it, the 0 °C walls cool the air next to them.
    assert!(t.iter().all(|x| x.is_finite()));
    assert!(
        hi > T_AIR as f32 + 1e-3 && lo < T_AIR as f32 - 1e-3,
        "[{lo}, {hi}]"
    );
}

#[test]
fn dynamic_solids_exchange_with_the_air_like_the_cpu_twin_and_conserve_heat() {
    // The plate of `thermostat_walls_exchange_with_the_air` as a dynamic solid (design note
    // §2.2, §2.3) at 0 °C with a small capacity, so that it warms visibly; only its top two
    // layers face the air (A33: A = 0 below). Liquid block, plate and air against the f64 twin
    // over 20 steps, then Σ m C T of all three (H1) over 1000 steps.
    let mut sc = scene();
    let pl = plate(&sc);
    for (c, k) in sc.kind.iter_mut().enumerate() {
        if sc.grid.cell_coords(c).1 == 0 {
            *k = CellKind::Solid;
        }
    }
    let t0 = sc.block_temperatures();
    let cap = 0.02; // J/K per plate particle
    let rigid: Vec<[f32; 2]> = pl
        .packed
        .iter()
        .map(|w| {
            let y = (w[0] >> 21) | ((w[1] & 0x3ff) << 11);
            [cap as f32, if (y - 4) / 8 >= 2 { 1.0 } else { 0.0 }]
        })
        .collect();
    let particles = |t: &[f32], t_plate: &[f32]| {
        let mut parts = sc.particles(t);
        parts.extend(
            pl.x.iter()
                .zip(&rigid)
                .zip(t_plate)
                .map(|((&x, r), &t)| HeatParticle {
                    x,
                    capacity: r[0] as f64,
                    conductivity: KAPPA_WALL as f64,
                    area: pl.area * r[1] as f64,
                    t: t as f64,
                    fixed: false,
                }),
        );
        parts
    };
    let plate_t0 = vec![T_WALL; pl.x.len()];
    let dt = 0.5;
    let mut parts = particles(&t0, &plate_t0);
    let mut air = sc.air(T_AIR);
    for _ in 0..20 {
        exchange(&sc.grid, &mut air, &mut parts, &sc.params, dt);
    }
    let ctx = gpu();
    let (g, plate_buf) = upload_full(
        &ctx,
        &sc,
        &t0,
        &sc.air(T_AIR),
        dt as f32,
        Some(&pl),
        Some(&rigid),
    );
    let plate_buf = plate_buf.unwrap();
    let read_plate = || -> Vec<f32> {
        let th: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(
            &read_buffer(&ctx, &plate_buf, pl.x.len() as u64 * 8).unwrap(),
        );
        th.iter().map(|t| t[0]).collect()
    };
    g.run(&ctx, 20);
    let (tp, tc) = g.read(&ctx);
    let tplate = read_plate();
    let n = sc.position.len();
    let warmed = parts[n..]
        .iter()
        .map(|q| q.t - T_WALL as f64)
        .fold(0.0, f64::max);
    let worst_plate = parts[n..]
        .iter()
        .zip(&tplate)
        .map(|(q, &t)| (q.t - t as f64).abs())
        .fold(0.0, f64::max);
    let worst_c = air
        .temperature
        .iter()
        .zip(&tc)
        .map(|(a, &b)| (a - b as f64).abs())
        .fold(0.0, f64::max);
    let worst_p = parts[..n]
        .iter()
        .zip(&tp)
        .map(|(q, &t)| (q.t - t as f64).abs())
        .fold(0.0, f64::max);
    let deep_moved = parts[n..]
        .iter()
        .zip(&rigid)
        .any(|(q, r)| r[1] == 0.0 && q.t != T_WALL as f64);
    println!(
        "dynamic plate: warmed up to {warmed:.2} K in 20 steps; GPU vs CPU plate {worst_plate:.1e} K, \
         cells {worst_c:.1e} K, liquid {worst_p:.1e} K"
    );
    assert!(warmed > 0.5, "the plate barely warmed: {warmed}");
    assert!(
        !deep_moved,
        "a plate particle without air-facing area exchanged"
    );
    assert!(worst_plate < 1e-3 * warmed && worst_c < 1e-3 * warmed && worst_p < 1e-3 * warmed);

    // H1 with the dynamic solid: Σ m C T over liquid, plate and cells.
    let (g, plate_buf2) = upload_full(
        &ctx,
        &sc,
        &t0,
        &sc.air(T_AIR),
        dt as f32,
        Some(&pl),
        Some(&rigid),
    );
    let plate_buf2 = plate_buf2.unwrap();
    let total = |tp: &[f32], tc: &[f32], tplate: &[f32]| {
        let mut a = sc.air(0.0);
        a.temperature = tc.iter().map(|&t| t as f64).collect();
        total_heat(&sc.grid, &a, &particles(tp, tplate), &sc.params)
    };
    let read2 = || -> Vec<f32> {
        let th: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(
            &read_buffer(&ctx, &plate_buf2, pl.x.len() as u64 * 8).unwrap(),
        );
        th.iter().map(|t| t[0]).collect()
    };
    let (tp0, tc0) = g.read(&ctx);
    let e0 = total(&tp0, &tc0, &read2());
    g.run(&ctx, 1000);
    let (tp1, tc1) = g.read(&ctx);
    let tplate1 = read2();
    let e1 = total(&tp1, &tc1, &tplate1);
    let drift = (e1 - e0).abs() / e0.abs();
    let plate_mean = tplate1.iter().map(|&t| t as f64).sum::<f64>() / tplate1.len() as f64;
    println!("H1 GPU with a dynamic solid: drift {drift:.1e} over 1000 steps, plate mean {plate_mean:.2} °C");
    assert!(plate_mean > T_WALL as f64 + 1.0);
    assert!(drift < 1e-5, "GPU f32 drift {drift:e}");
}
