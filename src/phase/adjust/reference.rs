//! The CPU twin of the adjustment passes (`shaders/phase_adjust_*.wgsl`): the same proposals
//! from the same f32 data (distances, weight sums and differences in f32, as the GPU computes
//! them, so that both pick the same pairs), the same accept rule, and the operations applied
//! in f64.

use glam::{DVec3, Vec3, Vec4};

use super::{AdjustParams, FULL_WEIGHT, NONE};
use crate::sim::gpu::grid::NeighbourGrid;

/// The particle state the adjustment reads, in the order of the grid's slots (state A after
/// a step): `position` xyz and mass weight w, `velocity` xyz and the material index as `u32`
/// bits in w.
#[derive(Clone, Copy, Debug)]
pub struct AdjustInput<'a> {
    pub position: &'a [Vec4],
    pub velocity: &'a [Vec4],
    pub temperature: &'a [f32],
    pub concentration: &'a [f32],
}

/// A neighbour grid over the particles: `ends[c]` = end of cell c in slot order (the
/// solver's `cells` after a step).
#[derive(Clone, Copy, Debug)]
pub struct CellList<'a> {
    pub grid: NeighbourGrid,
    pub ends: &'a [u32],
}

impl CellList<'_> {
    /// The slots of cell `c`.
    fn slots(&self, c: usize) -> std::ops::Range<usize> {
        let begin = if c == 0 { 0 } else { self.ends[c - 1] as usize };
        begin..self.ends[c] as usize
    }
}

/// What one accepted pair does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// w_i + w_j ≤ 1: the proposer takes the partner's mass (Eq. 4.12), the partner dies.
    Merge,
    /// The larger particle gives mass to the smaller until both are equal.
    Redistribute,
}

/// An accepted operation: `proposer` i and its `partner` j.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Operation {
    pub proposer: u32,
    pub partner: u32,
    pub kind: Kind,
}

/// The adjusted state (f64) and the operations, by proposer index.
#[derive(Clone, Debug)]
pub struct Adjusted {
    pub position: Vec<DVec3>,
    pub weight: Vec<f64>,
    pub velocity: Vec<DVec3>,
    pub temperature: Vec<f64>,
    pub concentration: Vec<f64>,
    pub operations: Vec<Operation>,
}

impl Adjusted {
    /// Particles left alive (w > 0).
    pub fn live_count(&self) -> usize {
        self.weight.iter().filter(|&&w| w > 0.0).count()
    }
}

fn material(v: Vec4) -> u32 {
    v.w.to_bits()
}

/// The proposal of particle `i` (`phase_adjust_propose`): the partner, or [`NONE`].
pub fn propose(
    input: &AdjustInput,
    cells: &CellList,
    i: usize,
    radius: f32,
    threshold: f32,
) -> u32 {
    let pi = input.position[i];
    let wi = pi.w;
    if wi <= 0.0 || wi >= FULL_WEIGHT {
        return NONE;
    }
    let mi = material(input.velocity[i]);
    let g = &cells.grid;
    let c = ((pi.truncate() - g.origin) / g.h)
        .floor()
        .as_ivec3()
        .clamp(glam::IVec3::ZERO, g.dims.as_ivec3() - 1);
    let r2 = radius * radius;
    // (w, index) of the best merge and redistribution partners so far.
    let mut merge = (f32::INFINITY, NONE);
    let mut spread = (f32::NEG_INFINITY, NONE);
    for dz in -1..=1 {
        for dy in -1..=1 {
            for dx in -1..=1 {
                let q = c + glam::IVec3::new(dx, dy, dz);
                if q.cmplt(glam::IVec3::ZERO).any() || q.cmpge(g.dims.as_ivec3()).any() {
                    continue;
                }
                let cell = q.x as usize
                    + g.dims.x as usize * (q.y as usize + g.dims.y as usize * q.z as usize);
                for j in cells.slots(cell) {
                    let pj = input.position[j];
                    let wj = pj.w;
                    if j == i || wj <= 0.0 || material(input.velocity[j]) != mi {
                        continue;
                    }
                    let d: Vec3 = pi.truncate() - pj.truncate();
                    if d.dot(d) >= r2 {
                        continue;
                    }
                    let j = j as u32;
                    if wi + wj <= 1.0 {
                        if wj < merge.0 || (wj == merge.0 && j < merge.1) {
                            merge = (wj, j);
                        }
                    } else if (wi - wj).abs() > threshold
                        && (wj > spread.0 || (wj == spread.0 && j < spread.1))
                    {
                        spread = (wj, j);
                    }
                }
            }
        }
    }
    if merge.1 != NONE {
        merge.1
    } else {
        spread.1
    }
}

/// Every particle's proposal, the accepted pairs (`phase_adjust_accept`) and the adjusted
/// state (`phase_adjust_apply`, in f64). `spacing` is s; nothing changes when
/// `params.enabled` is false.
pub fn adjust(
    input: &AdjustInput,
    cells: &CellList,
    spacing: f32,
    params: &AdjustParams,
) -> Adjusted {
    let n = input.position.len();
    let mut out = Adjusted {
        position: input
            .position
            .iter()
            .map(|p| p.truncate().as_dvec3())
            .collect(),
        weight: input.position.iter().map(|p| p.w as f64).collect(),
        velocity: input
            .velocity
            .iter()
            .map(|v| v.truncate().as_dvec3())
            .collect(),
        temperature: input.temperature.iter().map(|&t| t as f64).collect(),
        concentration: input.concentration.iter().map(|&c| c as f64).collect(),
        operations: Vec::new(),
    };
    if !params.enabled {
        return out;
    }
    let radius = params.radius(spacing, cells.grid.h);
    let threshold = params.redistribute_threshold as f32;
    let target: Vec<u32> = (0..n)
        .map(|i| propose(input, cells, i, radius, threshold))
        .collect();
    // slot[j] = the smallest proposer of j (the GPU's atomicMin).
    let mut slot = vec![NONE; n];
    for (i, &t) in target.iter().enumerate() {
        if t != NONE {
            slot[t as usize] = slot[t as usize].min(i as u32);
        }
    }
    for (i, &j) in target.iter().enumerate() {
        if !accepted(&target, &slot, i as u32) {
            continue;
        }
        let (wi, wj) = (input.position[i].w, input.position[j as usize].w);
        let kind = if wi + wj <= 1.0 {
            Kind::Merge
        } else {
            Kind::Redistribute
        };
        apply(&mut out, i, j as usize, kind);
        out.operations.push(Operation {
            proposer: i as u32,
            partner: j,
            kind,
        });
    }
    out
}

/// The accept rule: i won its partner's slot, the partner proposed nobody (or proposed i and
/// i is the smaller index) and nobody but the partner proposed i.
pub fn accepted(target: &[u32], slot: &[u32], i: u32) -> bool {
    let j = target[i as usize];
    if j == NONE || slot[j as usize] != i {
        return false;
    }
    let back = target[j as usize];
    let si = slot[i as usize];
    (back == NONE || (back == i && i < j)) && (si == NONE || si == j)
}

/// Applies accepted `operations` (of [`adjust`], indices into `s`) to a state the caller holds
/// in f64, e.g. the weights of an f64 pipeline that [`adjust`]'s f32 input would round (the
/// decisions are the f32 ones, the arithmetic is [`adjust`]'s own).
pub fn apply_operations(s: &mut Adjusted, operations: &[Operation]) {
    for op in operations {
        apply(s, op.proposer as usize, op.partner as usize, op.kind);
    }
}

/// Merges or redistributes i and j in `s` (each particle in one operation only, so the
/// order of the operations does not matter).
fn apply(s: &mut Adjusted, i: usize, j: usize, kind: Kind) {
    let (wi, wj) = (s.weight[i], s.weight[j]);
    match kind {
        Kind::Merge => {
            // Eq. 4.12 and the w-weighted averages of the other quantities.
            let w = wi + wj;
            s.position[i] = (s.position[i] * wi + s.position[j] * wj) / w;
            s.velocity[i] = (s.velocity[i] * wi + s.velocity[j] * wj) / w;
            s.temperature[i] = (s.temperature[i] * wi + s.temperature[j] * wj) / w;
            s.concentration[i] = (s.concentration[i] * wi + s.concentration[j] * wj) / w;
            s.weight[i] = w;
            s.weight[j] = 0.0;
        }
        Kind::Redistribute => {
            let (big, small) = if wi > wj { (i, j) } else { (j, i) };
            let (wb, ws) = (s.weight[big], s.weight[small]);
            let half = 0.5 * (wb + ws);
            let dw = wb - half;
            let w = ws + dw;
            s.velocity[small] = (s.velocity[small] * ws + s.velocity[big] * dw) / w;
            s.temperature[small] = (s.temperature[small] * ws + s.temperature[big] * dw) / w;
            s.concentration[small] = (s.concentration[small] * ws + s.concentration[big] * dw) / w;
            // Both at exactly the same weight (P2).
            s.weight[small] = half;
            s.weight[big] = half;
        }
    }
}

/// The CPU model of the solver's grid build: the particles with w > 0 by cell, then by
/// index, as `order` (indices into `position`), and the end of each cell in that order.
pub fn sort_into_cells(grid: &NeighbourGrid, position: &[Vec4]) -> (Vec<u32>, Vec<u32>) {
    let mut order: Vec<u32> = (0..position.len() as u32)
        .filter(|&i| position[i as usize].w > 0.0)
        .collect();
    order.sort_by_key(|&i| (grid.cell_of(position[i as usize].truncate()), i));
    let mut ends = vec![0u32; grid.cell_count as usize];
    for &i in &order {
        ends[grid.cell_of(position[i as usize].truncate()) as usize] += 1;
    }
    let mut total = 0;
    for e in &mut ends {
        total += *e;
        *e = total;
    }
    (order, ends)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::UVec3;

    /// Two particles of material 0, 0.01 m apart, in a grid of 4³ cells of 0.04 m.
    fn pair(wi: f32, wj: f32) -> Adjusted {
        let grid = NeighbourGrid {
            origin: Vec3::ZERO,
            h: 0.04,
            dims: UVec3::splat(4),
            cell_count: 64,
        };
        let position = [
            Vec4::new(0.05, 0.05, 0.05, wi),
            Vec4::new(0.06, 0.05, 0.05, wj),
        ];
        let velocity = [
            Vec4::new(1.0, 0.0, 0.0, f32::from_bits(0)),
            Vec4::new(0.0, 2.0, 0.0, f32::from_bits(0)),
        ];
        let (order, ends) = sort_into_cells(&grid, &position);
        assert_eq!(order, [0, 1]);
        let input = AdjustInput {
            position: &position,
            velocity: &velocity,
            temperature: &[10.0, 40.0],
            concentration: &[0.0, 1.0],
        };
        let cells = CellList { grid, ends: &ends };
        adjust(&input, &cells, 0.01, &AdjustParams::default())
    }

    #[test]
    fn two_small_particles_merge_by_eq_4_12() {
        let a = pair(0.25, 0.5);
        assert_eq!(a.operations.len(), 1);
        assert_eq!(a.operations[0].kind, Kind::Merge);
        assert_eq!(a.operations[0].proposer, 0);
        assert_eq!(a.weight[1], 0.0);
        assert!((a.weight[0] - 0.75).abs() < 1e-7);
        // x_n = (0.05·0.25 + 0.06·0.5) / 0.75; T = (10·0.25 + 40·0.5) / 0.75 = 30.
        let x = (0.05f32 as f64 * 0.25 + 0.06f32 as f64 * 0.5) / 0.75;
        assert!((a.position[0].x - x).abs() < 1e-12);
        assert!((a.temperature[0] - 30.0).abs() < 1e-9);
        assert!((a.velocity[0] - DVec3::new(1.0 / 3.0, 4.0 / 3.0, 0.0)).length() < 1e-7);
    }

    #[test]
    fn unequal_full_particles_redistribute() {
        // 0.4 + 0.9 > 1, |0.4 − 0.9| > 0.2: 0.25 moves from j to i, both at 0.65.
        let a = pair(0.4, 0.9);
        assert_eq!(a.operations[0].kind, Kind::Redistribute);
        assert!((a.weight[0] - 0.65).abs() < 1e-7 && (a.weight[1] - 0.65).abs() < 1e-7);
        // T_i = (0.4·10 + 0.25·40) / 0.65, j keeps its T.
        assert!((a.temperature[0] - (0.4 * 10.0 + 0.25 * 40.0) / 0.65).abs() < 1e-6);
        assert_eq!(a.temperature[1], 40.0);
        assert_eq!(a.position[0].x, 0.05f32 as f64);
        // Close weights do nothing.
        assert!(pair(0.7, 0.8).operations.is_empty());
        // Full particles do not propose.
        assert!(pair(1.0, 1.0).operations.is_empty());
    }
}
