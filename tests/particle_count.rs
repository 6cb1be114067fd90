//! A changing particle population (design note §2.11): dead particles (`position.w <= 0`)
//! dropped by the step's grid build, and particles appended from a request buffer, with the
//! live count kept on the GPU.

use glam::Vec4;
use sphlux::gpu::GpuContext;
use sphlux::scene::ParticleSet;
use sphlux::settings::parse_settings;
use sphlux::sim::gpu::append::{AppendCounters, AppendPass, AppendRequest};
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
    let pick = |v: &[f32]| -> Vec<f32> { (0..v.len()).filter(keep).map(|i| v[i]).collect() };
    ParticleSet {
        position: (0..set.len())
            .filter(keep)
            .map(|i| set.position[i])
            .collect(),
        velocity: (0..set.len())
            .filter(keep)
            .map(|i| set.velocity[i])
            .collect(),
        concentration: pick(&set.concentration),
        temperature: pick(&set.temperature),
        material: (0..set.len())
            .filter(keep)
            .map(|i| set.material[i])
            .collect(),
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
        v.iter().map(|q| q.to_array().map(f32::to_bits)).collect()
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
        let (a, b) = (
            solver.snapshot(&ctx).unwrap(),
            reference.snapshot(&ctx).unwrap(),
        );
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
    assert_eq!(
        solver.read_live_count(&ctx).unwrap(),
        setup.fluid.len() as u32
    );
    solver.advance_to(&ctx, 0.008).unwrap();
    assert_eq!(
        solver.read_live_count(&ctx).unwrap(),
        setup.fluid.len() as u32 - 1
    );
}

fn request(k: usize) -> AppendRequest {
    let k = k as f32;
    AppendRequest {
        position: [0.05 + 0.01 * k, 0.2, 0.1, 0.25 + 0.1 * k],
        velocity: [0.1 * k, -0.5, 0.0],
        material: (k as u32) % 2,
        temperature: 30.0 + k,
        concentration: 0.5 / (1.0 + k),
        ..Default::default()
    }
}

fn run_append(ctx: &GpuContext, pass: &AppendPass) {
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    pass.encode(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
}

#[test]
fn appended_particles_follow_the_live_ones_in_request_order() {
    let ctx = gpu();
    let setup = scene();
    let n = setup.fluid.len();
    let mut solver = GpuSolver::with_capacity(&ctx, &setup, n + 10).unwrap();
    solver.advance_to(&ctx, 0.004).unwrap();
    let before = solver.snapshot(&ctx).unwrap();
    let pass = AppendPass::new(&ctx, &solver, 8).unwrap();
    let requests: Vec<AppendRequest> = (0..4).map(request).collect();
    pass.write_requests(&ctx, &requests);
    run_append(&ctx, &pass);
    assert_eq!(solver.read_live_count(&ctx).unwrap(), n as u32 + 4);
    let c = pass.read_counters(&ctx).unwrap();
    assert_eq!(
        c,
        AppendCounters {
            base: n as u32,
            accepted: 4,
            appended_total: 4,
            dropped_total: 0
        }
    );
    let after = solver.snapshot(&ctx).unwrap();
    assert_eq!(after.position.len(), n + 4);
    // The live particles are untouched.
    assert_eq!(after.position[..n], before.position[..]);
    assert_eq!(after.velocity[..n], before.velocity[..]);
    assert_eq!(after.temperature[..n], before.temperature[..]);
    // The new ones hold their requests, in order.
    for (k, r) in requests.iter().enumerate() {
        let i = n + k;
        assert_eq!(after.position[i].to_array(), r.position, "request {k}");
        assert_eq!(after.velocity[i].truncate().to_array(), r.velocity);
        assert_eq!(after.material[i], r.material);
        assert_eq!(after.temperature[i], r.temperature);
        assert_eq!(after.concentration[i], r.concentration);
        assert_eq!(
            after.fields[i].x, 1000.0,
            "rest density until the next step"
        );
    }
    // Taken once: running the pass again appends nothing.
    run_append(&ctx, &pass);
    assert_eq!(solver.read_live_count(&ctx).unwrap(), n as u32 + 4);
    // The next steps simulate them (sorted in by the grid build).
    solver.advance_to(&ctx, 0.012).unwrap();
    assert_eq!(solver.particle_count(), n as u32 + 4);
    let s = solver.snapshot(&ctx).unwrap();
    assert_finite(&s);
    let w: f64 = s.position.iter().map(|p| p.w as f64).sum();
    let w0 = n as f64 + requests.iter().map(|r| r.position[3] as f64).sum::<f64>();
    assert!((w - w0).abs() < 1e-4, "Σw {w} vs {w0}");
}

#[test]
fn requests_beyond_the_capacity_are_dropped_and_counted() {
    let ctx = gpu();
    let setup = scene();
    let n = setup.fluid.len() as u32;
    let solver = GpuSolver::with_capacity(&ctx, &setup, n as usize + 3).unwrap();
    let pass = AppendPass::new(&ctx, &solver, 4).unwrap();
    pass.write_requests(&ctx, &(0..5).map(request).collect::<Vec<_>>());
    run_append(&ctx, &pass);
    assert_eq!(solver.read_live_count(&ctx).unwrap(), n + 3);
    let c = pass.read_counters(&ctx).unwrap();
    // 5 requests: one beyond the request buffer, one beyond the capacity.
    assert_eq!(
        (c.base, c.accepted, c.appended_total, c.dropped_total),
        (n, 3, 3, 2)
    );
    let s = solver.snapshot(&ctx).unwrap();
    assert_eq!(s.position[n as usize + 2].to_array(), request(2).position);
    // Full: everything more is dropped.
    pass.write_requests(&ctx, &[request(7), request(8)]);
    run_append(&ctx, &pass);
    let c = pass.read_counters(&ctx).unwrap();
    assert_eq!((c.accepted, c.appended_total, c.dropped_total), (0, 3, 4));
    assert_eq!(solver.read_live_count(&ctx).unwrap(), n + 3);
}

#[test]
fn an_attached_append_pass_takes_each_request_once() {
    let ctx = gpu();
    let setup = scene();
    let n = setup.fluid.len() as u32;
    let mut solver = GpuSolver::with_capacity(&ctx, &setup, n as usize + 8).unwrap();
    let pass = std::sync::Arc::new(AppendPass::new(&ctx, &solver, 8).unwrap());
    pass.write_requests(&ctx, &[request(0), request(1)]);
    solver.attach(pass.clone());
    solver.advance_to(&ctx, 0.012).unwrap();
    assert!(solver.last_state().step >= 3);
    assert_eq!(solver.read_live_count(&ctx).unwrap(), n + 2);
    assert_eq!(pass.read_counters(&ctx).unwrap().appended_total, 2);
    assert_finite(&solver.snapshot(&ctx).unwrap());
}
