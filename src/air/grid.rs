//! Geometry of the air grid: a staggered (MAC) grid (Fig. 2.1, [FSJ01]) over the SPH domain.
//!
//! Scalars (T_c, ρ_c, pressure, cell kind) live at cell centres; velocity component `a` lives
//! on the faces normal to axis `a`. Cell `(i, j, k)` spans
//! `origin + dx·[i, i+1] × [j, j+1] × [k, k+1]`; the x face `(i, j, k)` is the face at
//! `x = origin.x + i·dx` between cells `(i−1, j, k)` and `(i, j, k)`, so there are `nx + 1`
//! x faces per row (likewise y and z).
//!
//! Layouts (kept in sync with `shaders/common/air.wgsl`):
//! - cell `(i, j, k)` → `i + nx·(j + ny·k)`;
//! - x face `(i, j, k)` → `i + (nx+1)·(j + ny·k)`, `(nx+1)·ny·nz` of them;
//! - y face `(i, j, k)` → `i + nx·(j + (ny+1)·k)`, `nx·(ny+1)·nz`;
//! - z face `(i, j, k)` → `i + nx·(j + ny·k)`, `nx·ny·(nz+1)`.

use glam::{DVec3, UVec3};

/// Which axis a face component belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    X = 0,
    Y = 1,
    Z = 2,
}

impl Axis {
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];
    pub fn index(self) -> usize {
        self as usize
    }
}

/// What a cell holds this step (Alg. 4.1 line 7). Stored as `u32` on the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(u32)]
pub enum CellKind {
    /// Air: the pressure solve, advection and diffusion act here.
    #[default]
    Air = 0,
    /// Holds at least one liquid particle: a moving wall with the liquid's mean velocity.
    Liquid = 1,
    /// Holds a rigid body (static, fixed at set-up): a wall at rest.
    Solid = 2,
    /// Inside an air inlet (settings `[[air.inlets]]`): a moving wall that blows the inlet's
    /// velocity into its air neighbours and holds the inlet's T_c and ρ_c (set every step).
    Inlet = 3,
}

impl CellKind {
    pub fn from_u32(v: u32) -> CellKind {
        match v {
            1 => CellKind::Liquid,
            2 => CellKind::Solid,
            3 => CellKind::Inlet,
            _ => CellKind::Air,
        }
    }
    pub fn is_air(self) -> bool {
        self == CellKind::Air
    }
}

/// The six faces of the domain box, in this order everywhere (settings, GPU arrays).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DomainFace {
    MinX = 0,
    MaxX = 1,
    MinY = 2,
    MaxY = 3,
    MinZ = 4,
    MaxZ = 5,
}

impl DomainFace {
    pub const ALL: [DomainFace; 6] = [
        DomainFace::MinX,
        DomainFace::MaxX,
        DomainFace::MinY,
        DomainFace::MaxY,
        DomainFace::MinZ,
        DomainFace::MaxZ,
    ];
    pub fn axis(self) -> Axis {
        Axis::ALL[self as usize / 2]
    }
    pub fn is_max(self) -> bool {
        self as usize % 2 == 1
    }
}

/// How a domain face behaves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum FaceBoundary {
    /// A wall: u·n = 0, zero flux of heat and vapour, Neumann pressure.
    #[default]
    Closed,
    /// Open to the outside: p = 0 (Dirichlet) just outside, zero-gradient scalars, so air
    /// (and what it carries) may flow in and out.
    Open,
}

/// The grid's geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirGrid {
    /// Lower corner (aligned with the SPH neighbour grid: a whole number of h from its origin).
    pub origin: DVec3,
    /// Cell edge length Δx = k·h.
    pub dx: f64,
    /// Cells per SPH-grid cell along each axis (Δx = k·h, k ≥ 2).
    pub k: u32,
    /// Cells along x, y, z.
    pub dims: UVec3,
    /// Domain faces in [`DomainFace`] order.
    pub faces: [FaceBoundary; 6],
}

impl AirGrid {
    /// The grid over `[domain_min, domain_max]` with Δx = k·h and the given face boundaries.
    /// The grid's cells cover the domain; the last cell may stick out past `domain_max`.
    pub fn new(
        domain_min: DVec3,
        domain_max: DVec3,
        h: f64,
        k: u32,
        faces: [FaceBoundary; 6],
    ) -> AirGrid {
        let k = k.max(1);
        let dx = h * k as f64;
        let extent = (domain_max - domain_min).max(DVec3::splat(dx));
        let n = (extent / dx - 1e-9).ceil().max(DVec3::ONE);
        AirGrid {
            origin: domain_min,
            dx,
            k,
            dims: UVec3::new(n.x as u32, n.y as u32, n.z as u32),
            faces,
        }
    }

    /// The smallest k ≥ `min_k` with at most `max_cells` cells along the longest axis.
    pub fn auto_k(domain_min: DVec3, domain_max: DVec3, h: f64, max_cells: u32, min_k: u32) -> u32 {
        let longest = (domain_max - domain_min).max_element();
        let need = (longest / (h * max_cells.max(1) as f64) - 1e-9)
            .ceil()
            .max(1.0) as u32;
        need.max(min_k)
    }

    pub fn nx(&self) -> usize {
        self.dims.x as usize
    }
    pub fn ny(&self) -> usize {
        self.dims.y as usize
    }
    pub fn nz(&self) -> usize {
        self.dims.z as usize
    }
    pub fn cell_count(&self) -> usize {
        self.nx() * self.ny() * self.nz()
    }
    /// Face counts per axis (`dims` with one more along that axis).
    pub fn face_dims(&self, axis: Axis) -> UVec3 {
        let mut d = self.dims;
        d[axis.index()] += 1;
        d
    }
    pub fn face_count(&self, axis: Axis) -> usize {
        let d = self.face_dims(axis);
        (d.x * d.y * d.z) as usize
    }
    pub fn cell_index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.nx() * (j + self.ny() * k)
    }
    pub fn cell_coords(&self, c: usize) -> (usize, usize, usize) {
        let (nx, ny) = (self.nx(), self.ny());
        (c % nx, (c / nx) % ny, c / (nx * ny))
    }
    pub fn face_index(&self, axis: Axis, i: usize, j: usize, k: usize) -> usize {
        let d = self.face_dims(axis);
        i + d.x as usize * (j + d.y as usize * k)
    }
    pub fn face_coords(&self, axis: Axis, f: usize) -> (usize, usize, usize) {
        let d = self.face_dims(axis);
        let (fx, fy) = (d.x as usize, d.y as usize);
        (f % fx, (f / fx) % fy, f / (fx * fy))
    }
    /// Centre of cell `(i, j, k)`.
    pub fn cell_centre(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.origin + (DVec3::new(i as f64, j as f64, k as f64) + 0.5) * self.dx
    }
    /// Centre of face `(i, j, k)` of `axis`.
    pub fn face_centre(&self, axis: Axis, i: usize, j: usize, k: usize) -> DVec3 {
        let mut p = DVec3::new(i as f64, j as f64, k as f64) + 0.5;
        p[axis.index()] -= 0.5;
        self.origin + p * self.dx
    }
    /// Upper corner of the grid (≥ the domain's).
    pub fn max_corner(&self) -> DVec3 {
        self.origin + self.dims.as_dvec3() * self.dx
    }
    /// Volume of one cell, Δx³.
    pub fn cell_volume(&self) -> f64 {
        self.dx * self.dx * self.dx
    }
    pub fn boundary(&self, face: DomainFace) -> FaceBoundary {
        self.faces[face as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indexing_round_trips() {
        let g = AirGrid::new(
            DVec3::ZERO,
            DVec3::new(1.0, 0.5, 0.25),
            0.05,
            2,
            [FaceBoundary::Closed; 6],
        );
        assert_eq!(g.dims, UVec3::new(10, 5, 3));
        for c in 0..g.cell_count() {
            let (i, j, k) = g.cell_coords(c);
            assert_eq!(g.cell_index(i, j, k), c);
        }
        for axis in Axis::ALL {
            for f in 0..g.face_count(axis) {
                let (i, j, k) = g.face_coords(axis, f);
                assert_eq!(g.face_index(axis, i, j, k), f);
            }
        }
        assert_eq!(g.face_count(Axis::X), 11 * 5 * 3);
    }

    #[test]
    fn auto_k_respects_the_cap_and_the_floor() {
        let (a, b) = (DVec3::ZERO, DVec3::new(1.28, 0.5, 0.5));
        assert_eq!(AirGrid::auto_k(a, b, 0.01, 64, 2), 2);
        assert_eq!(AirGrid::auto_k(a, b, 0.005, 64, 2), 4);
        assert_eq!(AirGrid::auto_k(a, b, 0.1, 64, 2), 2);
    }
}
