//! Evaporation of liquid particles into the air (Sec. 4.4.3; design note §2.8, A18): the f64
//! reference `phase::particles` against the model and the GPU passes
//! (`phase::gpu::particles`) against it; mass conservation particles + cells.
//!
//! The particles are synthetic (random positions, weights, areas, temperatures, velocities in
//! a 8 cm box of 4³ air cells), sorted by the SPH grid's cells of edge h as the solver sorts
//! them; the pass reads only what the solver's buffers hold.

use glam::{DVec3, UVec3, Vec3};
use sphlux::air::gpu::AirBuffers;
use sphlux::air::humidity::{saturation_pressure, vapour_density, vapour_pressure};
use sphlux::air::{AirFields, AirGrid, AirParams, FaceBoundary};
use sphlux::gpu::{read_buffer, GpuContext};
use sphlux::phase::exchange::ExchangeAir;
use sphlux::phase::gpu::particles::{EvapSources, ParticleEvaporation};
use sphlux::phase::particles::{
    evaporate_particles, evaporate_particles_into, particle_evaporation, EvapParticle,
};
use sphlux::phase::PhaseParams;
use wgpu::util::DeviceExt;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn f32r(x: f64) -> f64 {
    x as f32 as f64
}

const H: f64 = 0.01;
/// m0 [kg]: small, so that particles lose percents per step and some die (A18).
const M0: f64 = 1e-6;
const AREA_SCALE: f64 = 1.0 / 1.138;

fn params() -> PhaseParams {
    PhaseParams {
        exaggeration: 1e3,
        ..Default::default()
    }
}

struct Scene {
    grid: AirGrid,
    air: AirFields<f64>,
    /// Sorted by SPH cell.
    x: Vec<[f32; 4]>,
    v: Vec<[f32; 4]>,
    area_raw: Vec<f32>,
    t: Vec<f32>,
    cells: Vec<u32>,
    sph_dims: UVec3,
}

fn scene(seed: u64, n: usize) -> Scene {
    let grid = AirGrid::new(
        DVec3::ZERO,
        DVec3::splat(0.08),
        H,
        2,
        [FaceBoundary::Closed; 6],
    );
    let mut r = Rng(seed);
    let mut air = AirFields::uniform(&grid, 20.0, 0.0);
    for c in 0..grid.cell_count() {
        air.temperature[c] = f32r(r.range(5.0, 35.0));
        air.vapour[c] = f32r(vapour_density(r.range(0.0, 1.2), air.temperature[c]));
    }
    for a in 0..3 {
        for u in &mut air.velocity[a] {
            *u = f32r(r.range(-0.5, 0.5));
        }
    }
    let sph_dims = UVec3::splat(8);
    let cell_of = |x: &[f32; 4]| {
        let q = |a: f32| ((a as f64 / H).floor() as u32).min(7);
        (q(x[0]) + 8 * (q(x[1]) + 8 * q(x[2]))) as usize
    };
    let mut parts: Vec<([f32; 4], [f32; 4], f32, f32)> = (0..n)
        .map(|k| {
            let w = if k % 17 == 0 {
                0.0 // dead already
            } else if k % 5 == 0 {
                r.range(0.021, 0.05) // near w_min
            } else {
                r.range(0.1, 1.0)
            };
            let x = [
                r.range(0.0, 0.08) as f32,
                r.range(0.0, 0.08) as f32,
                r.range(0.0, 0.08) as f32,
                w as f32,
            ];
            let v = [
                r.range(-0.3, 0.3) as f32,
                r.range(-0.3, 0.3) as f32,
                r.range(-0.3, 0.3) as f32,
                0.0,
            ];
            let area = if k % 7 == 0 { 0.0 } else { r.range(0.0, 2e-6) };
            (x, v, area as f32, r.range(0.0, 70.0) as f32)
        })
        .collect();
    parts.sort_by_key(|p| cell_of(&p.0));
    let mut cells = vec![0u32; 512];
    for p in &parts {
        cells[cell_of(&p.0)] += 1;
    }
    let mut end = 0;
    for c in cells.iter_mut() {
        end += *c;
        *c = end;
    }
    Scene {
        grid,
        air,
        x: parts.iter().map(|p| p.0).collect(),
        v: parts.iter().map(|p| p.1).collect(),
        area_raw: parts.iter().map(|p| p.2).collect(),
        t: parts.iter().map(|p| p.3).collect(),
        cells,
        sph_dims,
    }
}

impl Scene {
    fn particles(&self) -> Vec<EvapParticle> {
        (0..self.x.len())
            .map(|i| {
                let x = self.x[i];
                let v = self.v[i];
                EvapParticle {
                    x: DVec3::new(x[0] as f64, x[1] as f64, x[2] as f64),
                    v: DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64),
                    w: x[3] as f64,
                    t: self.t[i] as f64,
                    area: self.area_raw[i] as f64 * AREA_SCALE,
                }
            })
            .collect()
    }
    fn vapour_mass(&self) -> Vec<f64> {
        let v = self.grid.cell_volume();
        self.air.vapour.iter().map(|r| r * v).collect()
    }
}

fn total(particles: &[EvapParticle], m: &[f64]) -> f64 {
    particles.iter().map(|p| p.w * M0).sum::<f64>() + m.iter().sum::<f64>()
}

#[test]
fn one_particle_loses_the_model_rate() {
    // Eq. 4.6 with the relative speed (A7): r = A (a + b‖u − v‖) Δp.
    let p = params();
    let q = EvapParticle {
        x: DVec3::splat(0.04),
        v: DVec3::new(0.0, 0.2, 0.0),
        w: 0.8,
        t: 50.0,
        area: 1e-6,
    };
    let p_c = vapour_pressure(0.005, 20.0);
    let speed = (DVec3::new(0.3, 0.0, 0.0) - q.v).length();
    let dt = 1e-3;
    let want = q.area * (p.a_eff() + p.b_eff() * speed) * (saturation_pressure(50.0) - p_c) * dt;
    let (e, w) = particle_evaporation(&p, &q, p_c, speed, M0, dt);
    assert!((e / want - 1.0).abs() < 1e-12);
    assert!((w - (0.8 - want / M0)).abs() < 1e-15);
    // Humid air above saturation: no condensation onto particles.
    let (e, w) = particle_evaporation(&p, &q, 2.0 * saturation_pressure(50.0), speed, M0, dt);
    assert_eq!((e, w), (0.0, 0.8));
    // Below w_min after the step: all of it goes (A18).
    let small = EvapParticle { w: 0.021, ..q };
    let (e, w) = particle_evaporation(&p, &small, p_c, speed, M0, 0.05);
    assert_eq!(w, 0.0);
    assert!((e - 0.021 * M0).abs() < 1e-18);
}

#[test]
fn cpu_conserves_mass_and_kills_below_min_weight() {
    let p = params();
    let sc = scene(3, 400);
    let mut parts = sc.particles();
    let mut m = sc.vapour_mass();
    let m_start = total(&parts, &m);
    let mut dead_before = parts.iter().filter(|q| q.w <= 0.0).count();
    let mut died = 0;
    let mut worst = 0.0f64;
    for _ in 0..100 {
        let mut ea = ExchangeAir {
            grid: &sc.grid,
            vapour_mass: &mut m,
            temperature: &sc.air.temperature,
            velocity: &sc.air.velocity,
        };
        evaporate_particles(&mut ea, &mut parts, &p, M0, 1e-3);
        assert!(parts.iter().all(|q| q.w == 0.0 || q.w >= p.min_weight));
        let dead = parts.iter().filter(|q| q.w <= 0.0).count();
        died += dead - dead_before;
        dead_before = dead;
        worst = worst.max((total(&parts, &m) / m_start - 1.0).abs());
    }
    eprintln!("particles CPU: {died} died in 100 steps, worst drift {worst:.1e}");
    assert!(died > 0, "the run must reach w_min");
    assert!(worst < 1e-12, "{worst}");
}

fn storage(ctx: &GpuContext, label: &str, bytes: &[u8]) -> wgpu::Buffer {
    let mut padded = bytes.to_vec();
    padded.resize(bytes.len().max(16), 0);
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: &padded,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        })
}

#[test]
fn gpu_matches_the_reference_and_conserves_mass() {
    let ctx = GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)");
    let p = params();
    let dt = 1e-3;
    let sc = scene(11, 400);
    let n = sc.x.len();
    let air = AirBuffers::new(&ctx, &sc.grid, &AirParams::default(), &[], &sc.air.to_f32());
    air.write_dt(&ctx, dt as f32);
    let fields: Vec<[f32; 4]> = sc.area_raw.iter().map(|&a| [1000.0, 0.0, 0.0, a]).collect();
    let cells = storage(&ctx, "cells", bytemuck::cast_slice(&sc.cells));
    let position = storage(&ctx, "position", bytemuck::cast_slice(&sc.x));
    let velocity = storage(&ctx, "velocity", bytemuck::cast_slice(&sc.v));
    let fields = storage(&ctx, "fields", bytemuck::cast_slice(&fields));
    let temperature = storage(&ctx, "temperature", bytemuck::cast_slice(&sc.t));
    let live = storage(&ctx, "live", bytemuck::cast_slice(&[n as u32, 0, 0, 0]));
    let residual = storage(&ctx, "residual", &vec![0u8; sc.grid.cell_count() * 4]);
    let sources = EvapSources {
        cells: &cells,
        position: &position,
        velocity: &velocity,
        fields: &fields,
        temperature: &temperature,
        live: &live,
        grid_origin: Vec3::ZERO,
        h: H as f32,
        grid_dims: sc.sph_dims,
        capacity: n as u32,
        particle_mass: M0,
        area_scale: AREA_SCALE,
    };
    let evap = ParticleEvaporation::new(&ctx, &air, &sources, &residual, &p).unwrap();
    let read = |b: &wgpu::Buffer| -> Vec<f32> {
        bytemuck::pod_collect_to_vec(&read_buffer(&ctx, b, b.size()).unwrap())
    };
    let gpu_total = || {
        let x: Vec<[f32; 4]> =
            bytemuck::pod_collect_to_vec(&read_buffer(&ctx, &position, (n * 16) as u64).unwrap());
        let rho = read(&air.vapour);
        let res = read(&residual);
        let v = sc.grid.cell_volume();
        let cells: f64 = (0..sc.grid.cell_count())
            .map(|c| (rho[c] as f64 + res[c] as f64) * v)
            .sum();
        let parts: f64 = x.iter().map(|q| q[3] as f64 * M0).sum();
        (x, parts + cells)
    };
    let step = || {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut c = enc.begin_compute_pass(&Default::default());
            evap.encode(&air, &mut c);
        }
        ctx.queue.submit([enc.finish()]);
    };
    let (_, t0) = gpu_total();
    // One step against the f64 twin.
    let mut parts = sc.particles();
    let mut m = sc.vapour_mass();
    let mut ea = ExchangeAir {
        grid: &sc.grid,
        vapour_mass: &mut m,
        temperature: &sc.air.temperature,
        velocity: &sc.air.velocity,
    };
    // Only air cells take vapour (the grid's uniform fields: every cell is air, but the GPU
    // reads the kinds, so the twin does too).
    let air_cells: Vec<bool> = sc.air.kind.iter().map(|k| k.is_air()).collect();
    let e_cpu = evaporate_particles_into(&mut ea, &mut parts, &p, M0, dt, Some(&air_cells));
    step();
    let e_gpu = read(&evap.evaporated);
    let (x, _) = gpu_total();
    let mut worst = 0.0f64;
    for i in 0..n {
        // The GPU gives the cells what the particle lost after w rounded to f32, (w_old −
        // w_new) m0: within one ulp of w (2⁻²³ at w ≤ 1) times m0 of the exact Ê.
        let tol = 1e-4 * e_cpu[i] + 2f64.powi(-23) * M0 + 1e-20;
        assert!(
            (e_gpu[i] as f64 - e_cpu[i]).abs() <= tol,
            "particle {i}: Ê GPU {} CPU {}",
            e_gpu[i],
            e_cpu[i]
        );
        if e_cpu[i] > 0.0 {
            worst = worst.max((e_gpu[i] as f64 / e_cpu[i] - 1.0).abs());
        }
        assert_eq!(
            x[i][3] == 0.0,
            parts[i].w == 0.0,
            "particle {i}: dead on one side only"
        );
        assert!((x[i][3] as f64 - parts[i].w).abs() < 1e-6, "particle {i} w");
    }
    let rho = read(&air.vapour);
    let res = read(&residual);
    let v = sc.grid.cell_volume();
    for c in 0..sc.grid.cell_count() {
        let got = (rho[c] as f64 + res[c] as f64) * v;
        let gain = m[c] - sc.vapour_mass()[c];
        assert!(
            (got - m[c]).abs() <= 1e-4 * gain + 2.0 * m[c] * 2f64.powi(-24),
            "cell {c}"
        );
    }
    // 49 more steps: conservation.
    let mut drift = 0.0f64;
    for _ in 0..49 {
        step();
        let (_, t) = gpu_total();
        drift = drift.max((t / t0 - 1.0).abs());
    }
    let dead = gpu_total().0.iter().filter(|q| q[3] <= 0.0).count();
    eprintln!("particles GPU: Ê worst rel vs f64 {worst:.1e}; drift over 50 steps {drift:.2e}; {dead} dead of {n}");
    assert!(drift < 1e-6, "{drift}");
}

/// E6 (design note §3.4) with the f64 reference: a drop (one particle whose air-exposed area
/// is its sphere's, 4πR², R from its mass) in dry still air at fixed T. The model gives
/// dR/dt = −k Δp/ρ (an "r-law"): M^{1/3} linear in t with slope −(4πρ/3)^{1/3} k Δp/ρ,
/// k = a·exaggeration. The air is kept dry (its vapour removed every step, an open domain).
#[test]
fn e6_a_drop_in_dry_air_follows_the_r_law() {
    let p = params();
    let rho_w: f64 = 1000.0;
    let t = 60.0;
    let r0: f64 = 5e-3;
    let m0 = 4.0 / 3.0 * std::f64::consts::PI * r0.powi(3) * rho_w;
    let grid = AirGrid::new(
        DVec3::ZERO,
        DVec3::splat(0.08),
        H,
        2,
        [FaceBoundary::Closed; 6],
    );
    let air = AirFields::uniform(&grid, t, 0.0);
    let mut drop = [EvapParticle {
        x: DVec3::splat(0.04),
        v: DVec3::ZERO,
        w: 1.0,
        t,
        area: 0.0,
    }];
    let dt = 1e-3;
    let (mut ts, mut ys) = (Vec::new(), Vec::new());
    for step in 0..5000 {
        let m = drop[0].w * m0;
        let r = (3.0 * m / (4.0 * std::f64::consts::PI * rho_w)).cbrt();
        drop[0].area = 4.0 * std::f64::consts::PI * r * r;
        if step % 100 == 0 {
            ts.push(step as f64 * dt);
            ys.push(m.cbrt());
        }
        let mut vapour = vec![0.0; grid.cell_count()];
        let mut ea = ExchangeAir {
            grid: &grid,
            vapour_mass: &mut vapour,
            temperature: &air.temperature,
            velocity: &air.velocity,
        };
        evaporate_particles(&mut ea, &mut drop, &p, m0, dt);
    }
    // Least squares y = c + s t.
    let n = ts.len() as f64;
    let (mt, my) = (ts.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = ts.iter().zip(&ys).map(|(t, y)| (t - mt) * (y - my)).sum();
    let sxx: f64 = ts.iter().map(|t| (t - mt).powi(2)).sum();
    let syy: f64 = ys.iter().map(|y| (y - my).powi(2)).sum();
    let slope = sxy / sxx;
    let r2 = sxy * sxy / (sxx * syy);
    let want =
        -(4.0 * std::f64::consts::PI * rho_w / 3.0).cbrt() * p.a_eff() * saturation_pressure(t)
            / rho_w;
    eprintln!("E6: slope {slope:.4e} (analytic {want:.4e}), R² {r2:.6}");
    assert!(r2 > 0.99, "{r2}");
    assert!((slope / want - 1.0).abs() < 0.1, "{slope} for {want}");
}
