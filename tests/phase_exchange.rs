//! Alg. 4.2, evaporation from and condensation into texels (Sec. 4.4.2; design note §2.7,
//! §3.4 E1, E2, E4): the f64 reference `phase::exchange` against analytic references, and the
//! GPU passes (`phase::gpu::texels`) against it, with the f32 drift of the total water mass.
//!
//! The air: a box of 4³ cells of Δx = 2 cm (closed), texels anywhere in it (the exchange needs
//! only their positions, areas, masses and temperatures; the atlas makes them elsewhere).

use glam::{DVec3, UVec3};
use sphlux::air::gpu::AirBuffers;
use sphlux::air::humidity::{
    saturation_pressure, vapour_density, vapour_density_of_pressure, vapour_pressure, KELVIN, R_W,
};
use sphlux::air::{AirFields, AirGrid, AirParams, Axis, FaceBoundary};
use sphlux::gpu::{read_buffer, GpuContext};
use sphlux::phase::exchange::{
    cell_stencil, cell_texels, exchange_step, texel_stencils, texel_stencils_in_air, CellStencil,
    ExchangeAir, Texel,
};
use sphlux::phase::gpu::texels::{TexelExchange, TexelSources};
use sphlux::phase::PhaseParams;
use wgpu::util::DeviceExt;

/// splitmix64: a reproducible stream of uniforms in [0, 1).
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
    /// Log-uniform in [lo, hi].
    fn log(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.next()).exp()
    }
}

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

fn grid(n: u32) -> AirGrid {
    let g = AirGrid::new(
        DVec3::ZERO,
        DVec3::splat(0.02 * n as f64),
        0.01,
        2,
        [FaceBoundary::Closed; 6],
    );
    assert_eq!(g.dims, UVec3::splat(n));
    g
}

/// The demo-scene model (a, b × 10³, design note A8).
fn params() -> PhaseParams {
    PhaseParams {
        exaggeration: 1e3,
        ..Default::default()
    }
}

/// A random scene: air of random T_c, RH and face velocities; texels of random areas
/// (log-uniform in `area`), masses, temperatures, some wetted, some full, some empty. Every
/// value is an f32 so that the GPU and the CPU twin start from the same numbers.
struct Scene {
    grid: AirGrid,
    air: AirFields<f64>,
    texels: Vec<Texel>,
}

fn f32r(x: f64) -> f64 {
    x as f32 as f64
}

fn random_scene(seed: u64, n_texels: usize, area: (f64, f64), dry_cells: bool) -> Scene {
    let grid = grid(4);
    let mut r = Rng(seed);
    let mut air = AirFields::uniform(&grid, 20.0, 0.0);
    for c in 0..grid.cell_count() {
        let t = f32r(r.range(0.0, 40.0));
        air.temperature[c] = t;
        // Some cells nearly empty, so that the cell factor engages.
        let rh = if dry_cells && r.next() < 0.2 {
            1e-4
        } else {
            r.range(0.0, 1.6)
        };
        air.vapour[c] = f32r(vapour_density(rh, t));
    }
    for a in 0..3 {
        for v in &mut air.velocity[a] {
            *v = f32r(r.range(-0.5, 0.5));
        }
    }
    let top = grid.max_corner();
    let texels = (0..n_texels)
        .map(|_| {
            let a = r.log(area.0, area.1);
            let max_mass = f32r(r.log(1e-11, 1e-8));
            let u = r.next();
            let mass = if u < 0.15 {
                0.0
            } else if u < 0.3 {
                max_mass
            } else {
                f32r(max_mass * r.next())
            };
            Texel {
                x: DVec3::new(
                    f32r(r.range(0.0, top.x)),
                    f32r(r.range(0.0, top.y)),
                    f32r(r.range(0.0, top.z)),
                ),
                area: f32r(a),
                max_mass,
                mass,
                t: f32r(r.range(-5.0, 60.0)),
                wetted: r.next() < 0.1,
            }
        })
        .collect();
    Scene { grid, air, texels }
}

impl Scene {
    fn stencils(&self) -> Vec<CellStencil> {
        let x: Vec<DVec3> = self.texels.iter().map(|t| t.x).collect();
        texel_stencils(&self.grid, &x)
    }
    fn vapour_mass(&self) -> Vec<f64> {
        let v = self.grid.cell_volume();
        self.air.vapour.iter().map(|r| r * v).collect()
    }
}

fn total(texels: &[Texel], vapour_mass: &[f64]) -> f64 {
    texels.iter().map(|t| t.mass).sum::<f64>() + vapour_mass.iter().sum::<f64>()
}

/// The GPU side: the air's buffers, the atlas's texel buffers and the passes.
struct Gpu {
    air: AirBuffers,
    mass: wgpu::Buffer,
    exchange: TexelExchange,
    texels: usize,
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

fn upload(ctx: &GpuContext, sc: &Scene, p: &PhaseParams, dt: f32, compensate: bool) -> Gpu {
    let air = AirBuffers::new(ctx, &sc.grid, &AirParams::default(), &[], &sc.air.to_f32());
    air.write_dt(ctx, dt);
    let pos: Vec<[f32; 4]> = sc
        .texels
        .iter()
        .map(|t| [t.x.x as f32, t.x.y as f32, t.x.z as f32, t.area as f32])
        .collect();
    let f = |g: &dyn Fn(&Texel) -> f32| sc.texels.iter().map(g).collect::<Vec<f32>>();
    let position = storage(ctx, "texel position", bytemuck::cast_slice(&pos));
    let max_mass = storage(
        ctx,
        "texel max",
        bytemuck::cast_slice(&f(&|t| t.max_mass as f32)),
    );
    let temperature = storage(ctx, "texel T", bytemuck::cast_slice(&f(&|t| t.t as f32)));
    let wetted: Vec<u32> = sc.texels.iter().map(|t| t.wetted as u32).collect();
    let wetted = storage(ctx, "texel wetted", bytemuck::cast_slice(&wetted));
    let mass = storage(
        ctx,
        "texel mass",
        bytemuck::cast_slice(&f(&|t| t.mass as f32)),
    );
    let positions: Vec<DVec3> = sc.texels.iter().map(|t| t.x).collect();
    let sources = TexelSources {
        position: &position,
        max_mass: &max_mass,
        temperature: &temperature,
        wetted: &wetted,
        mass: &mass,
        positions: &positions,
        solid: &[],
    };
    let exchange = TexelExchange::new(ctx, &air, &sources, p).unwrap();
    exchange
        .buffers
        .write_params(ctx, sc.grid.cell_volume(), p, compensate);
    Gpu {
        air,
        mass,
        exchange,
        texels: sc.texels.len(),
    }
}

impl Gpu {
    fn run(&self, ctx: &GpuContext, steps: usize) {
        for batch in 0..steps.div_ceil(200) {
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            {
                let mut c = enc.begin_compute_pass(&Default::default());
                for _ in 0..(steps - 200 * batch).min(200) {
                    self.exchange.encode(&self.air, &mut c);
                }
            }
            ctx.queue.submit([enc.finish()]);
        }
    }

    /// (m_t per texel, ρ_c per cell, residual per cell), as f64.
    fn read(&self, ctx: &GpuContext) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let f = |b: &wgpu::Buffer, n: usize| -> Vec<f64> {
            let v: Vec<f32> = bytemuck::pod_collect_to_vec(&read_buffer(ctx, b, b.size()).unwrap());
            v[..n].iter().map(|&x| x as f64).collect()
        };
        let n = self.air.grid.cell_count();
        (
            f(&self.mass, self.texels),
            f(&self.air.vapour, n),
            f(&self.exchange.buffers.vapour_residual, n),
        )
    }

    /// Σ m_t + Σ (ρ_c + residual) V_c [kg], in f64.
    fn total(&self, ctx: &GpuContext) -> f64 {
        let (m, rho, res) = self.read(ctx);
        let v = self.air.grid.cell_volume();
        m.iter().sum::<f64>() + rho.iter().zip(&res).map(|(a, b)| (a + b) * v).sum::<f64>()
    }
}

#[test]
fn stencils_are_trilinear_and_the_cell_list_is_their_transpose() {
    let sc = random_scene(7, 300, (1e-8, 1e-6), false);
    let g = &sc.grid;
    let st = sc.stencils();
    for (t, s) in sc.texels.iter().zip(&st) {
        assert!(s.len >= 1 && s.len <= 8);
        let sum: f64 = s.pairs().map(|(_, w)| w).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        // Inside the cell centres' hull the weights reproduce the position (linear fields).
        let lo = g.origin + 0.5 * g.dx;
        let hi = g.max_corner() - 0.5 * g.dx;
        if t.x.cmpge(DVec3::splat(lo.x)).all() && t.x.cmple(hi).all() {
            assert_eq!(s.len, 8);
            let x: DVec3 = s
                .pairs()
                .map(|(c, w)| {
                    let (i, j, k) = g.cell_coords(c);
                    w * g.cell_centre(i, j, k)
                })
                .sum();
            assert!((x - t.x).length() < 1e-12, "{x} for {}", t.x);
        }
    }
    let list = cell_texels(g.cell_count(), &st);
    assert_eq!(list.start.len(), g.cell_count() + 1);
    let pairs: usize = st.iter().map(|s| s.len).sum();
    assert_eq!(list.texel.len(), pairs);
    for c in 0..g.cell_count() {
        let range = list.start[c] as usize..list.start[c + 1] as usize;
        let ts = &list.texel[range.clone()];
        assert!(ts.windows(2).all(|w| w[0] < w[1]), "ascending texel order");
        for (k, &t) in range.zip(ts) {
            let s = &st[t as usize];
            let w = s.pairs().find(|(cc, _)| *cc == c).unwrap().1;
            assert_eq!(list.weight[k], w as f32);
        }
    }
}

/// E1: one texel in uniform air (T_c = 20 °C everywhere, u = (0.3, 0, 0)): the first step
/// moves A_t a (p_sat(T_t) − p_c) dτ, with a + b‖u‖ when evaporating and b = 0 when
/// condensing. CPU and GPU.
#[test]
fn e1_one_texel_in_uniform_air() {
    let ctx = gpu();
    let p = params();
    let (a, b) = (p.a_eff(), p.b_eff());
    let dt = 1e-3;
    let speed = 0.3;
    for (t_s, rh, want_sign) in [(40.0, 0.5, 1.0), (5.0, 0.9, -1.0)] {
        let g = grid(4);
        let mut air = AirFields::uniform(&g, 20.0, f32r(vapour_density(rh, 20.0)));
        for v in &mut air.velocity[Axis::X.index()] {
            *v = speed;
        }
        let texel = Texel {
            x: DVec3::new(0.031, 0.047, 0.052),
            area: 1e-6,
            max_mass: 1e-6,
            // Small enough that f32's ulp of m_t stays below 1e-6 of the change.
            mass: if want_sign > 0.0 { 1e-9 } else { 0.0 },
            t: t_s,
            wetted: false,
        };
        let p_c = vapour_pressure(air.vapour[0], 20.0);
        let coeff = if want_sign > 0.0 { a + b * speed } else { a };
        // The texel's change: −(rate) dτ (it loses what evaporates).
        let want = -texel.area * coeff * (saturation_pressure(t_s) - p_c) * dt;
        assert_eq!(want.signum(), -want_sign);
        let sc = Scene {
            grid: g,
            air,
            texels: vec![texel],
        };
        let mut texels = sc.texels.clone();
        let mut m = sc.vapour_mass();
        let mut ea = ExchangeAir {
            grid: &sc.grid,
            vapour_mass: &mut m,
            temperature: &sc.air.temperature,
            velocity: &sc.air.velocity,
        };
        exchange_step(&mut ea, &mut texels, &sc.stencils(), &p, dt);
        let got = texels[0].mass - texel.mass;
        assert!((got / want - 1.0).abs() < 1e-5, "CPU: {got} for {want}");
        let gpu = upload(&ctx, &sc, &p, dt as f32, true);
        gpu.run(&ctx, 1);
        let (mass, _, _) = gpu.read(&ctx);
        let got = mass[0] - texel.mass as f32 as f64;
        assert!((got / want - 1.0).abs() < 1e-5, "GPU: {got} for {want}");
        eprintln!(
            "E1 T_t = {t_s} °C, RH {rh}: Δm_t = {want:.6e} kg; CPU rel {:.2e}, GPU rel {:.2e}",
            ((texels[0].mass - texel.mass) / want - 1.0).abs(),
            (got / want - 1.0).abs()
        );
    }
}

/// E2 on the CPU: random inputs, 60 steps each: after every step 0 ≤ m_t ≤ m^max_t, m_c ≥ 0,
/// every factor in [0, 1], and the total conserved to 1e-13 (relative).
#[test]
fn e2_invariants_fuzz_cpu() {
    let p = params();
    let mut limited = [0usize; 3];
    let mut worst = 0.0f64;
    for seed in 0..8 {
        let sc = random_scene(100 + seed, 200, (1e-6, 1e-4), true);
        let mut texels = sc.texels.clone();
        let mut m = sc.vapour_mass();
        let st = sc.stencils();
        let m0 = total(&texels, &m);
        for _ in 0..60 {
            let mut ea = ExchangeAir {
                grid: &sc.grid,
                vapour_mass: &mut m,
                temperature: &sc.air.temperature,
                velocity: &sc.air.velocity,
            };
            let step = exchange_step(&mut ea, &mut texels, &st, &p, 1e-3);
            for (k, f) in [&step.w_eva, &step.w_cond_texel, &step.w_cond_cell]
                .iter()
                .enumerate()
            {
                assert!(f.iter().all(|w| (0.0..=1.0).contains(w)), "factor {k}");
                limited[k] += f.iter().filter(|w| **w < 1.0).count();
            }
            for t in &texels {
                assert!(t.mass >= 0.0, "m_t = {}", t.mass);
                assert!(
                    t.mass <= t.max_mass * (1.0 + 1e-12),
                    "{} > {}",
                    t.mass,
                    t.max_mass
                );
            }
            let scale = m.iter().cloned().fold(0.0, f64::max);
            assert!(m.iter().all(|&x| x >= -1e-12 * scale), "m_c < 0");
            worst = worst.max((total(&texels, &m) / m0 - 1.0).abs());
        }
    }
    eprintln!("E2 CPU: worst relative drift of the total {worst:.2e}; limited (eva, cond_t, cond_c) {limited:?}");
    assert!(worst < 1e-13, "{worst}");
    // The fuzz reaches every bound (else it could not fail).
    assert!(limited.iter().all(|&n| n > 0), "{limited:?}");
}

/// The GPU against the f64 twin on random inputs: one step per texel and cell, then E2's
/// bounds and the conservation over 60 steps on the GPU (at least 1e-6 per step, relative).
#[test]
fn e2_gpu_matches_the_reference_and_keeps_the_invariants() {
    let ctx = gpu();
    let p = params();
    let dt = 1e-3;
    for seed in 0..3 {
        let sc = random_scene(200 + seed, 200, (1e-6, 1e-4), true);
        let st: Vec<CellStencil> = sc.stencils().iter().map(CellStencil::rounded).collect();
        let mut texels = sc.texels.clone();
        let mut m = sc.vapour_mass();
        let mut ea = ExchangeAir {
            grid: &sc.grid,
            vapour_mass: &mut m,
            temperature: &sc.air.temperature,
            velocity: &sc.air.velocity,
        };
        exchange_step(&mut ea, &mut texels, &st, &p, dt);
        let gpu = upload(&ctx, &sc, &p, dt as f32, true);
        let t0 = gpu.total(&ctx);
        gpu.run(&ctx, 1);
        let (mass, rho, res) = gpu.read(&ctx);
        let v = sc.grid.cell_volume();
        let mut worst = [0.0f64; 2];
        let p_max = sc
            .air
            .vapour
            .iter()
            .zip(&sc.air.temperature)
            .map(|(&r, &t)| vapour_pressure(r, t))
            .fold(0.0, f64::max);
        for (t, (got, cpu)) in mass.iter().zip(&texels).enumerate() {
            let before = sc.texels[t].mass;
            let change = (cpu.mass - before).abs();
            let err = (got - cpu.mass).abs();
            // f32 evaluates p_sat − p_c from two numbers each good to ~1e-7: near saturation
            // the rate's error is ~1e-7 of A (a + b‖u‖)(p_sat + p_c) dτ, not of the rate; plus
            // ulps of m_t.
            let x = &sc.texels[t];
            let scale = x.area * (p.a_eff() + p.b_eff()) * (saturation_pressure(x.t) + p_max) * dt;
            let tol =
                1e-5 * change + 1e-6 * scale + 2.0 * cpu.max_mass.max(before) * 2f64.powi(-24);
            assert!(
                err <= tol,
                "texel {t}: GPU {got} CPU {} (was {before})",
                cpu.mass
            );
            if change > 0.0 {
                worst[0] = worst[0].max(err / change);
            }
        }
        for c in 0..sc.grid.cell_count() {
            let got = (rho[c] + res[c]) * v;
            let before = sc.vapour_mass()[c];
            let change = (m[c] - before).abs();
            let err = (got - m[c]).abs();
            let tol = 1e-4 * change + 2.0 * before * 2f64.powi(-24);
            assert!(
                err <= tol,
                "cell {c}: GPU {got} CPU {} (was {before})",
                m[c]
            );
            if change > 0.0 {
                worst[1] = worst[1].max(err / change);
            }
        }
        eprintln!(
            "E2 GPU vs CPU one step, seed {seed}: worst error / change (texels, cells) {worst:?}"
        );
        // 60 more steps: bounds after each, conservation.
        for step in 0..60 {
            gpu.run(&ctx, 1);
            let (mass, rho, res) = gpu.read(&ctx);
            for (t, x) in mass.iter().enumerate() {
                assert!(
                    *x >= 0.0 && *x <= sc.texels[t].max_mass.max(sc.texels[t].mass),
                    "step {step} texel {t}: {x}"
                );
            }
            assert!(rho.iter().all(|&r| r >= 0.0), "step {step}: ρ_c < 0");
            let total: f64 = mass.iter().sum::<f64>()
                + rho.iter().zip(&res).map(|(a, b)| (a + b) * v).sum::<f64>();
            let drift = (total / t0 - 1.0).abs();
            assert!(
                drift < 1e-6 * (step + 2) as f64,
                "step {step}: drift {drift:e}"
            );
        }
    }
}

/// E4: a closed well-mixed box (one cell) with texels at the air's temperature:
/// dp_c/dt = (R_w T_K / V) A a (p_sat − p_c), p_c(t) = p_sat + (p_c0 − p_sat) e^{−t/τ},
/// τ = V / (R_w T_K A a); from dry air (evaporation) and from supersaturated air
/// (condensation): within 2 % at τ and 2τ, RH = 1 ± 0.005 at the end. CPU reference.
#[test]
fn e4_closed_box_relaxes_to_saturation() {
    let p = params();
    let g = grid(1);
    let t_air = 20.0;
    let tk = t_air + KELVIN;
    let v = g.cell_volume();
    let n = 16;
    let tau = 1.0;
    let area = v / (R_W * tk * p.a_eff() * tau) / n as f64;
    let p_sat = saturation_pressure(t_air);
    let mut r = Rng(5);
    for rh0 in [0.0, 1.5] {
        let texels: Vec<Texel> = (0..n)
            .map(|_| Texel {
                x: DVec3::new(r.range(0.0, 0.02), r.range(0.0, 0.02), r.range(0.0, 0.02)),
                area,
                max_mass: 1e-5,
                mass: 1e-7,
                t: t_air,
                wetted: false,
            })
            .collect();
        let air = AirFields::uniform(&g, t_air, vapour_density(rh0, t_air));
        let st = texel_stencils(&g, &texels.iter().map(|t| t.x).collect::<Vec<_>>());
        let mut texels = texels;
        let mut m = vec![air.vapour[0] * v];
        let m_start = total(&texels, &m);
        let steps_per_tau = 1000;
        let dt = tau / steps_per_tau as f64;
        let p_c0 = rh0 * p_sat;
        for step in 1..=10 * steps_per_tau {
            let mut ea = ExchangeAir {
                grid: &g,
                vapour_mass: &mut m,
                temperature: &air.temperature,
                velocity: &air.velocity,
            };
            exchange_step(&mut ea, &mut texels, &st, &p, dt);
            if step == steps_per_tau || step == 2 * steps_per_tau {
                let t = step as f64 * dt;
                let want = p_sat + (p_c0 - p_sat) * (-t / tau).exp();
                let got = vapour_pressure(m[0] / v, t_air);
                eprintln!("E4 RH0 {rh0}: p_c({t} s) = {got:.2} Pa, analytic {want:.2}");
                assert!((got / want - 1.0).abs() < 0.02, "t = {t}: {got} for {want}");
            }
        }
        let rh = vapour_pressure(m[0] / v, t_air) / p_sat;
        assert!((rh - 1.0).abs() < 0.005, "final RH {rh}");
        assert!((total(&texels, &m) / m_start - 1.0).abs() < 1e-13);
        assert!(vapour_density_of_pressure(p_sat, t_air) > 0.0);
    }
}

/// The precision hazard (design note §2.7): per-step transfers of 1e-7…1e-4 of a cell's vapour
/// over 1000 steps. The drift of Σ m_t + Σ m_c on the GPU, with and without the per-cell
/// residual, against the f64 reference's (which conserves to rounding). Design target ≤ 1e-5.
/// A scene of the hazard itself: every texel warmer than the air and evaporating slowly, so
/// that each cell gains 1e-7…1e-6 of its vapour per step, always in the same direction (at
/// physical a these are texels of 0.4–1 cm²; here a × 10³ with areas 10³ smaller).
fn slow_scene(seed: u64) -> Scene {
    let mut sc = random_scene(seed, 64, (4e-11, 1e-10), false);
    let mut r = Rng(seed + 1);
    for c in 0..sc.grid.cell_count() {
        sc.air.temperature[c] = 20.0;
        sc.air.vapour[c] = f32r(vapour_density(r.range(0.3, 0.6), 20.0));
    }
    for t in &mut sc.texels {
        t.t = f32r(r.range(40.0, 60.0));
        t.max_mass = 1e-9;
        t.mass = f32r(r.range(5e-10, 1e-9));
    }
    sc
}

/// The precision hazard (design note §2.7): per-step transfers near f32's resolution of a
/// cell's vapour over 1000 steps. The drift of Σ m_t + Σ m_c on the GPU, with and without the
/// per-cell residual, against the f64 reference's (which conserves to rounding), on the fuzz
/// scene (transfers 1e-7…1e-2 of m_c, both directions) and on the slow one-way scene
/// (1e-7…1e-6). Design target ≤ 1e-5 per 1000 steps.
#[test]
fn gpu_drift_over_1000_steps() {
    let ctx = gpu();
    let p = params();
    let dt = 1e-3;
    for (name, sc) in [
        ("mixed", random_scene(31, 256, (1e-8, 1e-6), false)),
        ("slow", slow_scene(41)),
    ] {
        let st = sc.stencils();
        let mut texels = sc.texels.clone();
        let mut m = sc.vapour_mass();
        // The per-step transfer per cell, as a fraction of its vapour (first step).
        let m_first = m.clone();
        let mut fractions = Vec::new();
        for step in 0..1000 {
            let mut ea = ExchangeAir {
                grid: &sc.grid,
                vapour_mass: &mut m,
                temperature: &sc.air.temperature,
                velocity: &sc.air.velocity,
            };
            exchange_step(&mut ea, &mut texels, &st, &p, dt);
            if step == 0 {
                fractions = m
                    .iter()
                    .zip(&m_first)
                    .map(|(a, b)| ((a - b) / b).abs())
                    .filter(|f| *f > 0.0)
                    .collect();
            }
        }
        let lo = fractions.iter().cloned().fold(f64::MAX, f64::min);
        let hi = fractions.iter().cloned().fold(0.0, f64::max);
        let cpu0 = total(&sc.texels, &sc.vapour_mass());
        let cpu_drift = (total(&texels, &m) / cpu0 - 1.0).abs();
        // The water that changed phase in the f64 run (Σ |Δm_t|): the lost mass against it.
        let moved: f64 = texels
            .iter()
            .zip(&sc.texels)
            .map(|(a, b)| (a.mass - b.mass).abs())
            .sum();
        let mut drift = [0.0; 2];
        let mut lost = [0.0; 2];
        let mut follow = [0.0; 2];
        let v = sc.grid.cell_volume();
        for (k, compensate) in [false, true].into_iter().enumerate() {
            let gpu = upload(&ctx, &sc, &p, dt as f32, compensate);
            let t0 = gpu.total(&ctx);
            gpu.run(&ctx, 1000);
            let t1 = gpu.total(&ctx);
            drift[k] = (t1 / t0 - 1.0).abs();
            lost[k] = (t1 - t0).abs() / moved;
            // How closely the GPU's cells follow the f64 ones: error / change per cell.
            let (_, rho, res) = gpu.read(&ctx);
            follow[k] = (0..m.len())
                .map(|c| {
                    let change = (m[c] - sc.vapour_mass()[c]).abs().max(1e-30);
                    ((rho[c] + res[c]) * v - m[c]).abs() / change
                })
                .fold(0.0, f64::max);
        }
        eprintln!(
            "drift over 1000 steps ({name}): cell transfers {lo:.1e}…{hi:.1e} of m_c per step; \
             f64 {cpu_drift:.1e}; GPU plain {:.2e} ({:.1e} of the water moved; cells vs f64 \
             {:.1e} of their change), with the residual {:.2e} ({:.1e}; {:.1e})",
            drift[0], lost[0], follow[0], drift[1], lost[1], follow[1]
        );
        assert!(cpu_drift < 1e-13);
        assert!(drift[1] <= 1e-5, "{name}: {drift:?}");
        // The residual works: the cells follow the f64 ones (measured 5.1e-6 and 5.6e-7 of
        // their change; plain 2.3e-2 and 1.0). A compiler that folds the error term to 0
        // (Mesa's NIR did, for inexact float ops) makes the two runs alike.
        assert!(follow[1] < 1e-4, "{name}: cells vs f64 {follow:?}");
        assert!(drift[1] < 0.1 * drift[0], "{name}: {drift:?}");
    }
}

/// Two runs bit-identical (gathers only).
#[test]
fn gpu_runs_are_deterministic() {
    let ctx = gpu();
    let p = params();
    let sc = random_scene(77, 200, (1e-6, 1e-4), true);
    let runs: Vec<_> = (0..2)
        .map(|_| {
            let g = upload(&ctx, &sc, &p, 1e-3, true);
            g.run(&ctx, 20);
            g.read(&ctx)
        })
        .collect();
    assert_eq!(runs[0], runs[1]);
}

/// A texel on the face of a solid cell exchanges with the air cells of its stencil only (a solid
/// cell's vapour is not transported), renormalised; with every corner solid it keeps them all.
#[test]
fn texel_stencils_leave_out_solid_cells() {
    let g = grid(4);
    // x between the centres of cells i = 1 (0.03, weight 3/4) and i = 2 (0.05, weight 1/4);
    // y and z on a centre.
    let x = [DVec3::new(0.035, 0.03, 0.03)];
    let (solid_cell, air_cell) = (g.cell_index(1, 1, 1), g.cell_index(2, 1, 1));
    let full = texel_stencils(&g, &x)[0];
    let pairs: Vec<_> = full.pairs().collect();
    assert_eq!(pairs.len(), 2, "{pairs:?}");
    let weight = |c| pairs.iter().find(|p| p.0 == c).map_or(0.0, |p| p.1);
    assert!((weight(solid_cell) - 0.75).abs() < 1e-12, "{pairs:?}");
    assert!((weight(air_cell) - 0.25).abs() < 1e-12, "{pairs:?}");

    let mut solid = vec![false; g.cell_count()];
    solid[solid_cell] = true;
    let in_air = texel_stencils_in_air(&g, &solid, &x)[0];
    assert_eq!(in_air.pairs().collect::<Vec<_>>(), vec![(air_cell, 1.0)]);
    // No solid cells: the plain stencil; every corner solid: the plain stencil too.
    assert_eq!(texel_stencils_in_air(&g, &[], &x)[0], full);
    solid[air_cell] = true;
    assert_eq!(texel_stencils_in_air(&g, &solid, &x)[0], full);
}

#[test]
fn a_texel_outside_the_grid_does_not_exchange() {
    let g = grid(2);
    assert_eq!(cell_stencil(&g, DVec3::splat(-1.0)).len, 0);
    assert_eq!(cell_stencil(&g, DVec3::splat(0.001)).len, 1);
}
