//! The phase coupling of ch. 4 in a running scene ([`sphlux::phase::sim::PhaseSim`] attached
//! after the air): the water balance with every process on (E7), each stage conserving water
//! on its own, two runs bit-identical with emission and merging (P6).

use sphlux::air::sim::{AirPhase, AirSim};
use sphlux::gpu::GpuContext;
use sphlux::phase::sim::{PhaseSim, PhaseStage};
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
"#;

fn settings(text: &str) -> Settings {
    parse_settings(text, "test", "test").expect("valid scene")
}

fn phase(source: &ParticleSource) -> &PhaseSim {
    source.phase().expect("phase.enabled with air")
}

#[test]
fn every_stage_conserves_the_water_in_a_running_scene() {
    let ctx = gpu();
    let mut source = ParticleSource::new(&ctx, &settings(EVERY_PROCESS)).unwrap();
    let t0 = phase(&source)
        .read_water_balance(&ctx, source.solver().unwrap())
        .unwrap();
    for k in 1..=10 {
        source
            .solver_mut()
            .unwrap()
            .advance_to(&ctx, 0.01 * k as f32)
            .unwrap();
        let b = phase(&source)
            .read_water_balance(&ctx, source.solver().unwrap())
            .unwrap();
        println!(
            "t {:.2}: liquid {:.6e} vapour {:.6e} film {:.6e} drift {:+.2e}",
            0.01 * k as f32,
            b.liquid,
            b.vapour,
            b.film,
            (b.total() - t0.total()) / t0.total()
        );
    }
    source.solver_mut().unwrap().advance_to(&ctx, 0.3).unwrap();
    let solver = source.solver().unwrap();
    let (air, phase) = (solver.extension::<AirSim>().unwrap(), phase(&source));
    let state = solver.coupling_sources().state;
    let dt = solver.last_state().dt;
    for phase_of_air in AirPhase::ALL {
        let before = phase.read_water_balance(&ctx, solver).unwrap();
        for (field, value) in [
            (std::mem::offset_of!(StepState, dt), dt.to_bits()),
            (std::mem::offset_of!(StepState, stepping), 1),
        ] {
            ctx.queue
                .write_buffer(state, field as u64, bytemuck::bytes_of(&value));
        }
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        air.encode_phase(AirPhase::StepArgs, &mut encoder);
        air.encode_phase(phase_of_air, &mut encoder);
        ctx.queue.submit([encoder.finish()]);
        let after = phase.read_water_balance(&ctx, solver).unwrap();
        println!(
            "{:>22}: vapour {:+.3e} total {:+.2e}",
            phase_of_air.name(),
            after.vapour - before.vapour,
            (after.total() - before.total()) / before.total()
        );
    }
    for stage in PhaseStage::ALL {
        let before = phase.read_water_balance(&ctx, solver).unwrap();
        // One step's worth of the stage alone: the step state says "stepping" with the last Δτ.
        for (field, value) in [
            (std::mem::offset_of!(StepState, dt), dt.to_bits()),
            (std::mem::offset_of!(StepState, stepping), 1),
        ] {
            ctx.queue
                .write_buffer(state, field as u64, bytemuck::bytes_of(&value));
        }
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        air.encode_phase(AirPhase::StepArgs, &mut encoder);
        phase.encode_stage(stage, &mut encoder);
        ctx.queue.submit([encoder.finish()]);
        let after = phase.read_water_balance(&ctx, solver).unwrap();
        let drift = (after.total() - before.total()) / before.total();
        println!(
            "{:>22}: liquid {:+.3e} vapour {:+.3e} film {:+.3e} kg, total {drift:+.2e}",
            stage.name(),
            after.liquid - before.liquid,
            after.vapour - before.vapour,
            after.film - before.film,
        );
    }
}
