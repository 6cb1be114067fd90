//! The runaway and size guards (issue 15, items 6 and 7) on the GPU: runaway forces stop
//! with an error naming the setting to change, the GPU counts each runaway class, an absurd
//! frame time and an oversized scene are refused before any step or sampling.

use sphlux::gpu::GpuContext;
use sphlux::settings::{parse_settings, Settings};
use sphlux::sim::gpu::{GpuSolver, SimError};
use sphlux::sim::setup::SolverSetup;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

/// The dam break at a coarse spacing (250 particles), with `simulation` lines and `material`
/// lines added.
fn scene(simulation: &str, material: &str) -> Settings {
    let text = format!(
        "[simulation]\nparticle_spacing = 0.04\n{simulation}\n\n\
         [[materials]]\nname = \"water\"\n{material}\n\n\
         [[fluids]]\nmaterial = \"water\"\n\
         shape = {{ kind = \"box\", min = [0.0, 0.0, 0.0], max = [0.2, 0.4, 0.2] }}\n\n\
         [[boundaries]]\nkind = \"container\"\nmin = [0.0, 0.0, 0.0]\nmax = [0.8, 0.5, 0.2]\n\
         open_top = true\n"
    );
    parse_settings(&text, "runaway.toml", "runaway").unwrap()
}

/// Advances frame by frame at 30 fps until the run fails (at most `frames`).
fn run_until_failure(ctx: &GpuContext, solver: &mut GpuSolver, frames: u32) -> SimError {
    for k in 1..=frames {
        if let Err(e) = solver.advance_frame(ctx, k as f32 / 30.0, Some(k)) {
            return e;
        }
    }
    panic!("the run went on for {frames} frames");
}

fn field_of(e: &SimError) -> &str {
    match e {
        SimError::Runaway { field, .. } => field,
        other => panic!("not a runaway: {other}"),
    }
}

#[test]
fn runaway_gravity_and_central_gravity_are_refused_before_any_step() {
    let ctx = gpu();
    for (simulation, field) in [
        ("gravity = [0.0, -1e30, 0.0]", "simulation.gravity"),
        (
            "central_gravity = { center = [0.4, 0.2, 0.1], strength = 1e12, softening = 0.05 }",
            "simulation.central_gravity.strength",
        ),
    ] {
        let settings = scene(simulation, "");
        let e = GpuSolver::from_settings(&ctx, &settings)
            .err()
            .expect("refused before sampling")
            .to_string();
        assert!(e.starts_with(&format!("{field}:")), "{e}");
        assert!(e.contains("simulation.time_step.min"), "{e}");
        // A solver built without the up-front check refuses the first frame.
        let mut solver = GpuSolver::new(&ctx, &SolverSetup::from_settings(&settings)).unwrap();
        let e = solver.advance_to(&ctx, 1.0 / 30.0).unwrap_err().to_string();
        assert!(e.starts_with(&format!("{field}:")), "{e}");
        assert_eq!(solver.last_state().step, 0, "no step was taken");
    }
}

#[test]
fn runaway_surface_tension_stops_naming_the_material() {
    let ctx = gpu();
    // Few iterations keep the 100 runaway steps quick.
    let settings = scene(
        "pressure = { max_iterations = 5 }",
        "surface_tension = 1e12",
    );
    let mut solver = GpuSolver::from_settings(&ctx, &settings).unwrap();
    let e = run_until_failure(&ctx, &mut solver, 20);
    let msg = e.to_string();
    assert_eq!(field_of(&e), "materials[0].surface_tension", "{msg}");
    // The pressure solve's guard, not the pinned time step's, stops it first.
    assert!(msg.contains("mean density error stayed above"), "{msg}");
}

#[test]
fn the_gpu_counts_pinned_steps_and_steps_that_clamp_every_particle() {
    let ctx = gpu();
    let steps = 6;
    // Gravity 1e30 (past the up-front check) throws every particle out of the domain in each
    // step at the pinned Δt.
    let setup = SolverSetup::from_settings(&scene(
        "gravity = [0.0, -1e30, 0.0]\npressure = { max_iterations = 3 }",
        "",
    ));
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let (_, after) = solver.run_batch(&ctx, steps, 1.0, None).unwrap();
    assert_eq!(after.step, steps);
    assert_eq!((after.pinned_steps, after.pinned_streak), (steps, steps));
    // The last step's clamps are judged at the start of the next one.
    assert_eq!(after.all_clamped_steps, steps - 1, "{after:?}");
    assert_eq!(after.clamped_streak, steps - 1);
    // RUNAWAY_STEPS pinned steps in a row stop the run on the GPU, naming the force.
    let e = solver.run_batch(&ctx, 100, 1.0, None).unwrap_err();
    let msg = e.to_string();
    assert_eq!(field_of(&e), "simulation.gravity", "{msg}");
    assert!(
        msg.contains("at step 100") && msg.contains("simulation.time_step.min ="),
        "{msg}"
    );
    // A fixed step (time_step.min = max) is the user's choice, never pinned.
    let setup = SolverSetup::from_settings(&scene(
        "gravity = [0.0, -1e30, 0.0]\ntime_step = { min = 1e-4, max = 1e-4 }",
        "",
    ));
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    let (_, after) = solver.run_batch(&ctx, steps, 1.0, None).unwrap();
    assert_eq!(after.pinned_steps, 0);
    assert_eq!(after.all_clamped_steps, steps - 1);
    // The plain dam break has none of either.
    let mut solver = GpuSolver::from_settings(&ctx, &scene("", "")).unwrap();
    solver.advance_frame(&ctx, 2.0 / 30.0, None).unwrap();
    let s = solver.last_state();
    assert!(s.step > 10);
    assert_eq!(
        (s.pinned_steps, s.unconverged_steps, s.all_clamped_steps),
        (0, 0, 0),
        "{s:?}"
    );
    assert!(solver.take_warnings().is_empty());
}

#[test]
fn a_pinned_run_stops_after_a_whole_frame_of_pinned_steps() {
    let ctx = gpu();
    // Every step ends above a tiny max_density_error, so the steps halve down to the
    // minimum and stay there.
    let settings = scene(
        "time_step = { min = 1e-3, max = 4e-3 }\n\
         pressure = { max_iterations = 3, max_density_error = 1e-7 }",
        "",
    );
    let mut solver = GpuSolver::from_settings(&ctx, &settings).unwrap();
    // Frame 2 is the first whole frame of pinned steps (33, fewer than the GPU's 100).
    let e = run_until_failure(&ctx, &mut solver, 2);
    let msg = e.to_string();
    assert_eq!(
        field_of(&e),
        "simulation.pressure.max_density_error",
        "{msg}"
    );
    assert!(msg.contains("simulation.time_step.min"), "{msg}");
}

#[test]
fn an_absurd_frame_time_is_refused_up_front() {
    let ctx = gpu();
    let mut settings = scene("", "");
    settings.output.fps = 1e-6;
    let e = GpuSolver::from_settings(&ctx, &settings)
        .err()
        .expect("refused")
        .to_string();
    assert!(e.starts_with("output.fps:") && e.contains("hours"), "{e}");
    let mut solver = GpuSolver::new(&ctx, &SolverSetup::from_settings(&settings)).unwrap();
    let e = solver.advance_to(&ctx, 1e6).unwrap_err().to_string();
    assert!(e.starts_with("output.fps:"), "{e}");
    assert_eq!(solver.last_state().step, 0, "no step was taken");
}

#[test]
fn an_oversized_scene_is_refused_before_sampling() {
    let ctx = gpu();
    // About 1.6e11 particles: sampling them would exhaust any machine.
    let mut settings = scene("", "");
    settings.simulation.particle_spacing = 5e-5;
    let e = GpuSolver::from_settings(&ctx, &settings)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("fluid particles")
            && e.contains("simulation.particle_spacing")
            && e.contains("max_storage_buffer_binding_size"),
        "{e}"
    );
}

#[test]
fn no_builtin_scene_trips_an_up_front_check_and_the_estimate_bounds_its_count() {
    // The adapter limits of llvmpipe, the smallest the project runs on.
    let limits = gpu().device.limits();
    for (name, _) in sphlux::scene::list_builtin() {
        let settings = sphlux::scene::load(&name).unwrap().settings;
        let warnings = sphlux::sim::guard::check_scene(&settings, &limits)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(warnings.is_empty(), "{name}: {warnings:?}");
        let sampled = sphlux::scene::sample_particles(&settings).len() as u64;
        let estimate = sphlux::sim::estimate::estimate_fluid_count(&settings);
        assert!(
            estimate >= sampled && estimate <= sampled * 2 + 100,
            "{name}: estimated {estimate} for {sampled}"
        );
    }
}
