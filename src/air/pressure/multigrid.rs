//! The geometric multigrid preconditioner of the pressure CG (f64 twin of
//! `shaders/air_mg_*.wgsl`), and preconditioned CG over it.
//!
//! The thesis solves the projection with "a simple conjugate gradient solver" (Sec. 4.2.2);
//! its iteration count grows with the grid's resolution (κ(A) ~ n²). A multigrid V-cycle as
//! preconditioner (MGPCG, McAdams, Sifakis & Teran 2010) keeps it nearly constant:
//!
//! - **Levels**: 2× cell coarsening per axis (a level of n cells along an axis has ⌈n/2⌉ on
//!   the next; an axis of one cell stays one), until no axis is longer than
//!   [`COARSEST_CELLS`] or [`MAX_LEVELS`] levels exist.
//! - **Operators**: every level stores per cell (c₊ₓ, c₊ᵧ, c₊𝓏, d): the couplings to its +x,
//!   +y, +z neighbours and its diagonal, `(A z)_c = d_c z_c − Σ_n c_cn z_n`. Level 0 is the
//!   operator of the module comment (coupling 1 between two air cells, one diagonal unit per
//!   open face). A coarse coupling is [`COARSE_SCALE`] × the sum of the fine couplings across
//!   the interface of the two aggregates, the coarse Dirichlet part [`COARSE_SCALE`] × the
//!   sum of the children's: this is the Galerkin product Pᵀ A P of piecewise-constant
//!   prolongation, halved. Pᵀ A P alone under-corrects smooth errors by a factor 2 (the
//!   piecewise-constant coarse space has too much energy: Braess 1995), the halving
//!   restores the scale of a rediscretised (2Δx)² Laplacian while solid walls that cut an
//!   aggregate keep their exact share of faces (a coarse cell is air if any child is: it
//!   is active exactly when its diagonal is positive).
//! - **Smoother**: red-black Gauss–Seidel (red: i + j + k even), [`SWEEPS`] red-black pairs
//!   before restriction and as many black-red pairs after prolongation; the coarsest level
//!   gets [`COARSEST_SWEEPS`] red-black pairs followed by as many black-red pairs. Each colour
//!   sweep is an exact block solve of its colour, so a palindromic sequence of sweeps is a
//!   symmetric operator, and with restriction = Pᵀ the whole V-cycle is a symmetric positive
//!   definite preconditioner, as CG needs.
//! - **Transfer**: restriction sums the children's residuals (Pᵀ), prolongation adds the
//!   coarse correction to every active child (P).

use super::PressureReport;
use crate::air::grid::{AirGrid, Axis, CellKind};

/// Most levels, the finest included.
pub const MAX_LEVELS: usize = 8;
/// Coarsening stops once no axis has more cells than this.
pub const COARSEST_CELLS: u32 = 4;
/// Scale of the Galerkin coarse operator (see the module comment).
pub const COARSE_SCALE: f64 = 0.5;
/// Red-black pairs before restriction (and black-red pairs after prolongation).
pub const SWEEPS: u32 = 1;
/// Red-black (then as many black-red) pairs on the coarsest level.
pub const COARSEST_SWEEPS: u32 = 4;

/// Which preconditioner the pressure CG uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Preconditioner {
    /// The thesis's plain CG.
    None,
    /// One multigrid V-cycle per iteration.
    #[default]
    Multigrid,
}

/// Cell counts per axis of every level, the finest first.
pub fn level_dims(dims: [u32; 3]) -> Vec<[u32; 3]> {
    let mut d = dims.map(|n| n.max(1));
    let mut out = vec![d];
    while out.len() < MAX_LEVELS && d.iter().any(|&n| n > COARSEST_CELLS) {
        d = d.map(|n| n.div_ceil(2));
        out.push(d);
    }
    out
}

/// One level's operator: per cell `[c₊ₓ, c₊ᵧ, c₊𝓏, diagonal]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    pub dims: [usize; 3],
    pub coef: Vec<[f64; 4]>,
}

impl Level {
    pub fn cell_count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }
    fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }
    fn coords(&self, i: usize) -> [usize; 3] {
        let [nx, ny, _] = self.dims;
        [i % nx, (i / nx) % ny, i / (nx * ny)]
    }
    /// The neighbour of `c` one step along ±`axis` with the coupling to it (0 outside).
    fn neighbours(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let c = self.coords(i);
        (0..3).flat_map(move |a| {
            let mut out = [None, None];
            if c[a] + 1 < self.dims[a] {
                let mut n = c;
                n[a] += 1;
                out[1] = Some((self.index(n), self.coef[i][a]));
            }
            if c[a] > 0 {
                let mut n = c;
                n[a] -= 1;
                let j = self.index(n);
                out[0] = Some((j, self.coef[j][a]));
            }
            out.into_iter().flatten()
        })
    }
    /// The part of the diagonal that is not a coupling: the open faces (Dirichlet φ = 0).
    fn dirichlet(&self, i: usize) -> f64 {
        self.coef[i][3] - self.neighbours(i).map(|(_, w)| w).sum::<f64>()
    }
    /// `out = A z` on this level.
    pub fn apply(&self, z: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            let mut s = self.coef[i][3] * z[i];
            for (j, w) in self.neighbours(i) {
                s -= w * z[j];
            }
            *o = s;
        }
    }
    /// One Gauss–Seidel sweep over the cells of `colour` (0 red: i + j + k even).
    fn sweep(&self, colour: usize, b: &[f64], z: &mut [f64]) {
        for i in 0..self.cell_count() {
            let c = self.coords(i);
            let d = self.coef[i][3];
            if (c[0] + c[1] + c[2]) % 2 != colour || d <= 0.0 {
                continue;
            }
            let mut s = b[i];
            for (j, w) in self.neighbours(i) {
                s += w * z[j];
            }
            z[i] = s / d;
        }
    }
}

/// The finest level's operator from the cell kinds: the operator of the module comment of
/// [`super`] (`apply_operator`), as couplings and diagonal.
pub fn finest_level(grid: &AirGrid, kind: &[CellKind]) -> Level {
    let coef = (0..grid.cell_count())
        .map(|c| {
            let mut e = [0.0; 4];
            if !kind[c].is_air() {
                return e;
            }
            let coords = grid.cell_coords(c);
            for axis in Axis::ALL {
                for up in [false, true] {
                    match super::neighbour(grid, coords, axis, up) {
                        Ok(Some(n)) if kind[n].is_air() => {
                            e[3] += 1.0;
                            if up {
                                e[axis.index()] = 1.0;
                            }
                        }
                        Ok(None) => e[3] += 1.0,
                        _ => {}
                    }
                }
            }
            e
        })
        .collect();
    Level {
        dims: grid.dims.to_array().map(|n| n as usize),
        coef,
    }
}

/// The next coarser level of `fine` with `dims` cells (module comment: halved Galerkin).
pub fn coarsen(fine: &Level, dims: [usize; 3]) -> Level {
    let n = dims[0] * dims[1] * dims[2];
    let mut coarse = Level {
        dims,
        coef: vec![[0.0; 4]; n],
    };
    let mut dirichlet = vec![0.0; n];
    for f in 0..fine.cell_count() {
        let c = fine.coords(f);
        let parent = c.map(|x| x / 2);
        let p = coarse.index(parent);
        for (a, &ca) in c.iter().enumerate() {
            // A fine coupling to +a crosses into the next aggregate when c is the last child
            // of its aggregate {2P, 2P + 1} along a (odd) and a next cell exists.
            if ca + 1 < fine.dims[a] && ca % 2 == 1 {
                coarse.coef[p][a] += COARSE_SCALE * fine.coef[f][a];
            }
        }
        dirichlet[p] += COARSE_SCALE * fine.dirichlet(f);
    }
    for (p, d) in dirichlet.iter().enumerate() {
        let couplings: f64 = coarse.neighbours(p).map(|(_, w)| w).sum();
        coarse.coef[p][3] = couplings + d;
    }
    coarse
}

/// Every level's operator, the finest first.
pub fn hierarchy(grid: &AirGrid, kind: &[CellKind]) -> Vec<Level> {
    let dims = level_dims(grid.dims.to_array());
    let mut levels = vec![finest_level(grid, kind)];
    for d in &dims[1..] {
        let next = coarsen(
            levels.last().expect("the finest level"),
            d.map(|n| n as usize),
        );
        levels.push(next);
    }
    levels
}

/// One V-cycle from z = 0: `z ≈ A⁻¹ r` (module comment).
pub fn v_cycle(levels: &[Level], r: &[f64]) -> Vec<f64> {
    let last = levels.len() - 1;
    let mut b: Vec<Vec<f64>> = vec![r.to_vec()];
    let mut z: Vec<Vec<f64>> = Vec::new();
    for (l, level) in levels.iter().enumerate() {
        let mut zl = vec![0.0; level.cell_count()];
        let pairs = if l == last { COARSEST_SWEEPS } else { SWEEPS };
        for _ in 0..pairs {
            level.sweep(0, &b[l], &mut zl);
            level.sweep(1, &b[l], &mut zl);
        }
        if l == last {
            for _ in 0..pairs {
                level.sweep(1, &b[l], &mut zl);
                level.sweep(0, &b[l], &mut zl);
            }
        } else {
            // Restriction: the sum of the children's residuals (Pᵀ).
            let mut az = vec![0.0; level.cell_count()];
            level.apply(&zl, &mut az);
            let coarse = &levels[l + 1];
            let mut bc = vec![0.0; coarse.cell_count()];
            for f in 0..level.cell_count() {
                if level.coef[f][3] > 0.0 {
                    let p = coarse.index(level.coords(f).map(|x| x / 2));
                    bc[p] += b[l][f] - az[f];
                }
            }
            b.push(bc);
        }
        z.push(zl);
    }
    for l in (0..last).rev() {
        let level = &levels[l];
        let (fine, coarse) = z.split_at_mut(l + 1);
        let zl = &mut fine[l];
        for (f, zf) in zl.iter_mut().enumerate() {
            if level.coef[f][3] > 0.0 {
                let p = levels[l + 1].index(level.coords(f).map(|x| x / 2));
                *zf += coarse[0][p];
            }
        }
        for _ in 0..SWEEPS {
            level.sweep(1, &b[l], zl);
            level.sweep(0, &b[l], zl);
        }
    }
    z.swap_remove(0)
}

/// Preconditioned CG on `A φ = rhs` (f64 twin of the GPU solve, same order of operations),
/// from φ = 0, stopping at ‖r‖ ≤ `tolerance`·‖rhs‖ or after `max_iterations`.
pub fn solve_pcg(
    levels: &[Level],
    rhs: &[f64],
    tolerance: f64,
    max_iterations: u32,
    preconditioner: Preconditioner,
) -> (Vec<f64>, PressureReport) {
    let n = rhs.len();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let precondition = |r: &[f64]| match preconditioner {
        Preconditioner::None => r.to_vec(),
        Preconditioner::Multigrid => v_cycle(levels, r),
    };
    let mut phi = vec![0.0; n];
    let mut r = rhs.to_vec();
    let bb = dot(&r, &r);
    let mut rr = bb;
    let mut iterations = 0;
    if bb > 0.0 && max_iterations > 0 {
        let mut z = precondition(&r);
        let mut rz = dot(&r, &z);
        let mut p = z.clone();
        let mut q = vec![0.0; n];
        loop {
            levels[0].apply(&p, &mut q);
            let pq = dot(&p, &q);
            if pq <= 0.0 {
                break;
            }
            let alpha = rz / pq;
            for c in 0..n {
                phi[c] += alpha * p[c];
                r[c] -= alpha * q[c];
            }
            rr = dot(&r, &r);
            iterations += 1;
            if rr.sqrt() <= tolerance * bb.sqrt() || iterations >= max_iterations {
                break;
            }
            z = precondition(&r);
            let rz_new = dot(&r, &z);
            let beta = rz_new / rz;
            rz = rz_new;
            for c in 0..n {
                p[c] = z[c] + beta * p[c];
            }
        }
    }
    let relative_residual = if bb > 0.0 { (rr / bb).sqrt() } else { 0.0 };
    (
        phi,
        PressureReport {
            iterations,
            relative_residual,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::air::grid::FaceBoundary;
    use glam::DVec3;

    fn grid(n: u32, faces: [FaceBoundary; 6]) -> AirGrid {
        AirGrid::new(DVec3::ZERO, DVec3::splat(n as f64 * 0.1), 0.05, 2, faces)
    }

    #[test]
    fn levels_halve_every_axis_down_to_the_coarsest() {
        assert_eq!(
            level_dims([16, 16, 16]),
            vec![[16, 16, 16], [8, 8, 8], [4, 4, 4]]
        );
        assert_eq!(
            level_dims([13, 5, 1]),
            vec![[13, 5, 1], [7, 3, 1], [4, 2, 1]]
        );
        assert_eq!(level_dims([3, 2, 1]), vec![[3, 2, 1]]);
    }

    #[test]
    fn the_finest_level_is_the_module_operator() {
        let mut faces = [FaceBoundary::Closed; 6];
        faces[3] = FaceBoundary::Open;
        let g = grid(6, faces);
        let mut kind = vec![CellKind::Air; g.cell_count()];
        for c in (0..kind.len()).step_by(7) {
            kind[c] = CellKind::Solid;
        }
        let level = finest_level(&g, &kind);
        let phi: Vec<f64> = (0..g.cell_count())
            .map(|c| ((c * 37) % 11) as f64 - 5.0)
            .collect();
        let (mut a, mut b) = (vec![0.0; phi.len()], vec![0.0; phi.len()]);
        super::super::apply_operator(&g, &kind, &phi, &mut a);
        level.apply(&phi, &mut b);
        assert_eq!(a, b);
    }

    /// The V-cycle is symmetric: xᵀ M y = yᵀ M x for random x, y (CG needs it).
    #[test]
    fn the_v_cycle_is_a_symmetric_operator() {
        let mut faces = [FaceBoundary::Closed; 6];
        faces[0] = FaceBoundary::Open;
        let g = grid(9, faces);
        let mut kind = vec![CellKind::Air; g.cell_count()];
        for c in (0..kind.len()).step_by(5) {
            kind[c] = CellKind::Solid;
        }
        let levels = hierarchy(&g, &kind);
        assert_eq!(levels.len(), 3);
        let air = |c: usize| kind[c].is_air() as u32 as f64;
        let x: Vec<f64> = (0..g.cell_count())
            .map(|c| air(c) * (((c * 13) % 7) as f64 - 3.0))
            .collect();
        let y: Vec<f64> = (0..g.cell_count())
            .map(|c| air(c) * (((c * 29) % 5) as f64 - 2.0))
            .collect();
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
        let xmy = dot(&x, &v_cycle(&levels, &y));
        let ymx = dot(&y, &v_cycle(&levels, &x));
        assert!(
            (xmy - ymx).abs() <= 1e-12 * xmy.abs().max(1.0),
            "{xmy} {ymx}"
        );
        assert!(dot(&x, &v_cycle(&levels, &x)) > 0.0);
    }
}
