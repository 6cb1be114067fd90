//! Particle condensation, films → particles (Sec. 4.4.3, design note §2.9, P4): the GPU
//! passes (`phase_emit_*`) against the f64 reference `sphlux::phase::emit`, on a small tank
//! of liquid with seeds inside it (blocked: liquid near) and above it, random footprint
//! masses around the threshold and a random wetting history; the emitted mass taken exactly
//! from the texels; the capacity respected without losing water.

use glam::{DVec3, Vec4};
use sphlux::gpu::{read_buffers, GpuContext};
use sphlux::phase::emit::{emit, EmitParams, Footprints, TexelState};
use sphlux::phase::gpu::emit::{EmitPass, EmitTexels};
use sphlux::settings::parse_settings;
use sphlux::sim::gpu::append::{AppendPass, AppendRequest};
use sphlux::sim::gpu::GpuSolver;
use sphlux::sim::gpu_types::StepState;
use sphlux::sim::setup::SolverSetup;
use wgpu::util::DeviceExt;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

fn scene() -> SolverSetup {
    let text = r#"
[simulation]
particle_spacing = 0.02
time_step = { max = 0.004 }

[[fluids]]
shape = { kind = "box", min = [0.02, 0.0, 0.02], max = [0.12, 0.06, 0.12] }

[[boundaries]]
kind = "container"
min = [0.0, 0.0, 0.0]
max = [0.2, 0.3, 0.2]
open_top = true
"#;
    let settings = parse_settings(text, "phase_emit.toml", "phase_emit").unwrap();
    SolverSetup::from_settings(&settings)
}

/// SplitMix64 in [0, 1).
fn rng(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

const TEXELS_PER_SEED: u32 = 6;

struct Case {
    footprints: Footprints,
    seed_of: Vec<u32>,
    mass: Vec<f32>,
    temperature: Vec<f32>,
    contact: Vec<f32>,
}

/// `seeds` seeds: every fourth inside the liquid block (blocked), the rest above it; masses
/// from 0 to 2 m0 per footprint, some texels touched recently.
fn case(seeds: u32, m0: f64, now: f32, state: &mut u64) -> Case {
    let positions: Vec<DVec3> = (0..seeds)
        .map(|s| {
            let x = 0.03 + 0.01 * (s % 8) as f64;
            let z = 0.03 + 0.01 * (s / 8 % 8) as f64;
            let y = if s % 4 == 0 { 0.03 } else { 0.2 };
            DVec3::new(x, y, z)
        })
        .collect();
    // Texels in footprint order, with one texel of no seed between footprints.
    let mut seed_of = Vec::new();
    for s in 0..seeds {
        seed_of.extend(std::iter::repeat_n(s, TEXELS_PER_SEED as usize));
        seed_of.push(u32::MAX);
    }
    let n = seed_of.len();
    let mass = (0..n)
        .map(|_| (rng(state) * 2.0 * m0 / TEXELS_PER_SEED as f64) as f32)
        .collect();
    let temperature = (0..n).map(|_| (2.0 + 20.0 * rng(state)) as f32).collect();
    let contact = (0..n)
        .map(|_| if rng(state) < 0.03 { now - 0.1 } else { -1e30 })
        .collect();
    Case {
        footprints: Footprints::from_texel_seeds(positions, &seed_of),
        seed_of,
        mass,
        temperature,
        contact,
    }
}

struct Run {
    mass: Vec<f32>,
    appended: Vec<AppendRequest>,
    live_before: u32,
    live_after: u32,
    dropped: u32,
    sorted: Vec<DVec3>,
    now: f64,
}

/// Emission and append recorded on their own after the solver's last batch, as if inside a
/// step that ran (`stepping` = 1) or was skipped (0).
fn run_gpu(
    ctx: &GpuContext,
    solver: &mut GpuSolver,
    c: &Case,
    p: &EmitParams,
    stepping: u32,
) -> Run {
    let device = &ctx.device;
    let buffer = |label: &str, data: &[f32]| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(data),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        })
    };
    let mass = buffer("texel mass", &c.mass);
    let temperature = buffer("texel temperature", &c.temperature);
    let contact = buffer("texel contact", &c.contact);
    let append = AppendPass::new(ctx, solver, 256).unwrap();
    let live_before = solver.read_live_count(ctx).unwrap();
    let sources = solver.coupling_sources();
    ctx.queue.write_buffer(
        sources.state,
        std::mem::offset_of!(StepState, stepping) as u64,
        bytemuck::bytes_of(&stepping),
    );
    let pass = EmitPass::new(
        ctx,
        &sources,
        &append,
        &c.footprints,
        &EmitTexels {
            mass: &mass,
            temperature: &temperature,
            last_contact: &contact,
            seed_of: &c.seed_of,
        },
        p,
        0,
    )
    .unwrap();
    let sorted_bytes = read_buffers(ctx, &[(sources.sorted_position, live_before as u64 * 16)])
        .unwrap()
        .remove(0);
    let sorted: Vec<DVec3> = bytemuck::cast_slice::<u8, Vec4>(&sorted_bytes)
        .iter()
        .map(|v| v.truncate().as_dvec3())
        .collect();
    let mut encoder = device.create_command_encoder(&Default::default());
    pass.encode(&mut encoder);
    append.encode(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
    let n = c.mass.len() as u64;
    let out = read_buffers(ctx, &[(&mass, n * 4)]).unwrap();
    let live_after = solver.read_live_count(ctx).unwrap();
    let counters = append.read_counters(ctx).unwrap();
    let a = &solver.particles;
    let added = (live_after - live_before) as u64;
    let mut appended = Vec::new();
    if added > 0 {
        let bytes = read_buffers(
            ctx,
            &[
                (&a.position, (live_before as u64 + added) * 16),
                (&a.velocity, (live_before as u64 + added) * 16),
                (&a.temperature, (live_before as u64 + added) * 4),
            ],
        )
        .unwrap();
        let pos: &[Vec4] = bytemuck::cast_slice(&bytes[0]);
        let vel: &[Vec4] = bytemuck::cast_slice(&bytes[1]);
        let temp: &[f32] = bytemuck::cast_slice(&bytes[2]);
        for i in live_before as usize..(live_before as u64 + added) as usize {
            appended.push(AppendRequest {
                position: pos[i].to_array(),
                velocity: vel[i].truncate().to_array(),
                material: vel[i].w.to_bits(),
                temperature: temp[i],
                ..Default::default()
            });
        }
    }
    Run {
        mass: bytemuck::cast_slice(&out[0]).to_vec(),
        appended,
        live_before,
        live_after,
        dropped: counters.dropped_total,
        sorted,
        now: solver.last_state().time as f64,
    }
}

fn params(setup: &SolverSetup) -> EmitParams {
    let s = setup.params.spacing;
    EmitParams {
        particle_mass: setup.params.rest_volume() * 1000.0,
        emit_weight: 0.25,
        wetting_time: 0.5,
        contact_radius: s,
    }
}

#[test]
fn the_gpu_emits_what_the_reference_emits_and_takes_exactly_that_mass() {
    let ctx = gpu();
    let setup = scene();
    let n = setup.fluid.len();
    let mut solver = GpuSolver::with_capacity(&ctx, &setup, n + 200).unwrap();
    solver.advance_to(&ctx, 0.01).unwrap();
    let p = params(&setup);
    let now = solver.last_state().time;
    let mut state = 11;
    let c = case(120, p.particle_mass, now, &mut state);
    let run = run_gpu(&ctx, &mut solver, &c, &p, 1);
    assert_eq!(run.live_before as usize, n);

    let mut reference_mass: Vec<f64> = c.mass.iter().map(|&m| m as f64).collect();
    let temperature: Vec<f64> = c.temperature.iter().map(|&t| t as f64).collect();
    let contact: Vec<f64> = c.contact.iter().map(|&t| t as f64).collect();
    let emitted = emit(
        &c.footprints,
        TexelState {
            mass: &mut reference_mass,
            temperature: &temperature,
            last_contact: &contact,
        },
        &run.sorted,
        run.now,
        &p,
    );
    // The case covers every branch: emitted, too little, liquid near, touched.
    assert!(emitted.len() >= 20, "{} emitted", emitted.len());
    assert!(emitted.len() < 90, "{} emitted", emitted.len());
    assert_eq!(run.appended.len(), emitted.len(), "particles appended");
    assert_eq!(run.dropped, 0);
    for (got, want) in run.appended.iter().zip(&emitted) {
        let x = want.position.as_vec3();
        assert_eq!(&got.position[..3], &x.to_array()[..], "seed {}", want.seed);
        let w = got.position[3] as f64;
        assert!(
            (w - want.weight).abs() <= 1e-6 * want.weight,
            "w {w} {want:?}"
        );
        assert!((got.temperature as f64 - want.temperature).abs() < 1e-4);
        assert_eq!(got.velocity, [0.0; 3]);
        assert_eq!(got.material, 0);
    }
    for (t, (&g, &r)) in run.mass.iter().zip(&reference_mass).enumerate() {
        assert!(
            (g as f64 - r).abs() <= 1e-6 * (c.mass[t] as f64) + 1e-30,
            "texel {t}: {g} vs {r}"
        );
    }
    // Mass budget on the GPU: what the texels lost is what the particles carry.
    let lost: f64 = c
        .mass
        .iter()
        .zip(&run.mass)
        .map(|(&a, &b)| a as f64 - b as f64)
        .sum();
    let carried: f64 = run
        .appended
        .iter()
        .map(|r| r.position[3] as f64 * p.particle_mass)
        .sum();
    assert!(
        (lost - carried).abs() <= 1e-6 * carried,
        "texels lost {lost} kg, particles carry {carried} kg"
    );
    assert!(run.mass.iter().all(|&m| m >= 0.0));
}

#[test]
fn without_room_a_seed_keeps_its_water_for_later() {
    let ctx = gpu();
    let setup = scene();
    let n = setup.fluid.len();
    let room = 5;
    let mut solver = GpuSolver::with_capacity(&ctx, &setup, n + room).unwrap();
    solver.advance_to(&ctx, 0.01).unwrap();
    let p = params(&setup);
    let now = solver.last_state().time;
    let mut state = 5;
    let c = case(120, p.particle_mass, now, &mut state);
    let run = run_gpu(&ctx, &mut solver, &c, &p, 1);
    assert_eq!(run.live_after - run.live_before, room as u32);
    assert_eq!(run.dropped, 0, "the append pass never drops an emission");
    let lost: f64 = c
        .mass
        .iter()
        .zip(&run.mass)
        .map(|(&a, &b)| a as f64 - b as f64)
        .sum();
    let carried: f64 = run
        .appended
        .iter()
        .map(|r| r.position[3] as f64 * p.particle_mass)
        .sum();
    assert!(
        (lost - carried).abs() <= 1e-6 * carried,
        "{lost} vs {carried}"
    );
}

#[test]
fn a_skipped_step_emits_nothing() {
    let ctx = gpu();
    let setup = scene();
    let n = setup.fluid.len();
    let mut solver = GpuSolver::with_capacity(&ctx, &setup, n + 200).unwrap();
    solver.advance_to(&ctx, 0.01).unwrap();
    let p = params(&setup);
    let mut state = 3;
    let c = case(40, p.particle_mass, solver.last_state().time, &mut state);
    let run = run_gpu(&ctx, &mut solver, &c, &p, 0);
    assert_eq!(run.live_after, run.live_before);
    assert_eq!(run.mass, c.mass);
    // The same case in a step that runs does emit.
    let run = run_gpu(&ctx, &mut solver, &c, &p, 1);
    assert!(run.live_after > run.live_before);
}
