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
        // Offset lattice: the sums are integrals up to discretisation error.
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
