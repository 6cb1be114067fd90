//! Sampling fluid blocks into particles on a regular lattice at the particle spacing.

use glam::Vec3;

use crate::settings::{Boundary, Settings, Shape};

/// Particles on the CPU, structure of arrays (the GPU layout in `sim::state` mirrors it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleSet {
    pub position: Vec<Vec3>,
    pub velocity: Vec<Vec3>,
    pub concentration: Vec<f32>,
    pub temperature: Vec<f32>,
    /// Index into `Settings::materials`.
    pub material: Vec<u32>,
}

impl ParticleSet {
    pub fn len(&self) -> usize {
        self.position.len()
    }
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}

/// Fills each fluid block with particles at the lattice points `min + s·(i + ½)`; spheres keep
/// the points of their bounding box's lattice that lie inside. A point already taken by an earlier
/// block or inside a solid obstacle is skipped, so overlapping blocks do not stack particles.
/// Only blocks whose boxes come within s of another's remember or look up their points (a set
/// of every point costs seconds at millions of particles); a long sampling logs its progress.
pub fn sample_particles(settings: &Settings) -> ParticleSet {
    let s = settings.simulation.particle_spacing;
    let mut out = ParticleSet::default();
    let mut taken = std::collections::HashSet::new();
    let bounds: Vec<(Vec3, Vec3)> = settings
        .fluids
        .iter()
        .map(|b| block_box(&b.shape))
        .collect();
    let near = |a: usize, b: usize| {
        let ((alo, ahi), (blo, bhi)) = (bounds[a], bounds[b]);
        (alo - s).cmple(bhi).all() && (blo - s).cmple(ahi).all()
    };
    let mut progress = crate::progress::Progress::new();
    for (index, block) in settings.fluids.iter().enumerate() {
        let look_up = (0..index).any(|e| near(index, e));
        let remember = (index + 1..bounds.len()).any(|l| near(index, l));
        let material = settings
            .materials
            .iter()
            .position(|m| m.name == block.material)
            .unwrap_or(0) as u32;
        let (lo, hi) = bounds[index];
        // The small slack keeps 0.2 / 0.01 from flooring to 19.
        let counts = ((hi - lo) / s + 1e-3).floor().max(Vec3::ZERO).as_uvec3();
        for k in 0..counts.z {
            if progress.due() {
                log::info!(
                    "set-up: sampling fluids[{index}]: {} % of the block, {} particles so far",
                    100 * k / counts.z.max(1),
                    out.len()
                );
            }
            for j in 0..counts.y {
                for i in 0..counts.x {
                    let p = lo + s * (Vec3::new(i as f32, j as f32, k as f32) + 0.5);
                    if let Shape::Sphere { center, radius } = block.shape {
                        if p.distance(Vec3::from(center)) > radius {
                            continue;
                        }
                    }
                    if inside_obstacle(settings, p) {
                        continue;
                    }
                    if look_up || remember {
                        // Lattice points sit at cell centres, so floor (not round) names their
                        // cell robustly.
                        let key = (p / s).floor().as_ivec3();
                        let fresh = if remember {
                            taken.insert((key.x, key.y, key.z))
                        } else {
                            !taken.contains(&(key.x, key.y, key.z))
                        };
                        if !fresh {
                            continue;
                        }
                    }
                    out.position.push(p);
                    out.velocity.push(Vec3::from(block.velocity));
                    out.concentration.push(block.concentration.eval(p.into()));
                    out.temperature.push(block.temperature.eval(p.into()));
                    out.material.push(material);
                }
            }
        }
    }
    out
}

/// The box a fluid block's lattice spans.
fn block_box(shape: &Shape) -> (Vec3, Vec3) {
    match *shape {
        Shape::Box { min, max } => (Vec3::from(min), Vec3::from(max)),
        Shape::Sphere { center, radius } => {
            (Vec3::from(center) - radius, Vec3::from(center) + radius)
        }
    }
}

fn inside_obstacle(settings: &Settings, p: Vec3) -> bool {
    settings.boundaries.iter().any(|b| inside_boundary(b, p))
}

/// Whether `p` lies in the solid of boundary `b`: a box or sphere, a cup's wall or bottom (its
/// inside is free); never a container (fluid fills it).
pub fn inside_boundary(b: &Boundary, p: Vec3) -> bool {
    match b {
        Boundary::Box { min, max, .. } => {
            p.cmpge(Vec3::from(*min)).all() && p.cmple(Vec3::from(*max)).all()
        }
        Boundary::Sphere { center, radius, .. } => p.distance(Vec3::from(*center)) <= *radius,
        Boundary::Cup {
            bottom,
            radius,
            height,
            wall,
            ..
        } => super::CupShape::new(*bottom, *radius, *height, *wall).contains(p.as_dvec3()),
        Boundary::Container { .. } => false,
    }
}
