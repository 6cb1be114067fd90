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
pub fn sample_particles(settings: &Settings) -> ParticleSet {
    let s = settings.simulation.particle_spacing;
    let mut out = ParticleSet::default();
    let mut taken = std::collections::HashSet::new();
    for block in &settings.fluids {
        let material = settings
            .materials
            .iter()
            .position(|m| m.name == block.material)
            .unwrap_or(0) as u32;
        let (lo, hi) = match block.shape {
            Shape::Box { min, max } => (Vec3::from(min), Vec3::from(max)),
            Shape::Sphere { center, radius } => {
                (Vec3::from(center) - radius, Vec3::from(center) + radius)
            }
        };
        // The small slack keeps 0.2 / 0.01 from flooring to 19.
        let counts = ((hi - lo) / s + 1e-3).floor().max(Vec3::ZERO).as_uvec3();
        for k in 0..counts.z {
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
                    // Lattice points sit at cell centres, so floor (not round) names their cell robustly.
                    let key = (p / s).floor().as_ivec3();
                    if !taken.insert((key.x, key.y, key.z)) {
                        continue;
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

fn inside_obstacle(settings: &Settings, p: Vec3) -> bool {
    settings.boundaries.iter().any(|b| match b {
        Boundary::Box { min, max, .. } => {
            p.cmpge(Vec3::from(*min)).all() && p.cmple(Vec3::from(*max)).all()
        }
        Boundary::Sphere { center, radius, .. } => p.distance(Vec3::from(*center)) <= *radius,
        Boundary::Container { .. } => false,
    })
}
