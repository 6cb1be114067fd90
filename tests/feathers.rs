//! Stream feathers (dissertation ch. 6) on the CPU: flux decompositions, the SPH flux fields on
//! analytic concentration fields, and the RK4 tracer.

use glam::{DVec3, IVec3};
use sphlux::feathers::barbs::{barbs, BARB_LENGTH};
use sphlux::feathers::decompose::{
    decompose, diffusive_max, diffusive_mean, unified_max_concentration, FluxKind,
};
use sphlux::feathers::flux::{FluxSample, ParticleFluid};
use sphlux::feathers::trace::{trace, trace_field, StreamEnd, TraceSettings};

const S: f64 = 0.02;
const D: f64 = 1e-3;

/// A lattice block of particles (spacing S, h = 2 S, V = S³) with velocity and concentration
/// given per position.
fn block(
    half: IVec3,
    velocity: impl Fn(DVec3) -> DVec3,
    concentration: impl Fn(DVec3) -> f64,
) -> ParticleFluid {
    let mut p = Vec::new();
    for i in -half.x..=half.x {
        for j in -half.y..=half.y {
            for k in -half.z..=half.z {
                p.push(IVec3::new(i, j, k).as_dvec3() * S);
            }
        }
    }
    let v = p.iter().map(|&x| velocity(x)).collect();
    let c = p.iter().map(|&x| concentration(x)).collect();
    let n = p.len();
    ParticleFluid::new(p, v, c, vec![S * S * S; n], 2.0 * S, D)
}

fn random_samples() -> Vec<FluxSample> {
    // A small deterministic generator (no extra crates).
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..500)
        .map(|_| {
            let c = next();
            let v = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5);
            let j_d = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 0.1;
            FluxSample {
                concentration: c,
                velocity: v,
                advective: c * v,
                diffusive: j_d,
            }
        })
        .collect()
}

#[test]
fn every_decomposition_is_c_times_v_and_keeps_its_flux() {
    let v_max = 0.2;
    for s in random_samples() {
        for kind in FluxKind::ALL {
            let d = decompose(kind, &s, v_max);
            assert!(
                d.concentration.is_finite() && d.velocity.is_finite(),
                "{kind:?}"
            );
            assert!(d.concentration >= 0.0, "{kind:?}: c = {}", d.concentration);
            let want = match kind {
                // The air's decomposition is the advective one (its flux is its velocity).
                FluxKind::Advective | FluxKind::Air => s.advective,
                // Both diffusive decompositions carry exactly j_d.
                FluxKind::DiffusiveMean | FluxKind::DiffusiveMax => s.diffusive,
                // j_t = c (v_a + v_d^mean): j_a + j_d where the bound does not cut v_d.
                FluxKind::UnifiedMean => {
                    let m = diffusive_mean(s.diffusive, s.concentration, v_max);
                    s.advective + s.concentration * m.velocity
                }
                FluxKind::UnifiedMax => {
                    d.concentration * (s.velocity + diffusive_max(s.diffusive, v_max).velocity)
                }
            };
            assert!(
                (d.flux() - want).length() <= 1e-12 * (1.0 + want.length()),
                "{kind:?}: c v = {:?}, flux {want:?}",
                d.flux()
            );
        }
        // The mean diffusive velocity respects v_d^max; below it, j_t = j_a + j_d.
        let m = diffusive_mean(s.diffusive, s.concentration, v_max);
        assert!(m.velocity.length() <= v_max * (1.0 + 1e-12));
        if s.diffusive.length() / s.concentration < v_max {
            let t = decompose(FluxKind::UnifiedMean, &s, v_max).flux();
            assert!((t - (s.advective + s.diffusive)).length() < 1e-12);
        }
    }
}

#[test]
fn unified_max_concentration_is_c_when_both_parts_carry_c() {
    for s in random_samples() {
        let c = s.concentration;
        let v_d = diffusive_max(s.diffusive, 0.2).velocity;
        let v_m = s.velocity + v_d;
        let c_m = unified_max_concentration(c, s.velocity, c, v_d, v_m);
        assert!((c_m - c).abs() < 1e-12, "c_m {c_m} for c {c}");
        // And in general it lies between c_a and c_d (a weighted mean).
        let c_d = 0.3;
        let c_m = unified_max_concentration(c, s.velocity, c_d, v_d, v_m);
        assert!(c_m >= c.min(c_d) - 1e-12 && c_m <= c.max(c_d) + 1e-12);
    }
}

#[test]
fn sph_fluxes_of_a_uniform_flow_across_a_linear_gradient() {
    // v = (U, 0, 0), c = 0.5 + G y: j_a = c v, j_d = −D G ŷ inside the block.
    let (u, g) = (0.1, 2.0);
    let fluid = block(
        IVec3::new(10, 6, 6),
        |_| DVec3::new(u, 0.0, 0.0),
        |x| 0.5 + g * x.y,
    );
    let centre = DVec3::new(0.003, 0.002, -0.001);
    let f = fluid.sample(centre).expect("inside the fluid");
    // Corrected SPH (Shepard) reproduces constants exactly, linear fields to O(h²) off the
    // lattice points.
    assert!(
        (f.concentration - (0.5 + g * centre.y)).abs() < 1e-3,
        "{f:?}"
    );
    assert!((f.velocity - DVec3::new(u, 0.0, 0.0)).length() < 1e-12);
    let want_jd = DVec3::new(0.0, -D * g, 0.0);
    println!("j_d at the centre {:?}, analytic {want_jd:?}", f.diffusive);
    assert!((f.diffusive - want_jd).length() < 0.05 * want_jd.length());
    // Outside the block there is no fluid.
    assert!(fluid.sample(DVec3::new(1.0, 0.0, 0.0)).is_none());
    // Advective lines run straight along the flow, diffusive ones along −∇c.
    let settings = TraceSettings {
        step: 0.05,
        duration: 0.5,
        max_diffusive_speed: 0.05,
        stagnation_speed: 1e-6,
    };
    let seed = DVec3::new(-0.05, 0.0, 0.0);
    let (line, _) = trace(&fluid, FluxKind::Advective, seed, &settings);
    let end = line.last().unwrap().position;
    println!("advective: {} points, end {end:?}", line.len());
    assert!((end.x - seed.x - u * 0.5).abs() < 1e-9 && (end.y - seed.y).abs() < 1e-9);
    let (line, _) = trace(&fluid, FluxKind::DiffusiveMax, seed, &settings);
    let end = line.last().unwrap().position;
    let dir = (end - seed).normalize();
    println!("diffusive max: end {end:?}, direction {dir:?}");
    assert!(dir.dot(-DVec3::Y) > 0.995, "{dir:?}");
    // The total flux deviates from the diffusive one: barbs appear for ε below this.
    let t = decompose(FluxKind::UnifiedMean, &f, 0.05)
        .flux()
        .normalize();
    let deviation = 1.0 - t.dot(f.diffusive.normalize()).abs();
    assert!(deviation > 0.5, "{deviation}");
    // On an advective line, the diffusive barb is there at ε = 0.1 (the flow is perpendicular
    // to ∇c), points along −∇c, and has no advective partner; at ε = 1 nothing deviates enough.
    let (c_ref, v_max) = (1.0, 0.05);
    let (d, a) = barbs(
        FluxKind::Advective,
        f.advective,
        f.advective,
        f.diffusive,
        0.1,
        c_ref,
        v_max,
    );
    let d = d.expect("a diffusive barb where j_d ⊥ j_a");
    assert!(a.is_none());
    assert!(d.direction.dot(-DVec3::Y) > 0.99, "{d:?}");
    // Its length follows |j_d| = D G (in units of c_ref v_d^max).
    let want = BARB_LENGTH * D * g / (c_ref * v_max);
    assert!(
        (d.length - want).abs() < 0.05 * want,
        "{} vs {want}",
        d.length
    );
    assert_eq!(
        barbs(
            FluxKind::Advective,
            f.advective,
            f.advective,
            f.diffusive,
            1.0,
            c_ref,
            v_max
        ),
        (None, None)
    );
    // The unified flux (nearly along j_a here: |j_d| / |j_a| = 0.04) grows both barbs at a
    // small ε, and none along itself.
    let tf = t * decompose(FluxKind::UnifiedMean, &f, 0.05).flux().length();
    let (d, a) = barbs(
        FluxKind::UnifiedMean,
        tf,
        f.advective,
        f.diffusive,
        1e-4,
        c_ref,
        v_max,
    );
    assert!(d.is_some() && a.is_some(), "{d:?} {a:?}");
    let (d, a) = barbs(
        FluxKind::UnifiedMean,
        f.advective,
        f.advective,
        f.diffusive,
        1e-4,
        c_ref,
        v_max,
    );
    assert!(
        d.is_some() && a.is_none(),
        "no barb along the traced flux itself"
    );
}

#[test]
fn diffusive_lines_of_a_gaussian_blob_at_rest_run_radially() {
    let sigma = 0.06;
    let fluid = block(
        IVec3::splat(8),
        |_| DVec3::ZERO,
        |x| (-x.length_squared() / (2.0 * sigma * sigma)).exp(),
    );
    let settings = TraceSettings {
        step: 0.02,
        duration: 0.6,
        max_diffusive_speed: 0.1,
        stagnation_speed: 1e-9,
    };
    for seed in [
        DVec3::new(0.04, 0.0, 0.0),
        DVec3::new(0.0, -0.03, 0.03),
        DVec3::new(0.02, 0.03, -0.02),
    ] {
        let (line, end) = trace(&fluid, FluxKind::DiffusiveMean, seed, &settings);
        let last = line.last().unwrap().position;
        let angle = last
            .normalize()
            .dot(seed.normalize())
            .clamp(-1.0, 1.0)
            .acos();
        println!(
            "seed {seed:?}: {} points, ends {end:?} at {last:?}, {:.2}° off radial",
            line.len(),
            angle.to_degrees()
        );
        // v_d = D |∇c| / c = D r / σ²: about 0.01 m/s here.
        assert!(last.length() > seed.length() + 0.003, "moved outwards");
        assert!(angle.to_degrees() < 3.0);
    }
    // At rest, the advective flux stagnates at once.
    let (_, end) = trace(
        &fluid,
        FluxKind::Advective,
        DVec3::new(0.04, 0.0, 0.0),
        &settings,
    );
    assert_eq!(end, StreamEnd::Stagnated);
}

#[test]
fn rk4_closes_a_rigid_rotation() {
    // v = ω ẑ × x: one period at 200 steps returns to the seed.
    let omega = 2.0;
    let period = std::f64::consts::TAU / omega;
    let settings = TraceSettings {
        step: period / 200.0,
        duration: period,
        max_diffusive_speed: 1.0,
        stagnation_speed: 1e-12,
    };
    let seed = DVec3::new(0.3, 0.0, 0.1);
    let (line, end) = trace_field(
        |x| {
            Some(sphlux::feathers::decompose::Decomposed {
                concentration: 1.0,
                velocity: omega * DVec3::Z.cross(x),
            })
        },
        seed,
        &settings,
    );
    let last = line.last().unwrap().position;
    println!(
        "{} points, closing error {:.3e}",
        line.len(),
        (last - seed).length()
    );
    assert_eq!(end, StreamEnd::Duration);
    assert_eq!(line.len(), 201);
    assert!((last - seed).length() < 1e-6 * seed.length());
    // Every point stays on the circle.
    for p in &line {
        let r = p.position.truncate().length();
        assert!((r - 0.3).abs() < 1e-6 && (p.position.z - 0.1).abs() < 1e-15);
    }
}

#[test]
fn feather_settings_validate_and_seed_a_plane() {
    use sphlux::feathers::trace::seed_points;
    use sphlux::settings::{apply_override, Settings};
    let base = Settings::default();
    base.validate().unwrap();
    let s = apply_override(&base, "feathers.flux=diffusive_max").unwrap();
    assert_eq!(s.feathers.flux, FluxKind::DiffusiveMax);
    let s = apply_override(&s, "feathers.seeds.resolution=[4, 3]").unwrap();
    let e = apply_override(&s, "feathers.step=0")
        .unwrap_err()
        .to_string();
    assert!(e.contains("feathers.step"), "{e}");
    let e = apply_override(&s, "feathers.seeds.normal=[0, 0, 0]")
        .unwrap_err()
        .to_string();
    assert!(e.contains("feathers.seeds.normal"), "{e}");
    // 4 × 3 seeds on the plane through the centre, perpendicular to the normal, inside the
    // rectangle, spaced evenly.
    let mut plane = s.feathers.seeds.clone();
    plane.normal = [1.0, 1.0, 0.0];
    plane.size = [0.4, 0.3];
    let seeds = seed_points(&plane);
    assert_eq!(seeds.len(), 12);
    let n = DVec3::new(1.0, 1.0, 0.0).normalize();
    let c = DVec3::from(plane.center.map(|v| v as f64));
    for p in &seeds {
        assert!((*p - c).dot(n).abs() < 1e-12);
        assert!((*p - c).length() <= 0.5 * (0.4f64.hypot(0.3)) + 1e-12);
    }
    let centroid = seeds.iter().copied().sum::<DVec3>() / 12.0;
    assert!((centroid - c).length() < 1e-12);
    assert!(((seeds[1] - seeds[0]).length() - 0.1).abs() < 1e-6);
    assert!(((seeds[4] - seeds[0]).length() - 0.1).abs() < 1e-6);
}
