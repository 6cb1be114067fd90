//! The coupled air step as the SPH solver records it (`AirSim::encode_step` after every SPH
//! step, Alg. 4.1 lines 7–13): a step recorded while the SPH step is skipped (its
//! `StepState::stepping` = 0, the frame's target reached) changes no bit of any air buffer,
//! two runs from the same set-up are bit-identical, and a run with skipped steps in between
//! equals the run of only the steps that ran. The SPH side stays put (its buffers are the
//! coupling's inputs; only the particles' T is written, by the heat exchange), so each step is
//! exactly one air step with the Δτ the test writes into the solver's step state.

use sphlux::air::setup::AirSetup;
use sphlux::air::sim::AirSim;
use sphlux::gpu::{read_buffer, GpuContext};
use sphlux::settings::parse_settings;
use sphlux::sim::gpu::{GpuSolver, StepExtension};
use sphlux::sim::gpu_types::StepState;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default()).expect("a GPU adapter (lavapipe in CI)")
}

/// A closed 0.32 m room of 8³ air cells (Δx = 4 cm = 2 h), a puddle of warm water, and an
/// open top so that the projection has a definite operator; the air gets a warm blob.
const SCENE: &str = r#"
[simulation]
particle_spacing = 0.01

[[fluids]]
shape = { kind = "box", min = [0.12, 0.02, 0.12], max = [0.2, 0.06, 0.2] }
temperature = { kind = "constant", value = 60.0 }

[[boundaries]]
kind = "container"
min = [0.0, 0.0, 0.0]
max = [0.32, 0.32, 0.32]

[air]
enabled = true
cells = 8
temperature = 20.0
relative_humidity = 0.5
vorticity = 0.2
boundary = { max_y = "open" }
"#;

struct Coupled {
    solver: GpuSolver,
    air: AirSim,
}

/// The scene's solver after a few SPH steps (valid neighbour grid and fields), and its air
/// with a warm, moist blob above the puddle.
fn build(ctx: &GpuContext) -> Coupled {
    let settings = parse_settings(SCENE, "air_step.toml", "air_step").expect("scene");
    let mut solver = GpuSolver::from_settings(ctx, &settings).expect("solver");
    solver.advance_to(ctx, 0.004).expect("SPH steps");
    let mut setup = AirSetup::from_settings(&settings)
        .expect("air settings")
        .expect("air enabled");
    let g = setup.grid;
    assert!(g.dims.max_element() <= 16, "{:?}", g.dims);
    for c in 0..g.cell_count() {
        let (i, j, k) = g.cell_coords(c);
        let d2 = [i, j, k]
            .iter()
            .zip([4.0, 3.0, 4.0])
            .map(|(&a, m)| (a as f64 + 0.5 - m) * (a as f64 + 0.5 - m))
            .sum::<f64>();
        if setup.fields.kind[c].is_air() && d2 < 4.0 {
            setup.fields.temperature[c] += 15.0 * (1.0 - d2 / 4.0);
            setup.fields.vapour[c] *= 1.5;
        }
    }
    let air = AirSim::new(ctx, setup, &solver).expect("air shaders");
    Coupled { solver, air }
}

impl Coupled {
    /// One air step as the SPH solver records it after an SPH step of `dt`, run or skipped.
    fn step(&self, ctx: &GpuContext, dt: f32, stepping: bool) {
        let state = self.solver.coupling_sources().state;
        let dt_at = std::mem::offset_of!(StepState, dt) as u64;
        let stepping_at = std::mem::offset_of!(StepState, stepping) as u64;
        ctx.queue
            .write_buffer(state, dt_at, bytemuck::bytes_of(&dt));
        ctx.queue
            .write_buffer(state, stepping_at, bytemuck::bytes_of(&(stepping as u32)));
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        self.air.encode_step(&mut encoder);
        ctx.queue.submit([encoder.finish()]);
    }

    /// Every buffer an air step writes, named, as raw bits (the fields, φ, the reports, the
    /// particles' T).
    fn snapshot(&self, ctx: &GpuContext) -> Vec<(String, Vec<u8>)> {
        let b = &self.air.buffers;
        let mut named: Vec<(&str, &wgpu::Buffer)> = vec![
            ("u_x", &b.velocity[0]),
            ("u_y", &b.velocity[1]),
            ("u_z", &b.velocity[2]),
            ("T_c", &b.temperature),
            ("rho_c", &b.vapour),
            ("kind", &b.kind),
            ("cell velocity", &b.cell_velocity),
            ("phi", &b.pressure),
        ];
        named.extend(self.air.report_buffers());
        let particles_t = self.solver.coupling_sources().temperature;
        named.push(("particle T", particles_t));
        named
            .into_iter()
            .map(|(name, buf)| {
                let bytes = read_buffer(ctx, buf, buf.size()).expect("readback");
                (name.to_string(), bytes)
            })
            .collect()
    }
}

/// The names of the buffers that differ between two snapshots.
fn differing(a: &[(String, Vec<u8>)], b: &[(String, Vec<u8>)]) -> Vec<String> {
    a.iter()
        .zip(b)
        .filter(|(x, y)| x.1 != y.1)
        .map(|(x, _)| x.0.clone())
        .collect()
}

const DT: f32 = 2e-3;

#[test]
fn a_skipped_coupled_step_changes_no_air_bit() {
    let ctx = gpu();
    let c = build(&ctx);
    // Two steps that run first, so that the reports and φ hold something to lose.
    c.step(&ctx, DT, true);
    c.step(&ctx, DT, true);
    let before = c.snapshot(&ctx);
    for _ in 0..3 {
        c.step(&ctx, DT, false);
    }
    ctx.check_errors().expect("no GPU error");
    let after = c.snapshot(&ctx);
    assert_eq!(differing(&before, &after), Vec::<String>::new());
    // And a step that runs does move the air (the test could not pass on a frozen air).
    c.step(&ctx, DT, true);
    let moved = differing(&after, &c.snapshot(&ctx));
    for name in ["u_y", "T_c", "phi", "cg state", "advection report"] {
        assert!(
            moved.iter().any(|m| m == name),
            "{name} did not move: {moved:?}"
        );
    }
}

#[test]
fn two_coupled_runs_are_bit_identical_and_skipped_steps_drop_out() {
    let ctx = gpu();
    // (b) The same six steps twice from the same set-up.
    let a = build(&ctx);
    let b = build(&ctx);
    for _ in 0..6 {
        a.step(&ctx, DT, true);
        b.step(&ctx, DT, true);
    }
    let sa = a.snapshot(&ctx);
    assert_eq!(differing(&sa, &b.snapshot(&ctx)), Vec::<String>::new());
    let t = &sa.iter().find(|s| s.0 == "T_c").expect("T_c").1;
    let t: &[f32] = bytemuck::cast_slice(t);
    assert!(t.iter().all(|x| x.is_finite()));
    // (c) Skipped steps in between (as when a frame's target is reached part-way through a
    // recorded submission): the same as the six steps that ran, bit for bit.
    let s = build(&ctx);
    for stepping in [
        true, false, true, true, false, false, true, false, true, true, false,
    ] {
        s.step(&ctx, DT, stepping);
    }
    ctx.check_errors().expect("no GPU error");
    assert_eq!(differing(&sa, &s.snapshot(&ctx)), Vec::<String>::new());
}
