//! Particle buffers, structure of arrays so that each pass touches only the fields it needs
//! and neighbouring threads read neighbouring words.

use glam::Vec4;

use crate::gpu::{GpuContext, GpuError};
use crate::scene::ParticleSet;
use crate::settings::Quantity;

/// GPU particle state. Capacity can exceed the live count so that later stages can add and
/// remove particles without reallocating.
pub struct ParticleBuffers {
    /// `vec4<f32>`: xyz position in metres, w mass weight (1 = a full particle).
    pub position: wgpu::Buffer,
    /// `vec4<f32>`: xyz velocity in m/s, w the material index (as `u32` bits; no separate
    /// buffer, which saves 4 bytes per particle).
    pub velocity: wgpu::Buffer,
    /// `f32` concentration.
    pub concentration: wgpu::Buffer,
    /// `f32` temperature in °C.
    pub temperature: wgpu::Buffer,
    /// The live particle count on the GPU (`u32` in the first word, then the capacity and two
    /// zero words): what every stage that loops over particles reads, so that a GPU pass can
    /// change it. The solver's passes bind it directly (their bounds, the time-step pass's
    /// dispatch arguments); other stages read it through `gpu::LiveArgs` (indirect dispatch and
    /// draw arguments).
    pub live: wgpu::Buffer,
    pub capacity: u32,
    /// The count at upload (the live count may differ once a GPU pass changes it).
    pub count: u32,
    /// Value ranges of the initial data, for automatic colour-map ranges.
    pub ranges: [QuantityRange; 5],
}

/// Smallest and largest value of one quantity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuantityRange {
    pub min: f32,
    pub max: f32,
}

impl QuantityRange {
    fn of(values: impl Iterator<Item = f32>) -> Self {
        let (min, max) = values.fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        if !min.is_finite() {
            return Self { min: 0.0, max: 1.0 };
        }
        if max - min < 1e-6 {
            // A constant field: centre it so it maps to the middle of the colour map.
            return Self {
                min: min - 0.5,
                max: max + 0.5,
            };
        }
        Self { min, max }
    }
}

fn storage(ctx: &GpuContext, label: &str, bytes: usize) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16) as u64,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}

impl ParticleBuffers {
    /// Allocates room for `capacity` particles (at least `set.len()`) and uploads `set`.
    /// Fails with advice when the largest buffer exceeds what the adapter can bind.
    pub fn upload(ctx: &GpuContext, set: &ParticleSet, capacity: usize) -> Result<Self, GpuError> {
        let capacity = capacity.max(set.len()).max(1);
        let limits = ctx.device.limits();
        let largest = capacity as u64 * 16;
        let allowed = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        if largest > allowed {
            return Err(GpuError::Runtime(format!(
                "{capacity} particles need {} MiB per buffer but this adapter binds at most {} MiB: \
                 increase simulation.particle_spacing or shrink the fluid blocks",
                largest >> 20,
                allowed >> 20
            )));
        }
        let buffers = Self {
            position: storage(ctx, "particle position", capacity * 16),
            velocity: storage(ctx, "particle velocity", capacity * 16),
            concentration: storage(ctx, "particle concentration", capacity * 4),
            temperature: storage(ctx, "particle temperature", capacity * 4),
            live: storage(ctx, "particle live count", 16),
            capacity: capacity as u32,
            count: set.len() as u32,
            ranges: [
                QuantityRange::of(set.concentration.iter().copied()),
                QuantityRange::of(set.temperature.iter().copied()),
                QuantityRange::of(set.velocity.iter().map(|v| v.length())),
                QuantityRange::of(set.material.iter().map(|&m| m as f32)),
                // Density: water ± 3 % (the initial particles carry none; set render.range
                // for other rest densities).
                QuantityRange {
                    min: 970.0,
                    max: 1030.0,
                },
            ],
        };
        let pos: Vec<Vec4> = set.position.iter().map(|p| p.extend(1.0)).collect();
        let vel: Vec<Vec4> = set
            .velocity
            .iter()
            .zip(&set.material)
            .map(|(v, &m)| v.extend(f32::from_bits(m)))
            .collect();
        let q = &ctx.queue;
        q.write_buffer(
            &buffers.live,
            0,
            bytemuck::cast_slice(&[buffers.count, buffers.capacity, 0, 0]),
        );
        q.write_buffer(&buffers.position, 0, bytemuck::cast_slice(&pos));
        q.write_buffer(&buffers.velocity, 0, bytemuck::cast_slice(&vel));
        q.write_buffer(
            &buffers.concentration,
            0,
            bytemuck::cast_slice(&set.concentration),
        );
        q.write_buffer(
            &buffers.temperature,
            0,
            bytemuck::cast_slice(&set.temperature),
        );
        Ok(buffers)
    }

    /// The automatic colour-map range of `quantity`.
    pub fn range(&self, quantity: Quantity) -> QuantityRange {
        self.ranges[quantity.index() as usize]
    }
}

/// Free-surface flags of particles that are not simulated: a particle with fewer than the 18
/// lattice neighbours within 1.5 spacings (6 at s, 12 at √2 s) lies at the surface.
pub fn surface_flags(positions: &[glam::Vec3], spacing: f32) -> Vec<bool> {
    use std::collections::HashMap;
    let r = 1.5 * spacing;
    let key = |p: glam::Vec3| (p / r).floor().as_ivec3();
    let mut grid: HashMap<glam::IVec3, Vec<u32>> = HashMap::new();
    for (i, p) in positions.iter().enumerate() {
        grid.entry(key(*p)).or_default().push(i as u32);
    }
    positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let c = key(*p);
            let mut n = 0;
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        if let Some(list) = grid.get(&(c + glam::IVec3::new(dx, dy, dz))) {
                            n += list
                                .iter()
                                .filter(|&&j| {
                                    j as usize != i && positions[j as usize].distance(*p) < r
                                })
                                .count();
                        }
                    }
                }
            }
            n < 18
        })
        .collect()
}

/// The solver's per-particle fields buffer (ρ, p, q = φ/d, A) for particles that are not
/// simulated: ρ = 1, and q = 0 at the surface (see [`surface_flags`]), −1 inside, so the
/// renderer's surface test works for still scenes too.
pub fn still_fields(ctx: &GpuContext, set: &ParticleSet, spacing: f32) -> wgpu::Buffer {
    let fields: Vec<Vec4> = surface_flags(&set.position, spacing)
        .into_iter()
        .map(|s| Vec4::new(1000.0, 0.0, if s { 0.0 } else { -1.0 }, 0.0))
        .collect();
    let buffer = storage(ctx, "still particle fields", fields.len() * 16);
    ctx.queue
        .write_buffer(&buffer, 0, bytemuck::cast_slice(&fields));
    buffer
}
