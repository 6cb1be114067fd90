//! E3, the dew-point onset (design note §3.4): still air at 20 °C over a mirror of texels held
//! at 4 °C, no air–mirror heat exchange (Alg. 4.2 alone: the air's temperature and the texels'
//! stay fixed). Condensation starts where the air's vapour pressure passes the mirror's
//! saturation pressure, RH* = p_sat(4 °C) / p_sat(20 °C) = 0.3485: after 1 s the condensed
//! mass is zero at RH 0.30 and positive at RH 0.40, and a bisection on RH to 0.1 % RH finds
//! the onset within ±0.5 % RH of it. On the GPU (`TexelExchange` on a tiny closed AirGrid) and
//! on the f64 reference (`exchange_step`).

use glam::{DVec3, UVec3};
use sphlux::air::gpu::AirBuffers;
use sphlux::air::humidity::{saturation_pressure, vapour_density};
use sphlux::air::{AirFields, AirGrid, AirParams, FaceBoundary};
use sphlux::gpu::{read_buffer, GpuContext};
use sphlux::phase::exchange::{exchange_step, texel_stencils, ExchangeAir, Texel};
use sphlux::phase::gpu::texels::{TexelExchange, TexelSources};
use sphlux::phase::PhaseParams;
use wgpu::util::DeviceExt;

/// The air's temperature [°C].
const T_AIR: f64 = 20.0;
/// The mirror's temperature [°C].
const T_MIRROR: f64 = 4.0;
/// Time step [s] and steps: 1 s.
const DT: f64 = 0.01;
const STEPS: usize = 100;
/// The bisection's resolution [RH].
const RESOLUTION: f64 = 0.001;
/// The tolerance of the onset [RH] (§3.4 E3: ±0.5 % RH).
const TOLERANCE: f64 = 0.005;

/// A closed box of 2³ cells of Δx = 2 cm.
fn grid() -> AirGrid {
    let g = AirGrid::new(
        DVec3::ZERO,
        DVec3::splat(0.04),
        0.01,
        2,
        [FaceBoundary::Closed; 6],
    );
    assert_eq!(g.dims, UVec3::splat(2));
    g
}

/// a, b × 10²: 0.1 % RH above the onset one texel condenses ~6·10⁻¹² kg per step, 10⁻⁴ of its
/// cell's vapour, far above the cell's f32 resolution (6·10⁻⁸ of it); a cell relaxes to the
/// mirror's saturation with τ = V / (R_w T_K A a) = 0.22 s ≫ dτ (explicit Euler does not
/// overshoot; at 10⁴ τ < dτ and it does).
fn params() -> PhaseParams {
    PhaseParams {
        exaggeration: 1e2,
        ..Default::default()
    }
}

/// The mirror: 4 dry texels of 1 cm² on a plane 5 mm above the floor, at 4 °C, room for 1 mg.
fn mirror() -> Vec<Texel> {
    (0..4)
        .map(|k| Texel {
            x: DVec3::new(
                0.01 + 0.02 * (k % 2) as f64,
                0.01 + 0.02 * (k / 2) as f64,
                0.005,
            ),
            area: 1e-4,
            max_mass: 1e-6,
            mass: 0.0,
            t: T_MIRROR,
            wetted: false,
        })
        .collect()
}

/// The onset RH* = p_sat(4 °C) / p_sat(20 °C) of Eq. 4.5.
fn onset() -> f64 {
    saturation_pressure(T_MIRROR) / saturation_pressure(T_AIR)
}

/// Bisection on RH in [0.30, 0.40] for the onset of condensation (`condensed(rh)`: the mass
/// on the mirror after 1 s, kg); asserts zero at 0.30 and positive at 0.40. Returns RH*.
fn bisect(what: &str, condensed: &mut dyn FnMut(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (0.30, 0.40);
    let dry = condensed(lo);
    let wet = condensed(hi);
    eprintln!("E3 {what}: condensed after 1 s at RH 0.30: {dry:e} kg, at RH 0.40: {wet:e} kg");
    assert_eq!(dry, 0.0, "{what}: condensation at RH 0.30");
    assert!(wet > 0.0, "{what}: no condensation at RH 0.40");
    let mut evaluations = 2;
    while hi - lo > RESOLUTION {
        let mid = 0.5 * (lo + hi);
        if condensed(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        evaluations += 1;
    }
    let rh = 0.5 * (lo + hi);
    eprintln!(
        "E3 {what}: onset RH* = {rh:.5} (bracket [{lo:.5}, {hi:.5}], {evaluations} runs of 1 s), \
         p_sat(4)/p_sat(20) = {:.5}, error {:+.5}",
        onset(),
        rh - onset()
    );
    // The model's onset is exact: the last bracket holds it.
    assert!(lo <= onset() && onset() <= hi, "{what}: [{lo}, {hi}]");
    rh
}

#[test]
fn e3_the_onset_is_the_mirrors_dew_point_f64() {
    assert!((onset() - 0.3485).abs() < 5e-5, "{}", onset());
    let g = grid();
    let p = params();
    let base = mirror();
    let stencils = texel_stencils(&g, &base.iter().map(|t| t.x).collect::<Vec<_>>());
    let mut condensed = |rh: f64| {
        let air = AirFields::uniform(&g, T_AIR, vapour_density(rh, T_AIR));
        let mut m: Vec<f64> = air.vapour.iter().map(|r| r * g.cell_volume()).collect();
        let mut texels = base.clone();
        for _ in 0..STEPS {
            let mut ea = ExchangeAir {
                grid: &g,
                vapour_mass: &mut m,
                temperature: &air.temperature,
                velocity: &air.velocity,
            };
            exchange_step(&mut ea, &mut texels, &stencils, &p, DT);
        }
        texels.iter().map(|t| t.mass).sum::<f64>()
    };
    let rh = bisect("f64", &mut condensed);
    assert!((rh - onset()).abs() <= TOLERANCE, "f64: RH* = {rh}");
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

fn read_f32(ctx: &GpuContext, b: &wgpu::Buffer, n: usize) -> Vec<f32> {
    let v: Vec<f32> = bytemuck::pod_collect_to_vec(&read_buffer(ctx, b, b.size()).unwrap());
    v[..n].to_vec()
}

#[test]
fn e3_the_onset_is_the_mirrors_dew_point_gpu() {
    let ctx = GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)");
    let g = grid();
    let p = params();
    let texels = mirror();
    let n_cells = g.cell_count();
    // The air's buffers at 20 °C (never stepped: T_c stays 20 °C), the mirror's at 4 °C (no
    // heat pass writes them).
    let air = AirBuffers::new(
        &ctx,
        &g,
        &AirParams::default(),
        &[],
        &AirFields::uniform(&g, T_AIR, 0.0).to_f32(),
    );
    air.write_dt(&ctx, DT as f32);
    let pos: Vec<[f32; 4]> = texels
        .iter()
        .map(|t| [t.x.x as f32, t.x.y as f32, t.x.z as f32, t.area as f32])
        .collect();
    let of = |f: &dyn Fn(&Texel) -> f32| texels.iter().map(f).collect::<Vec<f32>>();
    let position = storage(&ctx, "texel position", bytemuck::cast_slice(&pos));
    let max_mass = storage(
        &ctx,
        "texel max",
        bytemuck::cast_slice(&of(&|t| t.max_mass as f32)),
    );
    let temperature = storage(&ctx, "texel T", bytemuck::cast_slice(&of(&|t| t.t as f32)));
    let wetted = storage(&ctx, "texel wetted", &vec![0u8; 4 * texels.len()]);
    let mass = storage(&ctx, "texel mass", &vec![0u8; 4 * texels.len()]);
    let positions: Vec<DVec3> = texels.iter().map(|t| t.x).collect();
    let exchange = TexelExchange::new(
        &ctx,
        &air,
        &TexelSources {
            position: &position,
            max_mass: &max_mass,
            temperature: &temperature,
            wetted: &wetted,
            mass: &mass,
            positions: &positions,
            solid: &[],
        },
        &p,
    )
    .unwrap();
    exchange
        .buffers
        .write_params(&ctx, g.cell_volume(), &p, true);
    let mut condensed = |rh: f64| {
        // A fresh start: uniform ρ_c of this RH at 20 °C, dry mirror, no residual.
        let rho = vec![vapour_density(rh, T_AIR) as f32; n_cells];
        ctx.queue
            .write_buffer(&air.vapour, 0, bytemuck::cast_slice(&rho));
        ctx.queue
            .write_buffer(&mass, 0, &vec![0u8; 4 * texels.len()]);
        ctx.queue.write_buffer(
            &exchange.buffers.vapour_residual,
            0,
            &vec![0u8; 4 * n_cells],
        );
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut c = enc.begin_compute_pass(&Default::default());
            for _ in 0..STEPS {
                exchange.encode(&air, &mut c);
            }
        }
        ctx.queue.submit([enc.finish()]);
        let m = read_f32(&ctx, &mass, texels.len());
        assert!(m.iter().all(|&x| (0.0..=1e-6).contains(&x)), "{m:?}");
        // The air's temperature is untouched (no heat exchange).
        let t = read_f32(&ctx, &air.temperature, n_cells);
        assert!(t.iter().all(|&x| x == T_AIR as f32), "{t:?}");
        m.iter().map(|&x| x as f64).sum::<f64>()
    };
    let rh = bisect("GPU", &mut condensed);
    assert!((rh - onset()).abs() <= TOLERANCE, "GPU: RH* = {rh}");
}
