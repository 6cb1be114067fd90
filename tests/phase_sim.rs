//! The phase coupling of ch. 4 in a running scene ([`sphlux::phase::sim::PhaseSim`] attached
//! after the air): the water balance with every process on (E7), each stage conserving water
//! on its own, two runs bit-identical with emission and merging (P6).

use sphlux::air::sim::{AirPhase, AirSim};
use sphlux::gpu::GpuContext;
use sphlux::phase::sim::{PhaseSim, PhaseStage, WaterRecord};
use sphlux::runtime::ParticleSource;
use sphlux::settings::{parse_settings, Settings};
use sphlux::sim::gpu_types::StepState;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

/// A warm drop on a hot plate beside a cold textured plate in a closed box of moist air, the
/// rates exaggerated 10⁴ times so that within 2 s the drop evaporates, the plate fogs, its
/// films emit particles and small particles merge.
const EVERY_PROCESS: &str = r#"
name = "every_process"
[simulation]
particle_spacing = 0.005
[[materials]]
name = "water"
[[fluids]]
shape = { kind = "sphere", center = [0.0, 0.012, 0.0], radius = 0.011 }
temperature = { kind = "constant", value = 60.0 }
[[boundaries]]
kind = "box"
min = [-0.04, -0.01, -0.04]
max = [0.04, 0.0, 0.04]
temperature = 60.0
[[boundaries]]
kind = "box"
min = [-0.03, 0.0, 0.018]
max = [0.03, 0.05, 0.024]
temperature = 2.0
texture = { film_thickness = 1e-3, seed_radius = 0.008 }
[air]
enabled = true
temperature = 30.0
relative_humidity = 0.8
[phase]
enabled = true
exaggeration = 10000.0
# Small drops (a footprint emits at 0.07 kg/m², at the default 0.25 none did in 2 s once the
# films spread over every face of the plate, the texels exchanging with air cells only): 2 s
# see emission and merging.
emit_weight = 0.05
"#;

fn settings(text: &str) -> Settings {
    parse_settings(text, "test", "test").expect("valid scene")
}

fn phase(source: &ParticleSource) -> &PhaseSim {
    source.phase().expect("phase.enabled with air")
}

/// Sets the SPH step state to "a step of `dt` runs", as the time-step pass does.
fn force_step(ctx: &GpuContext, state: &wgpu::Buffer, dt: f32) {
    for (field, value) in [
        (std::mem::offset_of!(StepState, dt), dt.to_bits()),
        (std::mem::offset_of!(StepState, stepping), 1),
    ] {
        ctx.queue
            .write_buffer(state, field as u64, bytemuck::bytes_of(&value));
    }
}

/// Records one stage into an encoder.
type Record<'a> = Box<dyn Fn(&mut wgpu::CommandEncoder) + 'a>;

#[test]
fn every_stage_conserves_the_water_in_a_running_scene() {
    let ctx = gpu();
    let mut source = ParticleSource::new(&ctx, &settings(EVERY_PROCESS)).unwrap();
    source.solver_mut().unwrap().advance_to(&ctx, 0.3).unwrap();
    let solver = source.solver().unwrap();
    let (air, phase) = (solver.extension::<AirSim>().unwrap(), phase(&source));
    let state = solver.coupling_sources().state;
    let dt = solver.last_state().dt;
    let mut moved = Vec::new();
    // Each stage of the air step and of the phase step alone, one step's worth, on the state of
    // a scene 0.3 s in (a drop evaporating into supersaturated cells, films filling).
    let stages: Vec<(&str, Record)> = AirPhase::ALL
        .iter()
        .map(|&a| {
            let f: Record = Box::new(move |e| air.encode_phase(a, e));
            (a.name(), f)
        })
        .chain(PhaseStage::ALL.iter().map(|&st| {
            let f: Record = Box::new(move |e| phase.encode_stage(st, e));
            (st.name(), f)
        }))
        .collect();
    for (name, record) in &stages {
        let before = phase.read_water_balance(&ctx, solver).unwrap();
        force_step(&ctx, state, dt);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        air.encode_phase(AirPhase::StepArgs, &mut encoder);
        record(&mut encoder);
        ctx.queue.submit([encoder.finish()]);
        let after = phase.read_water_balance(&ctx, solver).unwrap();
        let drift = (after.total() - before.total()) / before.total();
        let shift = (after.liquid - before.liquid)
            .abs()
            .max((after.film - before.film).abs());
        println!(
            "{name:>22}: liquid {:+.3e} vapour {:+.3e} film {:+.3e} kg, total {drift:+.2e}",
            after.liquid - before.liquid,
            after.vapour - before.vapour,
            after.film - before.film,
        );
        moved.push((*name, shift));
        // f32 sums of ~1e-6 kg moved against 6e-3 kg of water: 1e-9 is 20 ulps of the total.
        assert!(
            drift.abs() < 1e-9,
            "{name} changed the total water by {drift:e}"
        );
    }
    // The check has teeth: evaporation and Alg. 4.2 moved water this step.
    for name in ["particle evaporation", "texel exchange"] {
        let shift = moved.iter().find(|(n, _)| *n == name).unwrap().1;
        assert!(shift > 1e-7, "{name} moved only {shift:e} kg");
    }
}

/// Everything a run of the scene holds that the phase step writes, as raw bits.
fn state_bits(ctx: &GpuContext, source: &ParticleSource) -> Vec<Vec<u8>> {
    let solver = source.solver().unwrap();
    let phase = phase(source);
    let air = solver.extension::<AirSim>().unwrap();
    let live = solver.read_live_count(ctx).unwrap() as u64;
    let a = &solver.particles;
    let buffers: Vec<(&wgpu::Buffer, u64)> = vec![
        (&a.position, live * 16),
        (&a.velocity, live * 16),
        (&a.temperature, live * 4),
        (&air.buffers.vapour, air.buffers.vapour.size()),
        (&phase.texels.mass, phase.texels.mass.size()),
        (&phase.texels.last_contact, phase.texels.last_contact.size()),
    ];
    sphlux::gpu::read_buffers(ctx, &buffers).unwrap()
}

/// The water records at t = 0, every, 2 every, …, frames × every [s].
fn water_records(
    ctx: &GpuContext,
    source: &mut ParticleSource,
    every: f32,
    frames: u32,
) -> Vec<WaterRecord> {
    let mut records = Vec::new();
    for frame in 0..=frames {
        if frame > 0 {
            let t = every * frame as f32;
            source.solver_mut().unwrap().advance_to(ctx, t).unwrap();
        }
        records.push(
            phase(source)
                .water_record(ctx, source.solver().unwrap())
                .unwrap(),
        );
    }
    records
}

#[test]
fn e7_water_is_conserved_over_2_s_with_every_process_and_runs_are_bit_identical() {
    let ctx = gpu();
    let run = || {
        let mut source = ParticleSource::new(&ctx, &settings(EVERY_PROCESS)).unwrap();
        let records = water_records(&ctx, &mut source, 0.1, 20);
        (records, state_bits(&ctx, &source))
    };
    let (records, bits) = run();
    let first = records[0];
    let last = *records.last().unwrap();
    let worst = records
        .iter()
        .map(|r| ((r.total_kg - first.total_kg) / first.total_kg).abs())
        .fold(0.0, f64::max);
    println!(
        "E7: liquid {:.4e} → {:.4e} kg, vapour {:.4e} → {:.4e}, films {:.4e}; {} → {} \
         particles, {} emitted; worst total drift {worst:.2e}",
        first.liquid_kg,
        last.liquid_kg,
        first.vapour_kg,
        last.vapour_kg,
        last.film_kg,
        first.particles,
        last.particles,
        last.emitted
    );
    assert!(
        worst < 1e-4,
        "total water drifted {worst:e} (issue bound 1e-4)"
    );
    // The processes happened: the drop lost water, the films gained, particles were emitted.
    assert!(
        first.liquid_kg - last.liquid_kg > 1e-4,
        "the drop barely evaporated"
    );
    // (What the films keep after emission: measured 0.09–0.14 g with 36 particles emitted.)
    assert!(
        last.film_kg > 5e-5,
        "the films hold only {} kg",
        last.film_kg
    );
    assert!(last.emitted > 0, "no particle was emitted");
    // The count follows emission and merging: the small emitted drops merge (measured: 44 +
    // 36 emitted → 59–60).
    assert!(
        last.particles < first.particles + last.emitted,
        "{} particles from {} and {} emitted",
        last.particles,
        first.particles,
        last.emitted
    );
    // P6: a second run is bit-identical (emission, merging and every gather in a fixed order).
    let (records_b, bits_b) = run();
    assert_eq!(
        records, records_b,
        "the water records differ between two runs"
    );
    for (k, (a, b)) in bits.iter().zip(&bits_b).enumerate() {
        assert!(a == b, "buffer {k} differs between two runs");
    }
}

/// E6 with SPH particles: a floating drop (no gravity) at 90 °C in dry air of 90 °C (no heat
/// flows, p_sat(T_s) fixed), the rates exaggerated only so far that the evaporated vapour stays
/// below a few % of saturation near the drop. Eq. 4.6 with a constant Δp gives
/// dR/dt = −a Δp / ρ_w: M^{1/3} linear in t with slope −(4π ρ_w / 3)^{1/3} a Δp / ρ_w, the drop's
/// area being the particles' calibrated Eq. 3.18 areas.
#[test]
fn e6_an_sph_drop_shrinks_linearly_in_radius() {
    let text = r#"
name = "drop_r_law"
[simulation]
particle_spacing = 0.005
gravity = [0.0, 0.0, 0.0]
[[materials]]
name = "water"
[[fluids]]
shape = { kind = "sphere", center = [0.0, 0.0, 0.0], radius = 0.015 }
temperature = { kind = "constant", value = 90.0 }
[air]
enabled = true
temperature = 90.0
relative_humidity = 0.0
[phase]
enabled = true
exaggeration = 1.0
merge = false
"#;
    let ctx = gpu();
    let s = settings(text);
    let mut source = ParticleSource::new(&ctx, &s).unwrap();
    let (mut t, mut m3) = (Vec::new(), Vec::new());
    for k in 0..=8 {
        let time = 0.05 * k as f64;
        if k > 0 {
            source
                .solver_mut()
                .unwrap()
                .advance_to(&ctx, time as f32)
                .unwrap();
        }
        let b = phase(&source)
            .read_water_balance(&ctx, source.solver().unwrap())
            .unwrap();
        println!(
            "t {time:.2}: liquid {:.9e} vapour {:.6e}",
            b.liquid, b.vapour
        );
        t.push(time);
        m3.push(b.liquid.cbrt());
    }
    let (slope, r2) = linear_fit(&t, &m3);
    let rho = 1000.0;
    let dp = sphlux::air::humidity::saturation_pressure(90.0);
    let a = s.phase.a * s.phase.exaggeration;
    let expected = -(4.0 * std::f64::consts::PI * rho / 3.0).cbrt() * a * dp / rho;
    println!(
        "E6 (SPH drop): slope {slope:.4e} vs {expected:.4e} kg^(1/3)/s ({:+.1} %), R² {r2:.6}",
        100.0 * (slope / expected - 1.0)
    );
    assert!(r2 > 0.99, "R² {r2}");
    assert!(
        (slope / expected - 1.0).abs() < 0.10,
        "slope {slope} vs {expected}"
    );
}

/// Least squares y = c + slope·x: (slope, R²).
fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let syy: f64 = y.iter().map(|b| (b - my) * (b - my)).sum();
    let slope = sxy / sxx;
    (
        slope,
        if syy > 0.0 {
            sxy * sxy / (sxx * syy)
        } else {
            1.0
        },
    )
}

/// The wetting history (A15) on the GPU against `phase::contact::contact_step` in a running
/// scene (emitted particles sitting on the fogged plate), and E9: a wetted texel takes no
/// condensate in the exchange that follows.
#[test]
fn wetting_history_matches_the_reference_and_wetted_texels_take_no_condensate() {
    use sphlux::phase::contact::contact_step;
    let ctx = gpu();
    let s = settings(EVERY_PROCESS);
    let mut source = ParticleSource::new(&ctx, &s).unwrap();
    source.solver_mut().unwrap().advance_to(&ctx, 0.8).unwrap();
    let solver = source.solver().unwrap();
    let (air, phase) = (solver.extension::<AirSim>().unwrap(), phase(&source));
    let c = solver.coupling_sources();
    let n = phase.texels.count as u64;
    let read = |buffers: &[(&wgpu::Buffer, u64)]| sphlux::gpu::read_buffers(&ctx, buffers).unwrap();
    let cells = read(&[(c.cells, c.cells.size())]).remove(0);
    let sorted_count = *bytemuck::pod_collect_to_vec::<u8, u32>(&cells)
        .last()
        .unwrap() as u64;
    let before = read(&[
        (&phase.texels.last_contact, n * 4),
        (c.sorted_position, sorted_count * 16),
        (&phase.texels.mass, n * 4),
    ]);
    let mut last: Vec<f64> = bytemuck::pod_collect_to_vec::<u8, f32>(&before[0])
        .iter()
        .map(|&x| x as f64)
        .collect();
    let particles: Vec<(glam::DVec3, f64)> =
        bytemuck::pod_collect_to_vec::<u8, [f32; 4]>(&before[1])
            .iter()
            .map(|p| (glam::Vec3::new(p[0], p[1], p[2]).as_dvec3(), p[3] as f64))
            .collect();
    let now = solver.last_state().time;
    force_step(&ctx, c.state, solver.last_state().dt);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    air.encode_phase(AirPhase::StepArgs, &mut encoder);
    phase.encode_stage(PhaseStage::Contact, &mut encoder);
    ctx.queue.submit([encoder.finish()]);
    let after = read(&[
        (&phase.texels.last_contact, n * 4),
        (&phase.texels.wetted, n * 4),
    ]);
    let gpu_last: Vec<f32> = bytemuck::pod_collect_to_vec(&after[0]);
    let gpu_wetted: Vec<u32> = bytemuck::pod_collect_to_vec(&after[1]);
    // The texel positions as the GPU has them (f32).
    let texels: Vec<glam::DVec3> = phase
        .texel_positions()
        .iter()
        .map(|x| x.as_vec3().as_dvec3())
        .collect();
    let spacing = s.simulation.particle_spacing as f64;
    let wetted = contact_step(
        &texels,
        &particles,
        spacing,
        now as f64,
        s.phase.wetting_time as f64,
        &mut last,
    );
    // Texels within rounding of the contact radius may go either way.
    let borderline = |t: usize| {
        particles
            .iter()
            .any(|(p, w)| *w > 0.0 && ((texels[t] - *p).length() - spacing).abs() < 1e-6 * spacing)
    };
    let mut touched = 0;
    for t in 0..n as usize {
        if borderline(t) {
            continue;
        }
        assert_eq!(gpu_last[t], last[t] as f32, "last contact of texel {t}");
        assert_eq!(gpu_wetted[t] == 1, wetted[t], "wetted flag of texel {t}");
        touched += (last[t] == now as f64) as usize;
    }
    let wet = gpu_wetted.iter().filter(|&&w| w == 1).count();
    println!("wetting history: {touched} texels touched now, {wet} wetted of {n}");
    assert!(
        touched > 0 && wet > 0,
        "no texel is touched: the check has no teeth"
    );
    // E9: the exchange gives the wetted texels nothing.
    let mass_before: Vec<f32> = bytemuck::pod_collect_to_vec(&before[2]);
    force_step(&ctx, c.state, solver.last_state().dt);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    air.encode_phase(AirPhase::StepArgs, &mut encoder);
    phase.encode_stage(PhaseStage::TexelExchange, &mut encoder);
    ctx.queue.submit([encoder.finish()]);
    let mass_after: Vec<f32> =
        bytemuck::pod_collect_to_vec(&read(&[(&phase.texels.mass, n * 4)])[0]);
    let mut gained_dry = 0;
    for t in 0..n as usize {
        if gpu_wetted[t] == 1 {
            assert!(
                mass_after[t] <= mass_before[t],
                "wetted texel {t} condensed"
            );
        } else if mass_after[t] > mass_before[t] {
            gained_dry += 1;
        }
    }
    assert!(gained_dry > 0, "no dry texel condensed either");
}

/// E5: a flat pool (a resting slab of free area L² in a container) at 90 °C under dry 90 °C air
/// at the physical rate loses −dM/dt = L² a (p_sat(T) − p_c) with the particles' calibrated areas
/// (the vapour stays far below saturation over the 0.1 s measured).
#[test]
fn e5_a_flat_pool_evaporates_at_the_rate_of_its_free_area() {
    let text = r#"
name = "pool"
[simulation]
particle_spacing = 0.005
[[materials]]
name = "water"
[[fluids]]
shape = { kind = "box", min = [0.0, 0.0, 0.0], max = [0.06, 0.015, 0.06] }
temperature = { kind = "constant", value = 90.0 }
[[boundaries]]
kind = "container"
min = [0.0, 0.0, 0.0]
max = [0.06, 0.04, 0.06]
open_top = true
[air]
enabled = true
temperature = 90.0
relative_humidity = 0.0
[phase]
enabled = true
merge = false
"#;
    let ctx = gpu();
    let s = settings(text);
    let mut source = ParticleSource::new(&ctx, &s).unwrap();
    // Let the slab settle first (its surface particles and their areas), then measure.
    source.solver_mut().unwrap().advance_to(&ctx, 0.05).unwrap();
    let m0 = phase(&source)
        .read_water_balance(&ctx, source.solver().unwrap())
        .unwrap();
    source.solver_mut().unwrap().advance_to(&ctx, 0.15).unwrap();
    let m1 = phase(&source)
        .read_water_balance(&ctx, source.solver().unwrap())
        .unwrap();
    let rate = (m0.liquid - m1.liquid) / 0.1;
    let area = 0.06 * 0.06;
    let dp = sphlux::air::humidity::saturation_pressure(90.0);
    let expected = area * s.phase.a * dp;
    println!(
        "E5: pool loses {rate:.4e} kg/s vs L² a Δp = {expected:.4e} ({:+.1} %)",
        100.0 * (rate / expected - 1.0)
    );
    assert!(
        (rate / expected - 1.0).abs() < 0.05,
        "rate {rate} vs {expected}"
    );
}

/// E8, the "balanced" glass of Fig. 4.8 (the built-in `cold_glass`): the 4 °C water lies below
/// the moist air's dew point, so it loses no mass, while the glass's outside gathers a film that
/// only grows.
#[test]
fn e8_the_cold_glass_condenses_outside_and_its_water_does_not_evaporate() {
    let ctx = gpu();
    let scene = sphlux::scene::load("cold_glass").unwrap();
    let mut source = ParticleSource::new(&ctx, &scene.settings).unwrap();
    let records = water_records(&ctx, &mut source, 0.05, 5);
    let (first, last) = (records[0], *records.last().unwrap());
    let change = (last.liquid_kg - first.liquid_kg).abs() / first.liquid_kg;
    println!(
        "E8: liquid {:.9e} → {:.9e} kg (change {change:.1e}), films {:?} kg",
        first.liquid_kg,
        last.liquid_kg,
        records.iter().map(|r| r.film_kg).collect::<Vec<_>>()
    );
    assert!(change < 1e-6, "the cold water changed by {change:e}");
    assert!(last.film_kg > 0.0, "nothing condensed on the glass");
    for pair in records.windows(2) {
        assert!(
            pair[1].film_kg >= pair[0].film_kg,
            "the glass's film shrank"
        );
    }
}
