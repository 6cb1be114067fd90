//! The static boundary particles (Akinci et al. 2012) as the GPU reads them: sorted by grid
//! cell once at set-up, positions packed to 8 bytes, volumes and (for conducting walls) the
//! wall temperature and conductivity beside them. Read by common/sph_boundary_grid.wgsl.

use glam::Vec3;

use super::storage_buffer;
use crate::gpu::GpuContext;
use crate::sim::setup::BoundaryParticles;

/// Boundary positions as 21-bit fixed point per axis (two `u32`), over the boundary's bounding
/// box. Decoded by `boundary_position` in common/sph_boundary_grid.wgsl.
#[derive(Clone, Copy, Debug)]
pub struct BoundaryPacking {
    pub origin: Vec3,
    pub step: f32,
}

impl BoundaryPacking {
    const LEVELS: u32 = (1 << 21) - 1;

    pub fn fit(points: &[Vec3]) -> Self {
        let (lo, hi) = points.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        if points.is_empty() {
            return Self {
                origin: Vec3::ZERO,
                step: 1.0,
            };
        }
        let extent = (hi - lo).max_element().max(1e-6);
        Self {
            origin: lo,
            step: extent / Self::LEVELS as f32,
        }
    }

    pub fn encode(&self, p: Vec3) -> [u32; 2] {
        let q = ((p - self.origin) / self.step)
            .round()
            .clamp(Vec3::ZERO, Vec3::splat(Self::LEVELS as f32))
            .as_uvec3();
        [q.x | (q.y << 21), (q.y >> 11) | (q.z << 10)]
    }

    pub fn decode(&self, w: [u32; 2]) -> Vec3 {
        let q = glam::UVec3::new(
            w[0] & 0x1f_ffff,
            (w[0] >> 21) | ((w[1] & 0x3ff) << 11),
            w[1] >> 10,
        );
        self.origin + q.as_vec3() * self.step
    }
}

/// The boundary particles sorted by grid cell, as uploaded.
pub struct SortedBoundary {
    /// Packed positions (see [`BoundaryPacking`]), in cell order.
    pub packed: Vec<[u32; 2]>,
    pub packing: BoundaryPacking,
    /// Volumes V_b, in cell order.
    pub volume: Vec<f32>,
    /// cells[c] = end of cell c in the sorted order.
    pub cells: Vec<u32>,
    /// Whether some wall conducts heat; then `thermal` holds [T, κ] per particle, otherwise
    /// one placeholder (adiabatic scenes, most, save 8 bytes per boundary particle).
    pub conducts: bool,
    pub thermal: Vec<[f32; 2]>,
    /// Whether some boundary's temperature is dynamic (design note §2.3); then `rigid` holds
    /// (m_k C_k, air-facing) per particle and `order` the set-up index of each sorted one,
    /// otherwise `rigid` is one placeholder and `order` empty.
    pub dynamic: bool,
    pub rigid: Vec<[f32; 2]>,
    pub order: Vec<u32>,
}

impl SortedBoundary {
    /// Sorts `boundary` by `cell_of` (a cell index below `cell_count`); the sort is stable, so
    /// particles of one cell keep their set-up order.
    pub fn sort(
        boundary: &BoundaryParticles,
        cell_count: u32,
        cell_of: impl Fn(Vec3) -> u32,
    ) -> Self {
        let mut border: Vec<(u32, Vec3, f32, [f32; 2], u32)> = boundary
            .position
            .iter()
            .zip(&boundary.volume)
            .zip(&boundary.thermal)
            .enumerate()
            .map(|(k, ((&q, &v), &t))| (cell_of(q), q, v, t, k as u32))
            .collect();
        border.sort_by_key(|(c, ..)| *c);
        let dynamic = boundary.has_dynamic();
        let mut cells = vec![0u32; cell_count as usize];
        for (c, ..) in &border {
            cells[*c as usize] += 1;
        }
        let mut end = 0;
        for v in cells.iter_mut() {
            end += *v;
            *v = end;
        }
        let points: Vec<Vec3> = border.iter().map(|(_, q, ..)| *q).collect();
        let packing = BoundaryPacking::fit(&points);
        // A dynamic solid keeps its temperature in `thermal` even when nothing conducts.
        let conducts = dynamic || border.iter().any(|(.., t, _)| t[1] > 0.0);
        Self {
            packed: points.iter().map(|&q| packing.encode(q)).collect(),
            packing,
            volume: border.iter().map(|(_, _, v, ..)| *v).collect(),
            cells,
            conducts,
            thermal: if conducts {
                border.iter().map(|(.., t, _)| *t).collect()
            } else {
                vec![[0.0; 2]]
            },
            dynamic,
            rigid: if dynamic {
                border
                    .iter()
                    .map(|b| boundary.rigid[b.4 as usize])
                    .collect()
            } else {
                vec![[0.0; 2]]
            },
            order: if dynamic {
                border.iter().map(|b| b.4).collect()
            } else {
                Vec::new()
            },
        }
    }

    pub fn len(&self) -> u32 {
        self.packed.len() as u32
    }

    pub fn is_empty(&self) -> bool {
        self.packed.is_empty()
    }

    /// The boundary's buffers on the GPU.
    pub fn upload(&self, ctx: &GpuContext) -> BoundaryBuffers {
        let upload = |label: &str, bytes: &[u8]| {
            let b = storage_buffer(ctx, label, bytes.len() as u64, wgpu::BufferUsages::empty());
            ctx.queue.write_buffer(&b, 0, bytes);
            b
        };
        BoundaryBuffers {
            packed: upload("sph boundary", bytemuck::cast_slice(&self.packed)),
            volume: upload("sph boundary volume", bytemuck::cast_slice(&self.volume)),
            cells: upload("sph boundary cells", bytemuck::cast_slice(&self.cells)),
            thermal: upload("sph boundary thermal", bytemuck::cast_slice(&self.thermal)),
            rigid: upload("sph boundary rigid", bytemuck::cast_slice(&self.rigid)),
            rate: storage_buffer(
                ctx,
                "sph boundary dT/dt",
                4 * self.rigid.len() as u64,
                wgpu::BufferUsages::empty(),
            ),
        }
    }
}

/// The boundary particles on the GPU (`boundary`, `boundary_volume`, `boundary_cells` and
/// `boundary_thermal` in the shaders).
pub struct BoundaryBuffers {
    /// Positions, packed (`vec2<u32>` each).
    pub packed: wgpu::Buffer,
    /// Volumes V_b (`f32`).
    pub volume: wgpu::Buffer,
    /// cells[c] = end of cell c in the boundary's sorted order (`u32`).
    pub cells: wgpu::Buffer,
    /// (wall temperature, conductivity) per particle, or one placeholder when no wall
    /// conducts (`vec2<f32>`). The temperature of a dynamic solid's particle is its T_k,
    /// updated by sph_rigid_commit.wgsl after every step (read-write).
    pub thermal: wgpu::Buffer,
    /// (m_k C_k [J/K], air-facing 1/0) per particle (0 capacity: fixed), or one placeholder
    /// when no boundary is dynamic (`vec2<f32>`).
    pub rigid: wgpu::Buffer,
    /// dT_k/dt of the step (`f32`, as many entries as `rigid`).
    pub rate: wgpu::Buffer,
}

impl BoundaryBuffers {
    /// Bytes of the particles themselves (positions, volumes, thermal data).
    pub fn particle_bytes(&self) -> u64 {
        self.packed.size()
            + self.volume.size()
            + self.thermal.size()
            + self.rigid.size()
            + self.rate.size()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_positions_round_trip_within_half_a_step() {
        let points = [
            Vec3::new(-0.0125, -0.0125, -0.0125),
            Vec3::new(0.8125, 0.5, 0.2125),
            Vec3::new(0.123_456, 0.333_333, 0.07),
        ];
        let packing = BoundaryPacking::fit(&points);
        assert!(packing.step < 0.5e-6, "step {}", packing.step);
        for p in points {
            let q = packing.decode(packing.encode(p));
            assert!(
                (q - p).abs().max_element() <= 0.51 * packing.step + 1e-7,
                "{p} -> {q}"
            );
        }
    }

    #[test]
    fn boundary_particles_sort_by_cell_with_cell_ends() {
        // Cells along x, one per unit; particles given out of order.
        let boundary = BoundaryParticles {
            position: vec![
                Vec3::new(2.5, 0.0, 0.0),
                Vec3::new(0.5, 0.0, 0.0),
                Vec3::new(2.2, 0.0, 0.0),
            ],
            volume: vec![3.0, 1.0, 2.0],
            thermal: vec![[0.0; 2]; 3],
            ..Default::default()
        };
        let sorted = SortedBoundary::sort(&boundary, 4, |q| q.x.floor() as u32);
        assert_eq!(sorted.cells, [1, 1, 3, 3]);
        // Stable within a cell: 2.5 before 2.2, as given.
        assert_eq!(sorted.volume, [1.0, 3.0, 2.0]);
        let x: Vec<f32> = sorted
            .packed
            .iter()
            .map(|&w| sorted.packing.decode(w).x)
            .collect();
        assert!(
            (x[0] - 0.5).abs() < 1e-5 && (x[1] - 2.5).abs() < 1e-5,
            "{x:?}"
        );
        assert!(!sorted.conducts);
        assert_eq!(
            sorted.thermal.len(),
            1,
            "adiabatic walls keep one placeholder"
        );
        let mut hot = boundary.clone();
        hot.thermal[2] = [60.0, 5.0];
        let sorted = SortedBoundary::sort(&hot, 4, |q| q.x.floor() as u32);
        assert!(sorted.conducts);
        assert_eq!(sorted.thermal, [[0.0; 2], [0.0; 2], [60.0, 5.0]]);
    }
}
