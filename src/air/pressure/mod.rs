//! The pressure projection of Alg. 4.1 line 11 (Eq. 2.2: ∇·u = 0): its operator, the f64
//! reference solves ([`solve_cg`], [`multigrid::solve_pcg`]) and the GPU solve ([`gpu`]).
//!
//! The operator, shared by the CPU reference and the GPU solve (`shaders/air_cg_*.wgsl`):
//! the unknown is φ = p dτ/ρ_air per air cell, and for every air cell c
//!
//! ```text
//!   (A φ)_c = Σ_n (φ_c − φ_n)      over the six neighbours n of c that are air cells,
//!           + Σ φ_c                 over neighbours outside an open domain face (φ = 0 there),
//!   rhs_c   = −Δx² (∇·u)_c,         (∇·u)_c = Σ_axes (u_hi − u_lo) / Δx,
//! ```
//!
//! while solid cells, liquid cells and closed domain walls add nothing (Neumann: their faces
//! keep the boundary velocity). A is symmetric positive semi-definite; without an open face it
//! has the constant null space, and the reference removes the mean of the right-hand side so
//! the system is consistent. After the solve every *free* face (between two air cells, or
//! between an air cell and an open face) gets `u −= (φ_hi − φ_lo) / Δx`.
//!
//! Extensions of that definition (the GPU solve does the same):
//! - an air cell without a free face (walled in on all six sides) cannot change its
//!   divergence: its row of A is zero, so its right-hand side is set to 0 (it would make the
//!   system inconsistent) and its φ is 0;
//! - the null space is handled per connected air region ([`Regions`]): air cells joined
//!   through free faces between air cells form a region; a region that reaches an open face
//!   has φ = 0 beyond it (no null space), while a *closed* region (walled in by closed domain
//!   faces, solid, liquid or inlet cells) has its own constant null space and its own
//!   compatibility condition Σ_region rhs = 0 (the net flux through its walls must vanish).
//!   Before the solve the mean of the right-hand side over each closed region's solvable cells
//!   is removed from them (the projection onto the compatible space: the component of rhs in
//!   the null space of A is its per-region mean), and after it the mean of φ per closed region
//!   (φ is defined up to one constant per region; removing it keeps f32 precision for the
//!   gradient). With one mean over all closed cells instead, two sealed regions of different
//!   net divergence leave an inconsistent system on which CG stalls or breaks down (NaN).
//!
//! The GPU ([`crate::air::gpu::projection`]) labels the regions once at set-up, from the
//! static solid cells (every other cell counted as air: [`Regions::closed`] with
//! `passable = not solid`), and sums per closed region in a fixed order over the cells sorted
//! by region. Liquid cells change every step; a liquid body that splits one static region into
//! several, or seals one off from an open face, is not seen there (its parts share one mean or
//! none): the rhs of each part is then not mean-free. Labelling on the GPU each step would
//! need one propagation pass per cell of the longest path through the air (or a union-find
//! with atomics), more than the solve itself; the static labels cost nothing per step. This
//! twin labels the current air cells exactly (they agree whenever the liquid splits no region).

use super::fields::AirFields;
use super::grid::{AirGrid, Axis, CellKind, DomainFace, FaceBoundary};

pub mod multigrid;

pub use multigrid::Preconditioner;

/// What one pressure solve did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureReport {
    /// CG iterations run.
    pub iterations: u32,
    /// ‖r‖₂ / ‖rhs‖₂ at the end (0 when the right-hand side is zero).
    pub relative_residual: f64,
}

/// The neighbour of cell `(i, j, k)` one step along ±`axis`: `Ok(Some(cell))` inside the grid,
/// `Ok(None)` outside through an open face, `Err(())` outside through a closed face.
// The shared interface's signature (others call it); `Err(())` carries no error, only "wall".
#[allow(clippy::result_unit_err)]
pub fn neighbour(
    grid: &AirGrid,
    (i, j, k): (usize, usize, usize),
    axis: Axis,
    up: bool,
) -> Result<Option<usize>, ()> {
    let mut c = [i as i64, j as i64, k as i64];
    c[axis.index()] += if up { 1 } else { -1 };
    let n = grid.dims[axis.index()] as i64;
    if c[axis.index()] < 0 || c[axis.index()] >= n {
        let face = DomainFace::ALL[axis.index() * 2 + up as usize];
        return match grid.boundary(face) {
            FaceBoundary::Open => Ok(None),
            FaceBoundary::Closed => Err(()),
        };
    }
    Ok(Some(grid.cell_index(
        c[0] as usize,
        c[1] as usize,
        c[2] as usize,
    )))
}

/// Is face `(i, j, k)` of `axis` free, i.e. set by the projection? Free faces lie between two
/// air cells, or between an air cell and the outside of an open domain face.
pub fn face_is_free(
    grid: &AirGrid,
    kind: &[CellKind],
    axis: Axis,
    (i, j, k): (usize, usize, usize),
) -> bool {
    let a = axis.index();
    let idx = [i, j, k];
    let n = grid.dims[a] as usize;
    let cell = |m: usize| {
        let mut c = idx;
        c[a] = m;
        kind[grid.cell_index(c[0], c[1], c[2])]
    };
    let open = |face: DomainFace| grid.boundary(face) == FaceBoundary::Open;
    if idx[a] == 0 {
        open(DomainFace::ALL[a * 2]) && cell(0).is_air()
    } else if idx[a] == n {
        open(DomainFace::ALL[a * 2 + 1]) && cell(n - 1).is_air()
    } else {
        cell(idx[a] - 1).is_air() && cell(idx[a]).is_air()
    }
}

/// (∇·u)_c per cell [1/s]; 0 outside air cells.
pub fn divergence(grid: &AirGrid, fields: &AirFields<f64>) -> Vec<f64> {
    let mut div = vec![0.0; grid.cell_count()];
    for (c, d) in div.iter_mut().enumerate() {
        if !fields.kind[c].is_air() {
            continue;
        }
        let (i, j, k) = grid.cell_coords(c);
        let mut sum = 0.0;
        for axis in Axis::ALL {
            let mut hi = [i, j, k];
            hi[axis.index()] += 1;
            let u = &fields.velocity[axis.index()];
            sum +=
                u[grid.face_index(axis, hi[0], hi[1], hi[2])] - u[grid.face_index(axis, i, j, k)];
        }
        *d = sum / grid.dx;
    }
    div
}

/// `A φ` of the module comment.
pub fn apply_operator(grid: &AirGrid, kind: &[CellKind], phi: &[f64], out: &mut [f64]) {
    for c in 0..grid.cell_count() {
        if !kind[c].is_air() {
            out[c] = 0.0;
            continue;
        }
        let coords = grid.cell_coords(c);
        let mut sum = 0.0;
        for axis in Axis::ALL {
            for up in [false, true] {
                match neighbour(grid, coords, axis, up) {
                    Ok(Some(n)) if kind[n].is_air() => sum += phi[c] - phi[n],
                    Ok(None) => sum += phi[c],
                    _ => {}
                }
            }
        }
        out[c] = sum;
    }
}

/// Does any air cell touch an open face (so A is definite)?
pub fn has_dirichlet(grid: &AirGrid, kind: &[CellKind]) -> bool {
    (0..grid.cell_count()).any(|c| {
        kind[c].is_air()
            && Axis::ALL.iter().any(|&a| {
                [false, true]
                    .iter()
                    .any(|&up| neighbour(grid, grid.cell_coords(c), a, up) == Ok(None))
            })
    })
}

/// Is air cell `c` solvable, i.e. does it have at least one free face (module comment)?
pub fn is_solvable(grid: &AirGrid, kind: &[CellKind], c: usize) -> bool {
    kind[c].is_air()
        && Axis::ALL.iter().any(|&a| {
            [false, true]
                .iter()
                .any(|&up| match neighbour(grid, grid.cell_coords(c), a, up) {
                    Ok(Some(n)) => kind[n].is_air(),
                    Ok(None) => true,
                    Err(()) => false,
                })
        })
}

/// Marks a cell outside every closed region in [`Regions::of_cell`] (`u32::MAX`, the GPU's
/// `AIR_REGION_NONE`).
pub const REGION_NONE: u32 = u32::MAX;

/// The closed connected regions of a set of cells (module comment).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Regions {
    /// Per cell: the index of its closed region, or [`REGION_NONE`] (not passable, or in a
    /// region that reaches an open face).
    pub of_cell: Vec<u32>,
    /// The cells of each closed region, in ascending cell order; regions numbered in the
    /// order of their lowest cell.
    pub cells: Vec<Vec<usize>>,
}

impl Regions {
    /// The closed regions of the cells where `passable`, connected through the faces between
    /// two passable cells (breadth-first from the lowest unlabelled cell, so the numbering is
    /// deterministic). A region with a passable cell on an open domain face is not closed.
    pub fn closed(grid: &AirGrid, passable: impl Fn(usize) -> bool) -> Regions {
        let n = grid.cell_count();
        let mut seen = vec![false; n];
        let mut of_cell = vec![REGION_NONE; n];
        let mut cells = Vec::new();
        let mut queue = std::collections::VecDeque::new();
        for start in 0..n {
            if seen[start] || !passable(start) {
                continue;
            }
            seen[start] = true;
            queue.push_back(start);
            let mut members = Vec::new();
            let mut open = false;
            while let Some(c) = queue.pop_front() {
                members.push(c);
                for axis in Axis::ALL {
                    for up in [false, true] {
                        match neighbour(grid, grid.cell_coords(c), axis, up) {
                            Ok(Some(m)) if !seen[m] && passable(m) => {
                                seen[m] = true;
                                queue.push_back(m);
                            }
                            Ok(None) => open = true,
                            _ => {}
                        }
                    }
                }
            }
            if !open {
                members.sort_unstable();
                for &c in &members {
                    of_cell[c] = cells.len() as u32;
                }
                cells.push(members);
            }
        }
        Regions { of_cell, cells }
    }

    /// The closed regions of the air cells of `kind` (the exact labelling of this step).
    pub fn of_air(grid: &AirGrid, kind: &[CellKind]) -> Regions {
        Regions::closed(grid, |c| kind[c].is_air())
    }
}

/// Right-hand side `−Δx² ∇·u` on solvable air cells, its mean removed per closed region
/// (module comment).
pub fn right_hand_side(grid: &AirGrid, fields: &AirFields<f64>) -> Vec<f64> {
    let kind = &fields.kind;
    let mut rhs: Vec<f64> = divergence(grid, fields)
        .iter()
        .enumerate()
        .map(|(c, d)| {
            if is_solvable(grid, kind, c) {
                -grid.dx * grid.dx * d
            } else {
                0.0
            }
        })
        .collect();
    remove_mean(grid, kind, &mut rhs);
    rhs
}

/// Subtracts from the solvable cells of each closed air region their mean over that region
/// (the null space of A, one constant per closed region; regions reaching an open face keep
/// their values).
pub fn remove_mean(grid: &AirGrid, kind: &[CellKind], values: &mut [f64]) {
    remove_region_means(grid, kind, &Regions::of_air(grid, kind), values);
}

/// [`remove_mean`] over given regions (the GPU's static ones, say); cells outside them and
/// cells that are not solvable keep their values.
pub fn remove_region_means(
    grid: &AirGrid,
    kind: &[CellKind],
    regions: &Regions,
    values: &mut [f64],
) {
    for members in &regions.cells {
        let cells: Vec<usize> = members
            .iter()
            .copied()
            .filter(|&c| is_solvable(grid, kind, c))
            .collect();
        if !cells.is_empty() {
            let mean = cells.iter().map(|&c| values[c]).sum::<f64>() / cells.len() as f64;
            for &c in &cells {
                values[c] -= mean;
            }
        }
    }
}

/// Plain conjugate gradients on `A φ = rhs` (f64), from φ = 0, stopping at
/// ‖r‖ ≤ `tolerance`·‖rhs‖ or after `max_iterations`.
pub fn solve_cg(
    grid: &AirGrid,
    kind: &[CellKind],
    rhs: &[f64],
    tolerance: f64,
    max_iterations: u32,
) -> (Vec<f64>, PressureReport) {
    let n = grid.cell_count();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut phi = vec![0.0; n];
    let mut r = rhs.to_vec();
    let norm_b = dot(rhs, rhs).sqrt();
    if norm_b == 0.0 {
        return (
            phi,
            PressureReport {
                iterations: 0,
                relative_residual: 0.0,
            },
        );
    }
    let mut d = r.clone();
    let mut q = vec![0.0; n];
    let mut rr = dot(&r, &r);
    let mut iterations = 0;
    while iterations < max_iterations && rr.sqrt() > tolerance * norm_b {
        apply_operator(grid, kind, &d, &mut q);
        let dq = dot(&d, &q);
        if dq <= 0.0 {
            break;
        }
        let alpha = rr / dq;
        for c in 0..n {
            phi[c] += alpha * d[c];
            r[c] -= alpha * q[c];
        }
        let rr_new = dot(&r, &r);
        let beta = rr_new / rr;
        for c in 0..n {
            d[c] = r[c] + beta * d[c];
        }
        rr = rr_new;
        iterations += 1;
    }
    (
        phi,
        PressureReport {
            iterations,
            relative_residual: rr.sqrt() / norm_b,
        },
    )
}

/// Subtract ∇φ from every free face (the second half of the projection).
pub fn subtract_gradient(grid: &AirGrid, fields: &mut AirFields<f64>, phi: &[f64]) {
    for axis in Axis::ALL {
        let a = axis.index();
        for f in 0..grid.face_count(axis) {
            let (i, j, k) = grid.face_coords(axis, f);
            if !face_is_free(grid, &fields.kind, axis, (i, j, k)) {
                continue;
            }
            let idx = [i, j, k];
            let at = |m: i64| -> f64 {
                if m < 0 || m >= grid.dims[a] as i64 {
                    0.0
                } else {
                    let mut c = idx;
                    c[a] = m as usize;
                    phi[grid.cell_index(c[0], c[1], c[2])]
                }
            };
            let m = idx[a] as i64;
            fields.velocity[a][f] -= (at(m) - at(m - 1)) / grid.dx;
        }
    }
}

/// The whole projection on the reference fields: right-hand side, plain CG, gradient.
pub fn project(
    grid: &AirGrid,
    fields: &mut AirFields<f64>,
    tolerance: f64,
    max_iterations: u32,
) -> PressureReport {
    project_with(
        grid,
        fields,
        tolerance,
        max_iterations,
        Preconditioner::None,
    )
    .1
}

/// The projection with the chosen preconditioner (the f64 twin of [`gpu::Projection`]):
/// right-hand side, (MG-)PCG, mean removal of φ per closed region, gradient. Returns φ.
pub fn project_with(
    grid: &AirGrid,
    fields: &mut AirFields<f64>,
    tolerance: f64,
    max_iterations: u32,
    preconditioner: Preconditioner,
) -> (Vec<f64>, PressureReport) {
    let rhs = right_hand_side(grid, fields);
    let levels = match preconditioner {
        Preconditioner::None => vec![multigrid::finest_level(grid, &fields.kind)],
        Preconditioner::Multigrid => multigrid::hierarchy(grid, &fields.kind),
    };
    let (mut phi, report) =
        multigrid::solve_pcg(&levels, &rhs, tolerance, max_iterations, preconditioner);
    remove_mean(grid, &fields.kind, &mut phi);
    subtract_gradient(grid, fields, &phi);
    (phi, report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn projection_removes_divergence_in_a_closed_box() {
        let grid = AirGrid::new(
            DVec3::ZERO,
            DVec3::splat(0.8),
            0.05,
            2,
            [FaceBoundary::Closed; 6],
        );
        let mut f = AirFields::<f64>::uniform(&grid, 20.0, 0.0);
        // A divergent blob of y velocity on interior faces.
        for (fi, u) in f.velocity[1].iter_mut().enumerate() {
            let (i, j, k) = grid.face_coords(Axis::Y, fi);
            if j > 0 && j < grid.ny() {
                *u = ((i * 7 + j * 3 + k) % 5) as f64 * 0.1;
            }
        }
        let report = project(&grid, &mut f, 1e-10, 500);
        assert!(report.relative_residual <= 1e-10, "{report:?}");
        let div = divergence(&grid, &f);
        let max = div.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        assert!(max * grid.dx < 1e-8, "max divergence {max}");
    }
}
