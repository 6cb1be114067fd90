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

/// A block of 6×5×6 particles falling into a tank, with every term active: surface tension,
/// adhesion, a concentration gradient, two temperatures, a heated wall and an initial velocity.
fn scene() -> SolverSetup {
    scene_with("")
}

/// [`scene`] with `extra` lines in its `[simulation]` table.
fn scene_with(extra: &str) -> SolverSetup {
    let text = r#"
[simulation]
particle_spacing = 0.02
time_step = { max = 0.004 }
EXTRA

[[materials]]
name = "water"
adhesion = 0.5
diffusivity = 1e-3
heat_conductivity = 0.6

[[fluids]]
shape = { kind = "box", min = [0.02, 0.0, 0.02], max = [0.14, 0.1, 0.14] }
velocity = [0.3, 0.0, -0.2]
concentration = { kind = "linear", start = [0.02, 0.0, 0.02], end = [0.14, 0.0, 0.02], start_value = 0.0, end_value = 1.0 }
temperature = { kind = "checker", cell = 0.04, low = 10.0, high = 40.0 }

[[boundaries]]
kind = "container"
min = [0.0, 0.0, 0.0]
max = [0.2, 0.3, 0.2]
open_top = true
temperature = 60.0
heat_conductivity = 5.0
"#
    .replace("EXTRA", extra);
    let settings = parse_settings(&text, "gpu_vs_cpu.toml", "gpu_vs_cpu").unwrap();
    SolverSetup::from_settings(&settings)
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
    check_gpu_matches_cpu(&setup);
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
    let setup = setup.clone();
    let ctx = gpu();
    let mut cpu = CpuSolver::new(&setup);
    let mut gpu_solver = GpuSolver::new(&ctx, &setup).unwrap();
    let mut t = 0.0;
    for step in 0..5 {
        let stats = cpu.step(1.0);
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
    let snap = gpu_solver.snapshot(&ctx).unwrap();
    let map = matching(&snap, &cpu);
    let st = &cpu.state;
    // Scales for relative errors.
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
        worst.add("position", (x - st.x[ci]).length() / 1e-5);
        worst.add("velocity", (v - st.v[ci]).length() / v_scale);
        worst.add("density", (f.x - st.density[ci]).abs() / 1000.0);
        worst.add("pressure", (f.y - st.pressure[ci]).abs() / p_scale);
        worst.add(
            "concentration",
            (snap.concentration[gi] as f64 - st.c[ci]).abs(),
        );
        worst.add(
            "temperature",
            (snap.temperature[gi] as f64 - st.t[ci]).abs() / 30.0,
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
        "position" => 1.0,
        "velocity" | "pressure" => 2e-3,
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
    let moved =
        st.x.iter()
            .zip(&setup.fluid.position)
            .map(|(x, p)| (*x - p.as_dvec3()).length())
            .fold(0.0, f64::max);
    assert!(
        moved > 1e-3,
        "the fluid hardly moved ({moved} m): the test would not see errors"
    );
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
