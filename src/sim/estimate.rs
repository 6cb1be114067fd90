//! Particle counts of a scene estimated from its settings alone, before anything is sampled:
//! upper bounds that the size guard ([`super::gpu::guard`]) and the set-up's progress lines use.

use std::f64::consts::PI;

use glam::{DVec3, Vec3};

use crate::settings::{Boundary, Settings, Shape};

/// Scenes with at least this many particles log each set-up stage.
pub const LARGE_SCENE: usize = 100_000;

/// Lattice points `lo + s(i + ½)` per axis inside [lo, hi], as `scene::sample_particles`
/// counts them.
pub(crate) fn lattice_counts(lo: Vec3, hi: Vec3, s: f32) -> [u64; 3] {
    let n = ((hi - lo) / s + 1e-3).floor().max(Vec3::ZERO);
    [n.x as u64, n.y as u64, n.z as u64]
}

pub(crate) fn product(n: [u64; 3]) -> u64 {
    n[0].saturating_mul(n[1]).saturating_mul(n[2])
}

/// Upper bound on the fluid particles `scene::sample_particles` makes: each block's lattice
/// points (a sphere's share π/6 of its box, with one layer of slack), before overlaps and
/// obstacles remove any.
pub fn estimate_fluid_count(settings: &Settings) -> u64 {
    let s = settings.simulation.particle_spacing;
    settings
        .fluids
        .iter()
        .map(|f| match f.shape {
            Shape::Box { min, max } => product(lattice_counts(min.into(), max.into(), s)),
            Shape::Sphere { radius, .. } => {
                let n = (2.0 * radius as f64 / s as f64 + 1.0).max(0.0);
                (PI / 6.0 * n * n * n).ceil() as u64
            }
        })
        .fold(0u64, u64::saturating_add)
}

/// Upper bound on the boundary particles `setup::sample_boundaries` makes.
pub fn estimate_boundary_count(boundaries: &[Boundary], spacing: f64, h: f64) -> u64 {
    let s = spacing;
    let layers = (h / s).ceil().max(1.0);
    let axis = |lo: [f32; 3], hi: [f32; 3]| {
        (Vec3::from(hi) - Vec3::from(lo))
            .as_dvec3()
            .max(DVec3::ZERO)
            / s
    };
    let count = |v: DVec3| -> [u64; 3] { [v.x as u64, v.y as u64, v.z as u64] };
    boundaries
        .iter()
        .map(|b| match b {
            Boundary::Container { min, max, .. } => {
                let inside = (axis(*min, *max) - 1e-3).ceil().max(DVec3::ONE);
                let all = product(count(inside + 2.0 * layers));
                // At least inside − 1 lattice points per axis lie strictly inside.
                all.saturating_sub(product(count((inside - 1.0).max(DVec3::ZERO))))
            }
            Boundary::Box { min, max, .. } => {
                let n = (axis(*min, *max) + 1e-3).floor();
                // A dynamic solid is filled (see `setup::sample_boundaries`).
                let core = if b.is_dynamic() {
                    DVec3::ZERO
                } else {
                    (n - 2.0 * layers - 2.0).max(DVec3::ZERO)
                };
                product(count(n)).saturating_sub(product(count(core)))
            }
            Boundary::Sphere { radius, .. } => (0..sphere_layers(b, *radius as f64, s, layers))
                .map(|l| *radius as f64 - (l as f64 + 0.5) * s)
                .take_while(|r| *r > 0.0)
                .map(|r| (4.0 * PI * r * r / (s * s)).round().max(1.0) as u64)
                .sum(),
            // The whole lattice (an upper bound when the wall is thicker than its layers).
            Boundary::Cup {
                bottom,
                radius,
                height,
                wall,
                ..
            } => {
                let mut n = 0u64;
                crate::scene::CupShape::new(*bottom, *radius, *height, *wall)
                    .lattice(s, |_| n += 1);
                n
            }
        })
        .fold(0u64, u64::saturating_add)
}

/// Shells of a sampled sphere: ⌈h/s⌉, or all down to the centre for a dynamic solid.
fn sphere_layers(b: &Boundary, radius: f64, s: f64, layers: f64) -> usize {
    if b.is_dynamic() {
        (radius / s).ceil().max(1.0) as usize
    } else {
        layers as usize
    }
}
