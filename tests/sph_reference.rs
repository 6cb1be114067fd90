//! The CPU reference solver and the kernels against analytic expectations.

use glam::DVec3;
use sphlux::settings::parse_settings;
use sphlux::sim::kernels::*;
use sphlux::sim::reference::CpuSolver;
use sphlux::sim::setup::SolverSetup;

#[test]
fn kernels_are_normalised_and_gradients_cancel_on_a_lattice() {
    // Lattice sums approximate the integrals: Σ W s³ → 1 and Σ ∇W s³ → 0 by symmetry.
    for (s, h) in [(0.01, 0.02), (0.01, 0.04), (0.005, 0.02)] {
        let n = (h / s) as i64 + 1;
        let (mut poly6, mut spiky) = (0.0, 0.0);
        for i in -n..=n {
            for j in -n..=n {
                for k in -n..=n {
                    let x = DVec3::new(i as f64, j as f64, k as f64) * s
                        + DVec3::new(0.3, 0.1, 0.2) * s;
                    poly6 += w_poly6(x.length_squared(), h) * s * s * s;
                    spiky += w_spiky(x.length(), h) * s * s * s;
                }
            }
        }
        // Offset lattice: the sums are integrals up to discretisation error (coarse lattices,
        // so only a sanity bound; the normalisation itself is tested by quadrature below).
        let poly6_err = (poly6 - 1.0).abs();
        let spiky_err = (spiky - 1.0).abs();
        assert!(poly6_err < 0.05, "poly6 Σ W s³ = {poly6} for s={s} h={h}");
        assert!(spiky_err < 0.1, "spiky Σ W s³ = {spiky} for s={s} h={h}");
        // On the centred lattice the gradient sum vanishes exactly.
        let mut g0 = DVec3::ZERO;
        for i in -n..=n {
            for j in -n..=n {
                for k in -n..=n {
                    let x = DVec3::new(i as f64, j as f64, k as f64) * s;
                    g0 += DVec3::from(grad_spiky(x.to_array(), x.length(), h));
                }
            }
        }
        assert!(g0.length() < 1e-6 * grad_spiky_norm(s, h), "Σ∇W = {g0}");
        // poly6's gradient is the derivative of poly6: central differences agree.
        let x = [0.3 * h, 0.2 * h, -0.1 * h];
        let e = 1e-7 * h;
        let g = grad_poly6(x, h);
        for k in 0..3 {
            let (mut a, mut b) = (x, x);
            a[k] += e;
            b[k] -= e;
            let r2 = |p: [f64; 3]| p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
            let fd = (w_poly6(r2(a), h) - w_poly6(r2(b), h)) / (2.0 * e);
            assert!(
                (fd - g[k]).abs() < 1e-4 * g[k].abs().max(1.0),
                "axis {k}: {fd} vs {}",
                g[k]
            );
        }
    }
    // Cohesion: repulsive close by (negative), attractive near the rest distance.
    assert!(
        w_cohesion(0.1, 1.0) < 0.0 && w_cohesion(0.75, 1.0) > 0.0 && w_cohesion(1.0, 1.0) == 0.0
    );
    assert!(w_adhesion(0.4, 1.0) == 0.0 && w_adhesion(0.75, 1.0) > 0.0);
}

/// ∫ f(r) 4π r² dr over [0, h] by Simpson's rule (2000 intervals: exact to ~1e-12 for these
/// polynomials).
fn radial_integral(f: impl Fn(f64) -> f64, h: f64) -> f64 {
    let n = 2000;
    let dr = h / n as f64;
    let g = |r: f64| 4.0 * std::f64::consts::PI * r * r * f(r);
    let mut sum = g(0.0) + g(h);
    for k in 1..n {
        sum += if k % 2 == 1 { 4.0 } else { 2.0 } * g(k as f64 * dr);
    }
    sum * dr / 3.0
}

#[test]
fn kernels_integrate_to_one_and_gradients_are_derivatives() {
    for h in [0.02, 0.04, 1.0] {
        let poly6 = radial_integral(|r| w_poly6(r * r, h), h);
        let spiky = radial_integral(|r| w_spiky(r, h), h);
        // Exact to quadrature error (measured 1 − 1e-9); a fine offset lattice (s = h/12) gives
        // the same within 1e-3 (measured 1e-5; the coarse lattices above differ by percents).
        let s = h / 12.0;
        let n = 13i64;
        let mut lattice = 0.0;
        for i in -n..=n {
            for j in -n..=n {
                for k in -n..=n {
                    let x =
                        (DVec3::new(i as f64, j as f64, k as f64) + DVec3::new(0.3, 0.1, 0.2)) * s;
                    lattice += w_poly6(x.length_squared(), h) * s * s * s;
                }
            }
        }
        eprintln!("h {h}: ∫ poly6 = {poly6:.9}, ∫ spiky = {spiky:.9}, fine lattice Σ poly6 s³ = {lattice:.5}");
        assert!((poly6 - 1.0).abs() < 1e-6, "∫ poly6 = {poly6}");
        assert!((spiky - 1.0).abs() < 1e-6, "∫ spiky = {spiky}");
        assert!(
            (lattice - 1.0).abs() < 1e-3,
            "fine lattice Σ poly6 = {lattice}"
        );
        // The spiky gradient is the derivative of the spiky kernel (central differences along
        // x_ij; the gradient with respect to x_i points along x_ij with slope dW/dr).
        for r in [0.1 * h, 0.5 * h, 0.9 * h] {
            let e = 1e-6 * h;
            let fd = (w_spiky(r + e, h) - w_spiky(r - e, h)) / (2.0 * e);
            let g = grad_spiky([r, 0.0, 0.0], r, h)[0];
            assert!(
                (g / fd - 1.0).abs() < 1e-6,
                "spiky ∇W {g} vs dW/dr {fd} at r = {r}"
            );
            assert!((grad_spiky_norm(r, h) / fd.abs() - 1.0).abs() < 1e-6);
        }
    }
}

#[test]
fn pcisph_delta_removes_the_density_error_of_the_prototype_particle() {
    // PCISPH's model (Solenthaler & Pajarola 2009): every particle of a full rest neighbourhood
    // gets the pressure p = δ ρ_err; the prototype particle i pushes each neighbour j away by
    // Δx_j = −Δt² a_ij with the solver's pressure acceleration between the pair,
    // a_ij = −s_g m (2 p / ρ0²) ∇W^spiky_ij (s_g the gradient correction), and i itself stays
    // (Σ_j ∇W_ij = 0). Then i's density, recomputed with poly6 by brute force, must fall by
    // ρ_err: δ is right when one update removes the error it was computed from (to first order).
    use sphlux::sim::setup::rest_volume;
    for (s, h) in [(0.02, 0.04), (0.01, 0.02), (0.01, 0.03)] {
        let setup = SolverSetup::from_settings(
            &parse_settings(
                &format!(
                    "[simulation]\nparticle_spacing = {s}\nsmoothing_ratio = {}\n",
                    h / s
                ),
                "delta.toml",
                "delta",
            )
            .unwrap(),
        );
        let p = &setup.params;
        assert!((p.h / h - 1.0).abs() < 1e-6);
        let (s, h) = (p.spacing, p.h);
        let (rho0, dt) = (1000.0, 1e-3);
        let v = rest_volume(s, h);
        let m = rho0 * v;
        let s_g = p.pressure_gradient_scale();
        let rho_err = 1e-4 * rho0;
        let delta = p.pcisph_delta_dt2() / (dt * dt);
        let pressure = delta * rho_err;
        let n = (h / s).ceil() as i64 + 1;
        let mut density = 0.0;
        for i in -n..=n {
            for j in -n..=n {
                for k in -n..=n {
                    let xj = DVec3::new(i as f64, j as f64, k as f64) * s;
                    let xij = -xj;
                    let grad = DVec3::from(grad_spiky(xij.to_array(), xij.length(), h));
                    let a_ij = -s_g * m * (2.0 * pressure / (rho0 * rho0)) * grad;
                    let moved = xj - dt * dt * a_ij;
                    density += m * w_poly6(moved.length_squared(), h);
                }
            }
        }
        let change = density - rho0;
        eprintln!(
            "s {s} h {h}: δΔt² {:.4e}, one update changes the density by {:.5} ρ_err",
            p.pcisph_delta_dt2(),
            change / rho_err
        );
        assert!(
            (change / rho_err + 1.0).abs() < 2e-3,
            "δ removes {:.4} of the density error",
            -change / rho_err
        );
        // The CPU reference uses the same δ.
        let cpu = CpuSolver::new(&setup);
        assert_eq!(cpu.pcisph_delta_dt2(0), p.pcisph_delta_dt2());
    }
}

fn tank(extra: &str) -> SolverSetup {
    let text = format!(
        "[simulation]\nparticle_spacing = 0.02\n{extra}\n[[fluids]]\nshape = {{ kind = \"box\", min = [0, 0, 0], max = [0.2, 0.2, 0.2] }}\n\n[[boundaries]]\nkind = \"container\"\nmin = [0, 0, 0]\nmax = [0.2, 0.3, 0.2]\nopen_top = true\n"
    );
    SolverSetup::from_settings(&parse_settings(&text, "tank.toml", "tank").unwrap())
}

#[test]
fn container_boundary_sampling_fills_the_kernel_support() {
    // Tank 0.2 × 0.3 × 0.2 m at s = 0.02 (h = 2s): two layers outside every wall but the open top.
    let setup = tank("");
    let (nx, ny, nz, layers) = (10, 15, 10, 2);
    let all = (nx + 2 * layers) * (ny + 2 * layers) * (nz + 2 * layers);
    let inside = nx * ny * nz;
    let lid = (nx + 2 * layers) * (nz + 2 * layers) * layers;
    assert_eq!(setup.boundary.position.len(), all - inside - lid);
    // Volumes are positive and never above the rest volume.
    let v = setup.params.rest_volume();
    assert!(setup
        .boundary
        .volume
        .iter()
        .all(|&b| b > 0.0 && b as f64 <= v * 1.000001));
}

#[test]
fn a_lattice_block_in_a_lattice_tank_starts_at_rest_density() {
    // The rest volume is calibrated on the rest lattice and the walls continue that lattice, so
    // every particle below the free surface has ρ = ρ0 before anything moves.
    let setup = tank("");
    let mut solver = CpuSolver::new(&setup);
    solver.step(1e-9);
    let st = &solver.state;
    let h = setup.params.h;
    let mut checked = 0;
    for i in 0..st.x.len() {
        if st.x[i].y < 0.2 - h {
            let e = st.density[i] / 1000.0 - 1.0;
            assert!(
                e.abs() < 1e-3,
                "particle {i} at {:?}: density error {e}",
                st.x[i]
            );
            checked += 1;
        }
    }
    assert!(checked > 500);
}

fn setup_of(text: &str) -> SolverSetup {
    SolverSetup::from_settings(&parse_settings(text, "body.toml", "body").unwrap())
}

/// One particle at (0.2, 0, 0), spacing 0.01, gravity off, `extra` in `[simulation]`.
fn lone_particle(extra: &str, velocity: [f64; 3]) -> SolverSetup {
    setup_of(&format!(
        "[simulation]\nparticle_spacing = 0.01\ngravity = [0, 0, 0]\n{extra}\n\n[[fluids]]\n\
         shape = {{ kind = \"box\", min = [0.195, -0.005, -0.005], max = [0.205, 0.005, 0.005] }}\n\
         velocity = [{}, {}, {}]\n",
        velocity[0], velocity[1], velocity[2]
    ))
}

#[test]
fn a_lone_particle_falls_towards_the_centre_of_gravity_with_the_softened_acceleration() {
    let (g, eps) = (0.05, 0.05);
    let setup = lone_particle(
        &format!("central_gravity = {{ center = [0, 0, 0], strength = {g}, softening = {eps} }}"),
        [0.0; 3],
    );
    assert_eq!(setup.fluid.len(), 1);
    let x0 = setup.fluid.position[0].as_dvec3();
    let mut solver = CpuSolver::new(&setup);
    let stats = solver.step(1.0);
    let a = solver.state.v[0] / stats.dt;
    // a = −G x / (|x|² + ε²)^{3/2}: pointing at the centre (G and ε as the f32 settings
    // give them).
    let cg = setup.params.body.central.unwrap();
    assert_eq!(
        (cg.strength, cg.softening),
        (g as f32 as f64, eps as f32 as f64)
    );
    let (g, eps) = (cg.strength, cg.softening);
    let r = x0.length();
    let expected = g * r / (r * r + eps * eps).powf(1.5);
    assert!(
        (a.length() - expected).abs() < 1e-9 * expected,
        "|a| = {} expected {expected}",
        a.length()
    );
    assert!(a.normalize().dot(-x0.normalize()) > 1.0 - 1e-12, "a = {a}");
}

#[test]
fn a_lone_particle_keeps_its_circular_orbit() {
    let (g, eps, r) = (0.05f64, 0.05f64, 0.2f64);
    // Circular speed v = √(G r² / (r² + ε²)^{3/2}), tangential (+z at +x: clockwise from +y).
    let v = (g * r * r / (r * r + eps * eps).powf(1.5)).sqrt();
    let setup = lone_particle(
        &format!("central_gravity = {{ center = [0, 0, 0], strength = {g}, softening = {eps} }}"),
        [0.0, 0.0, v],
    );
    let mut solver = CpuSolver::new(&setup);
    let period = 2.0 * std::f64::consts::PI * r / v;
    let (mut worst, mut angle) = (0.0f64, 0.0f64);
    let mut last = solver.state.x[0];
    while solver.state.time < period {
        let stats = solver.step(1.0);
        assert_eq!(stats.clamped, 0, "the orbit left the domain");
        let x = solver.state.x[0];
        worst = worst.max((x.length() / r - 1.0).abs());
        angle += last.cross(x).y.atan2(last.dot(x));
        last = x;
    }
    assert!(worst < 0.01, "the orbit's radius drifted by {worst:.3e}");
    // One period later the particle went once around (clockwise about +y, so the angle is
    // negative), within the phase error of the integration.
    assert!(
        (angle / (-2.0 * std::f64::consts::PI) - 1.0).abs() < 0.02,
        "angle swept {angle}"
    );
}

#[test]
fn a_stirred_blob_gains_angular_momentum_about_the_axis() {
    // A resting cube centred on the stirrer's axis, no gravity: internal forces are mirror
    // symmetric at the start, so the first step's angular momentum about the axis is the
    // stirrer's torque times Δt.
    let setup = setup_of(
        "[simulation]\nparticle_spacing = 0.02\ngravity = [0, 0, 0]\n\
         stirrer = { center = [0.1, 0, 0.1], axis = [0, 2, 0], radius = 0.15, strength = 2.0 }\n\n\
         [[fluids]]\nshape = { kind = \"box\", min = [0, 0, 0], max = [0.2, 0.2, 0.2] }\n",
    );
    let n = setup.fluid.len();
    assert_eq!(n, 1000);
    let body = setup.params.body;
    let s = body.stirrer.unwrap();
    assert_eq!(s.axis, DVec3::Y, "the axis is normalised");
    let mut solver = CpuSolver::new(&setup);
    let l_y = |st: &sphlux::sim::reference::CpuState| -> f64 {
        (0..st.x.len())
            .map(|i| (st.x[i] - s.center).cross(st.v[i]).y)
            .sum()
    };
    let torque: f64 = setup
        .fluid
        .position
        .iter()
        .map(|p| {
            let x = p.as_dvec3();
            (x - s.center).cross(body.acceleration(x)).y
        })
        .sum();
    assert!(torque > 0.0);
    let stats = solver.step(1.0);
    let l1 = l_y(&solver.state);
    assert!(
        (l1 / (torque * stats.dt) - 1.0).abs() < 0.01,
        "L_y = {l1} after one step, torque·Δt = {}",
        torque * stats.dt
    );
    // It keeps spinning up, counter-clockwise seen from +y.
    let mut last = l1;
    for _ in 0..5 {
        solver.step(1.0);
        let l = l_y(&solver.state);
        assert!(l > last, "L_y fell from {last} to {l}");
        last = l;
    }
    // No particle on the axis or outside the cylinder is pushed: the force field itself.
    assert_eq!(
        body.acceleration(s.center + DVec3::new(0.0, 0.3, 0.0)),
        DVec3::ZERO
    );
    assert_eq!(
        body.acceleration(s.center + DVec3::new(0.2, 0.0, 0.0)),
        DVec3::ZERO
    );
    let a = body.acceleration(s.center + DVec3::new(0.5 * s.radius, 0.07, 0.0));
    assert!(
        (a - DVec3::new(0.0, 0.0, -s.strength)).length() < 1e-12,
        "a = {a}"
    );
}

#[test]
fn the_dye_source_sets_the_concentration_inside_its_sphere_only() {
    let (c, r, value) = (DVec3::new(0.1, 0.1, 0.1), 0.05, 0.8);
    let setup = setup_of(&format!(
        "[simulation]\nparticle_spacing = 0.02\n\
         dye_source = {{ center = [{}, {}, {}], radius = {r}, value = {value} }}\n\n\
         [[fluids]]\nshape = {{ kind = \"box\", min = [0, 0, 0], max = [0.2, 0.2, 0.2] }}\n\
         concentration = {{ kind = \"constant\", value = 0.25 }}\n\n\
         [[boundaries]]\nkind = \"container\"\nmin = [0, 0, 0]\nmax = [0.2, 0.3, 0.2]\nopen_top = true\n",
        c.x, c.y, c.z
    ));
    let mut solver = CpuSolver::new(&setup);
    solver.step(1.0);
    let st = &solver.state;
    let (mut inside, mut outside) = (0, 0);
    for i in 0..st.x.len() {
        if (st.x[i] - c).length() < r {
            assert_eq!(
                st.c[i], value as f32 as f64,
                "particle {i} at {} inside the source",
                st.x[i]
            );
            inside += 1;
        } else {
            // A uniform field does not diffuse: outside, c is as it started.
            assert_eq!(
                st.c[i], 0.25f32 as f64,
                "particle {i} at {} outside",
                st.x[i]
            );
            outside += 1;
        }
    }
    assert!(
        inside > 30 && outside > 500,
        "{inside} inside, {outside} outside"
    );
}
