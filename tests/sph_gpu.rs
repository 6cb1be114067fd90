//! The GPU solver against the CPU reference on a few hundred particles, and its run-to-run
//! determinism.

use sphlux::gpu::GpuContext;
use sphlux::settings::parse_settings;
use sphlux::sim::gpu::{GpuSolver, Snapshot};
use sphlux::sim::reference::CpuSolver;
use sphlux::sim::setup::SolverSetup;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

/// A block of 6×5×6 particles of two materials (halves of different viscosity, diffusivity and
/// conductivity) falling into a tank, with every term active: surface tension, adhesion, a
/// checker board of dye and of temperature that really diffuse during the compared steps (the
/// conductivities are large, so that heat moves kelvins in five steps), a heated wall and an
/// initial velocity.
fn scene() -> SolverSetup {
    scene_with("")
}

/// [`scene`] with `extra` lines in its `[simulation]` table.
fn scene_with(extra: &str) -> SolverSetup {
    scene_of(extra, "time_step = { max = 0.004 }", [0.3, 0.0, -0.2], 0.0)
}

/// [`scene`] with `extra` lines and a `time_step` line in `[simulation]`, the block's
/// initial `velocity`, and the block `lift` metres above the floor.
fn scene_of(extra: &str, time_step: &str, velocity: [f64; 3], lift: f64) -> SolverSetup {
    let text = r#"
[simulation]
particle_spacing = 0.02
TIME_STEP
EXTRA

[[materials]]
name = "a"
adhesion = 0.5
viscosity = 1e-3
diffusivity = 2e-3
heat_conductivity = 400.0
heat_capacity = 1000.0

[[materials]]
name = "b"
adhesion = 0.5
viscosity = 4e-4
diffusivity = 5e-4
heat_conductivity = 1600.0
heat_capacity = 1000.0

[[fluids]]
material = "a"
shape = { kind = "box", min = [0.02, Y0, 0.02], max = [0.08, Y1, 0.14] }
velocity = VELOCITY
concentration = { kind = "checker", cell = 0.06, low = 0.0, high = 1.0 }
temperature = { kind = "checker", cell = 0.04, low = 10.0, high = 40.0 }

[[fluids]]
material = "b"
shape = { kind = "box", min = [0.08, Y0, 0.02], max = [0.14, Y1, 0.14] }
velocity = VELOCITY
concentration = { kind = "checker", cell = 0.06, low = 0.0, high = 1.0 }
temperature = { kind = "checker", cell = 0.04, low = 10.0, high = 40.0 }

[[boundaries]]
kind = "container"
min = [0.0, 0.0, 0.0]
max = [0.2, 0.3, 0.2]
open_top = true
temperature = 60.0
heat_conductivity = 5.0
"#
    .replace("TIME_STEP", time_step)
    .replace("EXTRA", extra)
    .replace("VELOCITY", &format!("{velocity:?}"))
    .replace("Y0", &format!("{lift:?}"))
    .replace("Y1", &format!("{:?}", lift + 0.1));
    let settings = parse_settings(&text, "gpu_vs_cpu.toml", "gpu_vs_cpu").unwrap();
    SolverSetup::from_settings(&settings)
}

/// Which limit sets the time step of every compared step.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Binding {
    DtMax,
    /// λv h / v_max (Eq. 2.13).
    Velocity,
    /// λa √(h / a_max) (Eq. 2.13).
    Acceleration,
}

/// For each GPU particle (cell order) the CPU particle nearest to it.
fn matching(gpu: &Snapshot, cpu: &CpuSolver) -> Vec<usize> {
    gpu.position
        .iter()
        .map(|p| {
            let p = p.truncate().as_dvec3();
            let (k, d) = cpu
                .state
                .x
                .iter()
                .enumerate()
                .map(|(k, x)| (k, (*x - p).length()))
                .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
            assert!(d < 1e-3, "no CPU particle near GPU particle at {p}");
            k
        })
        .collect()
}

struct MaxErr(f64, String, std::collections::BTreeMap<String, f64>);
impl MaxErr {
    fn add(&mut self, what: &str, err: f64) {
        let e = self.2.entry(what.to_string()).or_insert(0.0);
        *e = e.max(err);
        if err > self.0 || err.is_nan() {
            self.0 = err;
            self.1 = what.to_string();
        }
    }
}

#[test]
fn gpu_step_matches_cpu_reference() {
    let setup = scene();
    assert!((150..500).contains(&setup.fluid.len()));
    assert!(setup.fluid.material.contains(&0) && setup.fluid.material.contains(&1));
    check_gpu_matches_cpu_bound_by(&setup, Binding::DtMax);
    // δ as the GPU uses it is the solver's (tested against PCISPH's model in sph_reference).
    let ctx = gpu();
    let solver = GpuSolver::new(&ctx, &setup).unwrap();
    assert_eq!(
        solver.pcisph_delta_dt2(),
        setup.params.pcisph_delta_dt2() as f32
    );
}

#[test]
fn gpu_matches_cpu_where_the_velocity_limit_binds() {
    // 3 m/s upwards (out of the open tank, no wall hit in five steps): λv h / v = 5.3 ms,
    // under the 20 ms cap.
    let setup = scene_of("", "time_step = { max = 0.02 }", [0.3, 3.0, -0.2], 0.0);
    check_gpu_matches_cpu_bound_by(&setup, Binding::Velocity);
}

#[test]
fn gpu_matches_cpu_where_the_acceleration_limit_binds() {
    // Slow fluid falling freely (4 cm above the floor) and a 20 ms cap: λa √(h / a_max) =
    // 16 ms at a_max = g, less where surface tension adds to a_max.
    let setup = scene_of("", "time_step = { max = 0.02 }", [0.3, 0.0, -0.2], 0.04);
    check_gpu_matches_cpu_bound_by(&setup, Binding::Acceleration);
}

#[test]
fn gpu_matches_cpu_under_central_gravity() {
    // Gravity off, a centre of gravity beside the falling block.
    let setup = scene_with(
        "gravity = [0, 0, 0]\n\
         central_gravity = { center = [0.1, 0.05, 0.1], strength = 0.05, softening = 0.05 }",
    );
    assert!(setup.params.body.central.is_some());
    check_gpu_matches_cpu(&setup);
}

#[test]
fn gpu_matches_cpu_with_a_stirrer() {
    let setup = scene_with(
        "stirrer = { center = [0.1, 0, 0.1], axis = [0, 1, 0.2], radius = 0.09, strength = 4.0 }",
    );
    assert!(setup.params.body.stirrer.is_some());
    check_gpu_matches_cpu(&setup);
}

#[test]
fn gpu_matches_cpu_with_a_dye_source() {
    // The sphere cuts through the block (its concentration runs from 0 to 1 along x) and the
    // falling block moves through it.
    let setup =
        scene_with("dye_source = { center = [0.1, 0.06, 0.08], radius = 0.04, value = 0.6 }");
    let d = setup.params.body.dye.unwrap();
    let inside = |p: &glam::Vec3| (p.as_dvec3() - d.center).length() < d.radius;
    let n_in = setup.fluid.position.iter().filter(|p| inside(p)).count();
    assert!(
        n_in > 10 && n_in < setup.fluid.len() / 2,
        "{n_in} start inside"
    );
    check_gpu_matches_cpu(&setup);
    // On the GPU too: after a step every particle inside holds the value.
    let ctx = gpu();
    let mut s = GpuSolver::new(&ctx, &setup).unwrap();
    s.advance_to(&ctx, 0.004).unwrap();
    let snap = s.snapshot(&ctx).unwrap();
    let mut held = 0;
    for (p, c) in snap.position.iter().zip(&snap.concentration) {
        if inside(&p.truncate()) {
            assert_eq!(*c, 0.6f32, "particle at {p} inside the source");
            held += 1;
        }
    }
    assert!(held > 10);
}

#[test]
fn a_lone_particle_on_the_gpu_falls_towards_the_centre_of_gravity() {
    let text = "[simulation]\nparticle_spacing = 0.01\ngravity = [0, 0, 0]\n\
                central_gravity = { center = [0, 0.1, 0], strength = 0.05, softening = 0.05 }\n\n\
                [[fluids]]\nshape = { kind = \"box\", min = [0.195, -0.005, -0.005], max = [0.205, 0.005, 0.005] }\n";
    let setup = SolverSetup::from_settings(&parse_settings(text, "lone.toml", "lone").unwrap());
    assert_eq!(setup.fluid.len(), 1);
    let ctx = gpu();
    let mut s = GpuSolver::new(&ctx, &setup).unwrap();
    let stats = s.advance_to(&ctx, 0.004).unwrap();
    assert_eq!(stats.steps, 1);
    let snap = s.snapshot(&ctx).unwrap();
    let a = snap.velocity[0].truncate().as_dvec3() / stats.last_dt as f64;
    let g = setup.params.body.central.unwrap();
    let d = setup.fluid.position[0].as_dvec3() - g.center;
    let expected = -g.strength / (d.length_squared() + g.softening * g.softening).powf(1.5) * d;
    assert!(
        (a - expected).length() < 1e-5 * expected.length(),
        "a = {a}, expected {expected}"
    );
}

fn check_gpu_matches_cpu(setup: &SolverSetup) {
    check_gpu_matches_cpu_bound_by(setup, Binding::DtMax);
}

/// Five steps on the GPU and on the CPU reference, the CPU's time steps checked against Eq.
/// 2.13 by hand with the dissertation's λv = 0.4, λa = 0.25 (`binding` says which limit must
/// set them), then every field compared relative to how much it changed since t = 0.
fn check_gpu_matches_cpu_bound_by(setup: &SolverSetup, binding: Binding) {
    let setup = setup.clone();
    let ctx = gpu();
    let mut cpu = CpuSolver::new(&setup);
    let mut gpu_solver = GpuSolver::new(&ctx, &setup).unwrap();
    let mut t = 0.0;
    let h = setup.params.h;
    let mut bound_steps = 0;
    for step in 0..5 {
        let v_max = cpu.state.v.iter().map(|v| v.length()).fold(0.0, f64::max);
        let limits = [
            (Binding::DtMax, setup.params.dt_max * cpu.state.dt_scale),
            (Binding::Velocity, 0.4 * h / v_max),
            (Binding::Acceleration, 0.25 * (h / cpu.state.a_max).sqrt()),
        ];
        let (bound, dt) = limits
            .into_iter()
            .fold((Binding::DtMax, f64::INFINITY), |a, b| {
                if b.1 < a.1 {
                    b
                } else {
                    a
                }
            });
        bound_steps += (bound == binding) as u32;
        let stats = cpu.step(1.0);
        // The second of time left is spread over whole steps.
        let spread = 1.0 / (1.0 / dt - 1e-3).ceil();
        assert!(
            (stats.dt / spread - 1.0).abs() < 1e-9,
            "step {step}: CPU Δt {} vs Eq. 2.13 {spread}",
            stats.dt
        );
        t += stats.dt;
        let g = gpu_solver.advance_to(&ctx, t as f32).unwrap();
        assert_eq!(g.steps, 1, "GPU took {} steps to reach t = {t}", g.steps);
        assert_eq!(
            g.iterations, stats.iterations,
            "PCISPH iterations at step {step}: GPU {} CPU {}",
            g.iterations, stats.iterations
        );
        assert!((g.last_dt as f64 - stats.dt).abs() < 1e-6 * stats.dt);
    }
    // The named limit sets most steps (Δt_max × the adaptive scale may take over once a large
    // step compressed the fluid).
    assert!(bound_steps >= 3, "{binding:?} set {bound_steps} of 5 steps");
    let snap = gpu_solver.snapshot(&ctx).unwrap();
    let map = matching(&snap, &cpu);
    let st = &cpu.state;
    // Scales for relative errors: how much each transported field changed since t = 0 (so that
    // switching a transport term off, or changing its mean, is an error of order 1).
    // (The CPU keeps the setup's particle order.)
    let change = |now: &[f64], then: &[f32]| {
        now.iter()
            .zip(then)
            .map(|(a, &b)| (a - b as f64).abs())
            .fold(0.0, f64::max)
    };
    let c_change = change(&st.c, &setup.fluid.concentration);
    let t_change = change(&st.t, &setup.fluid.temperature);
    eprintln!(
        "largest change in 5 steps: concentration {c_change:.3e}, temperature {t_change:.3e} K"
    );
    assert!(c_change > 0.01, "the dye hardly diffused: {c_change}");
    assert!(t_change > 1.0, "heat hardly flowed: {t_change} K");
    let moved =
        st.x.iter()
            .zip(&setup.fluid.position)
            .map(|(x, p)| (*x - p.as_dvec3()).length())
            .fold(0.0, f64::max);
    // Positions are compared relative to the largest displacement.
    assert!(
        moved > 1e-3,
        "the fluid hardly moved ({moved} m): the test would not see errors"
    );
    let v_scale = st.v.iter().map(|v| v.length()).fold(0.0, f64::max);
    let p_scale = st.pressure.iter().fold(1.0, |a: f64, &b| a.max(b));
    let jd_scale = st.jd.iter().map(|v| v.length()).fold(1e-12, f64::max);
    let a_scale = st.area.iter().fold(1e-12, |a: f64, &b| a.max(b));
    let mut worst = MaxErr(0.0, String::new(), Default::default());
    let mut flag_mismatch = 0;
    for (gi, &ci) in map.iter().enumerate() {
        let x = snap.position[gi].truncate().as_dvec3();
        let v = snap.velocity[gi].truncate().as_dvec3();
        let f = snap.fields[gi].as_dvec4();
        let jd = snap.jd[gi].truncate().as_dvec3();
        // Positions in units of 10 µm (0.05 % of the spacing).
        worst.add("position", (x - st.x[ci]).length() / moved);
        worst.add("velocity", (v - st.v[ci]).length() / v_scale);
        worst.add("density", (f.x - st.density[ci]).abs() / 1000.0);
        worst.add("pressure", (f.y - st.pressure[ci]).abs() / p_scale);
        worst.add(
            "concentration",
            (snap.concentration[gi] as f64 - st.c[ci]).abs() / c_change,
        );
        worst.add(
            "temperature",
            (snap.temperature[gi] as f64 - st.t[ci]).abs() / t_change,
        );
        worst.add("j_d", (jd - st.jd[ci]).length() / jd_scale);
        worst.add("area", (snap.jd[gi].w as f64 - st.area[ci]).abs() / a_scale);
        assert_eq!(snap.material[gi], st.material[ci]);
        assert_eq!(snap.position[gi].w as f64, st.w[ci]);
        if (f.w > 0.5) != st.surface[ci] {
            flag_mismatch += 1;
        }
    }
    eprintln!(
        "largest relative GPU–CPU differences after 5 steps: {:?}",
        worst.2
    );
    // f32 against f64: PCISPH turns the ~1e-7 rounding of the number density into pressure
    // differences of a few 1e-4 relative, which move particles by micrometres per step.
    let tolerance = |what: &str| match what {
        "velocity" | "position" => 2e-3,
        // Measured 4e-4 to 1.8e-3 (relative to the largest pressure, small in free fall).
        "pressure" => 5e-3,
        _ => 1e-3,
    };
    for (what, err) in &worst.2 {
        assert!(
            *err < tolerance(what),
            "GPU and CPU differ in {what}: {err:.3e} (tolerance {:.0e})",
            tolerance(what)
        );
    }
    assert!(flag_mismatch <= 2, "{flag_mismatch} surface flags differ");
}

#[test]
fn two_gpu_runs_are_bit_identical() {
    let ctx = gpu();
    let setup = scene();
    let run = || {
        let mut s = GpuSolver::new(&ctx, &setup).unwrap();
        s.advance_to(&ctx, 0.1).unwrap();
        s.snapshot(&ctx).unwrap()
    };
    let (a, b) = (run(), run());
    // Spare capacity (room for particles added later) changes nothing either.
    let c = {
        let mut s = GpuSolver::with_capacity(&ctx, &setup, 2 * setup.fluid.len()).unwrap();
        s.advance_to(&ctx, 0.1).unwrap();
        s.snapshot(&ctx).unwrap()
    };
    let bits = |s: &Snapshot| -> Vec<u32> {
        s.position
            .iter()
            .chain(&s.velocity)
            .chain(&s.fields)
            .flat_map(|v| v.to_array().map(f32::to_bits))
            .chain(
                s.concentration
                    .iter()
                    .chain(&s.temperature)
                    .map(|x| x.to_bits()),
            )
            .collect()
    };
    assert!(bits(&a) == bits(&b), "two runs of the same scene differ");
    assert!(bits(&a) == bits(&c), "a run with spare capacity differs");
    // And the state did change.
    assert!(a.velocity.iter().any(|v| v.length() > 0.1));
}

#[test]
fn empty_and_single_particle_scenes_step_and_read_back() {
    // Issue 15: a readback of zero elements (or of one, whose bytes need not be aligned for a
    // vec4) must not panic; the counts come from the live count on the GPU.
    let ctx = gpu();
    let mut empty = scene();
    empty.fluid = Default::default();
    let lone = {
        let text = "[simulation]\nparticle_spacing = 0.01\n\n[[fluids]]\n\
                    shape = { kind = \"box\", min = [0.195, -0.005, -0.005], max = [0.205, 0.005, 0.005] }\n";
        SolverSetup::from_settings(&parse_settings(text, "lone.toml", "lone").unwrap())
    };
    assert_eq!(lone.fluid.len(), 1);
    for (setup, n) in [(&empty, 0), (&lone, 1)] {
        let mut s = GpuSolver::new(&ctx, setup).unwrap();
        assert_eq!(s.particle_count(), n);
        let stats = s.advance_to(&ctx, 0.01).unwrap();
        assert!(stats.steps >= 1, "{n} particles: no step taken");
        assert_eq!(stats.time, 0.01);
        assert_eq!(s.particle_count(), n);
        let snap = s.snapshot(&ctx).unwrap();
        assert_eq!(snap.len(), n as usize);
        assert_eq!(snap.fields.len(), n as usize);
        assert_eq!(snap.jd.len(), n as usize);
        assert_eq!(snap.temperature.len(), n as usize);
        let flux = s.flux_snapshot(&ctx).unwrap();
        assert_eq!(flux.position.len(), n as usize);
        assert_eq!(flux.jd.len(), n as usize);
        // The window's path: the asynchronous readback's bytes.
        let bytes: Vec<u8> = sphlux::gpu::read_buffers(&ctx, &s.state_sources())
            .unwrap()
            .concat();
        assert_eq!(s.accept_state(&bytes).unwrap().time, 0.01);
        assert_eq!(s.particle_count(), n);
    }
}

#[test]
fn every_pass_follows_the_live_count_on_the_gpu() {
    // A GPU-side change of the count (here written directly, as a later pass would) is
    // followed without telling the CPU: the first half steps, the rest stays untouched.
    let ctx = gpu();
    let setup = scene();
    let n = setup.fluid.len() as u32;
    let half = n / 2;
    let mut s = GpuSolver::with_capacity(&ctx, &setup, 2 * n as usize).unwrap();
    ctx.queue.write_buffer(
        &s.particles.live,
        0,
        bytemuck::cast_slice(&[half, 2 * n, 0, 0]),
    );
    let stats = s.advance_to(&ctx, 0.02).unwrap();
    assert!(stats.steps >= 2);
    assert_eq!(s.particle_count(), half, "the count as last read back");
    let snap = s.snapshot(&ctx).unwrap();
    assert_eq!(snap.len(), half as usize);
    assert!(
        snap.velocity.iter().all(|v| v.length() > 0.05),
        "the live half moved"
    );
    let bytes = sphlux::gpu::read_buffer(&ctx, &s.particles.position, n as u64 * 16).unwrap();
    let all: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes);
    for (k, p) in all.iter().enumerate().skip(half as usize) {
        assert_eq!(
            [p[0], p[1], p[2]],
            setup.fluid.position[k].to_array(),
            "particle {k} beyond the live count was stepped"
        );
    }
}
