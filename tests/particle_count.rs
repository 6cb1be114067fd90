//! A changing particle population (design note §2.11): dead particles (`position.w <= 0`)
//! dropped by the step's grid build, and particles appended from a request buffer, with the
//! live count kept on the GPU.

use glam::Vec4;
use sphlux::gpu::GpuContext;
use sphlux::scene::ParticleSet;
use sphlux::settings::parse_settings;
use sphlux::sim::gpu::{GpuSolver, Snapshot};
use sphlux::sim::setup::SolverSetup;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

/// A block of 6×5×6 particles of two materials in a tank, with dye and temperature checker
/// boards (so that the compared state varies from particle to particle).
fn scene() -> SolverSetup {
    let text = r#"
[simulation]
particle_spacing = 0.02
time_step = { max = 0.004 }

[[materials]]
name = "a"
diffusivity = 2e-3
heat_conductivity = 400.0

[[materials]]
name = "b"
viscosity = 4e-4

[[fluids]]
material = "a"
shape = { kind = "box", min = [0.02, 0.0, 0.02], max = [0.08, 0.1, 0.14] }
concentration = { kind = "checker", cell = 0.06, low = 0.0, high = 1.0 }
temperature = { kind = "checker", cell = 0.04, low = 10.0, high = 40.0 }

[[fluids]]
material = "b"
shape = { kind = "box", min = [0.08, 0.0, 0.02], max = [0.14, 0.1, 0.14] }
temperature = { kind = "checker", cell = 0.04, low = 10.0, high = 40.0 }

[[boundaries]]
kind = "container"
min = [0.0, 0.0, 0.0]
max = [0.2, 0.3, 0.2]
open_top = true
"#;
    let settings = parse_settings(text, "particle_count.toml", "particle_count").unwrap();
    SolverSetup::from_settings(&settings)
}

/// `set` without the particles whose index `dead` holds (the CPU model of the removal: the
/// survivors keep their relative order).
fn without(set: &ParticleSet, dead: &[usize]) -> ParticleSet {
    let keep = |i: &usize| !dead.contains(i);
    let pick = |v: &[f32]| -> Vec<f32> {
        (0..v.len()).filter(keep).map(|i| v[i]).collect()
    };
    ParticleSet {
        position: (0..set.len()).filter(keep).map(|i| set.position[i]).collect(),
        velocity: (0..set.len()).filter(keep).map(|i| set.velocity[i]).collect(),
        concentration: pick(&set.concentration),
        temperature: pick(&set.temperature),
        material: (0..set.len()).filter(keep).map(|i| set.material[i]).collect(),
    }
}

/// Sets the mass weight of particle `i` of state A (a direct buffer write, as a pass that kills
/// particles would).
fn set_weight(ctx: &GpuContext, solver: &GpuSolver, i: usize, w: f32) {
    ctx.queue.write_buffer(
        &solver.particles.position,
        i as u64 * 16 + 12,
        bytemuck::bytes_of(&w),
    );
}

fn assert_finite(s: &Snapshot) {
    for (k, (p, v)) in s.position.iter().zip(&s.velocity).enumerate() {
        assert!(
            p.is_finite() && v.truncate().is_finite(),
            "particle {k}: {p} {v}"
        );
        assert!(s.temperature[k].is_finite() && s.concentration[k].is_finite());
    }
}

fn assert_same(a: &Snapshot, b: &Snapshot) {
    assert_eq!(a.position.len(), b.position.len());
    let bits = |v: &[Vec4]| -> Vec<[u32; 4]> {
        v.iter()
            .map(|q| q.to_array().map(f32::to_bits))
            .collect()
    };
    assert_eq!(bits(&a.position), bits(&b.position), "positions");
    assert_eq!(bits(&a.velocity), bits(&b.velocity), "velocities");
    assert_eq!(bits(&a.fields), bits(&b.fields), "fields");
    assert_eq!(a.temperature, b.temperature, "temperatures");
    assert_eq!(a.concentration, b.concentration, "concentrations");
    assert_eq!(a.material, b.material, "materials");
}

#[test]
fn dead_particles_are_dropped_by_the_next_step() {
    let ctx = gpu();
    let setup = scene();
    let n = setup.fluid.len();
    assert!((150..500).contains(&n), "{n} particles");
    // Every seventh particle and the last one (both materials, inside and at the surface).
    let mut dead: Vec<usize> = (3..n).step_by(7).collect();
    dead.push(n - 1);
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    for &i in &dead {
        set_weight(&ctx, &solver, i, 0.0);
    }
    // A negative weight is dead too.
    set_weight(&ctx, &solver, 1, -0.5);
    dead.insert(0, 1);
    // The CPU model: a solver that never had them. Same parameters and grid, the survivors in
    // the same relative order, so the same cell order and the same sums: bit-identical.
    let mut model = setup.clone();
    model.fluid = without(&setup.fluid, &dead);
    let mut reference = GpuSolver::new(&ctx, &model).unwrap();
    for t in [0.004, 0.012] {
        solver.advance_to(&ctx, t).unwrap();
        reference.advance_to(&ctx, t).unwrap();
        let expected = (n - dead.len()) as u32;
        assert_eq!(solver.read_live_count(&ctx).unwrap(), expected);
        assert_eq!(solver.particle_count(), expected, "live count read back");
        let (a, b) = (solver.snapshot(&ctx).unwrap(), reference.snapshot(&ctx).unwrap());
        assert_eq!(a.position.len(), expected as usize);
        assert_finite(&a);
        assert_same(&a, &b);
        assert!(a.position.iter().all(|p| p.w == 1.0));
        assert_eq!(solver.last_state().step, reference.last_state().step);
    }
}

#[test]
fn a_scene_without_live_particles_still_steps() {
    let ctx = gpu();
    let setup = scene();
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    for i in 0..setup.fluid.len() {
        set_weight(&ctx, &solver, i, 0.0);
    }
    let stats = solver.advance_to(&ctx, 0.008).unwrap();
    assert!(stats.steps >= 2, "{stats:?}");
    assert_eq!(solver.read_live_count(&ctx).unwrap(), 0);
    assert_eq!(solver.particle_count(), 0);
    assert!(solver.snapshot(&ctx).unwrap().position.is_empty());
    assert_eq!(solver.last_state().failure, 0);
    solver.advance_to(&ctx, 0.02).unwrap();
    assert_eq!(solver.read_live_count(&ctx).unwrap(), 0);
}

#[test]
fn a_skipped_step_keeps_the_count() {
    let ctx = gpu();
    let setup = scene();
    let mut solver = GpuSolver::new(&ctx, &setup).unwrap();
    solver.advance_to(&ctx, 0.004).unwrap();
    set_weight(&ctx, &solver, 0, 0.0);
    // Steps past the target do nothing, the grid build included: the dead particle stays.
    solver.run_batch(&ctx, 3, 0.004, None).unwrap();
    assert_eq!(solver.read_live_count(&ctx).unwrap(), setup.fluid.len() as u32);
    solver.advance_to(&ctx, 0.008).unwrap();
    assert_eq!(
        solver.read_live_count(&ctx).unwrap(),
        setup.fluid.len() as u32 - 1
    );
}
