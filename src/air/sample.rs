//! Sampling the air grid at any point (the CPU twins of `shaders/common/air_sample.wgsl`):
//! what the air renderer and the air's stream feathers read.

use glam::DVec3;

use super::{AirFields, AirGrid, Axis, CellKind};

/// The eight trilinear corners around grid coordinate `g` (in units of the sampled lattice,
/// node 0 at 0), clamped to `[0, top]`: (node, weight).
fn corners(g: DVec3, top: [i64; 3]) -> impl Iterator<Item = ([usize; 3], f64)> {
    let base = g.floor();
    let f = g - base;
    let i0 = [base.x as i64, base.y as i64, base.z as i64];
    (0..8u32).map(move |c| {
        let o = [c & 1, (c >> 1) & 1, (c >> 2) & 1];
        let mut w = 1.0;
        let mut q = [0usize; 3];
        for a in 0..3 {
            w *= if o[a] == 1 { f[a] } else { 1.0 - f[a] };
            q[a] = (i0[a] + o[a] as i64).clamp(0, top[a]) as usize;
        }
        (q, w)
    })
}

/// The cell fields at `p` (`air_sample_cells` in common/air_sample.wgsl): (T_c, ρ_c, coverage),
/// trilinear over the air and inlet cells, coverage their weight; (0, 0, 0) where none is near.
pub fn sample_cells(grid: &AirGrid, fields: &AirFields<f64>, p: DVec3) -> (f64, f64, f64) {
    let g = (p - grid.origin) / grid.dx - 0.5;
    let top = [
        grid.nx() as i64 - 1,
        grid.ny() as i64 - 1,
        grid.nz() as i64 - 1,
    ];
    let (mut t, mut rho, mut w_sum) = (0.0, 0.0, 0.0);
    for (q, w) in corners(g, top) {
        let c = grid.cell_index(q[0], q[1], q[2]);
        if matches!(fields.kind[c], CellKind::Air | CellKind::Inlet) && w > 0.0 {
            t += w * fields.temperature[c];
            rho += w * fields.vapour[c];
            w_sum += w;
        }
    }
    if w_sum <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    (t / w_sum, rho / w_sum, w_sum)
}

/// The air velocity at `p` (`air_velocity_at` in common/air_sample.wgsl): each component
/// trilinear on its own staggered grid, clamped at the grid's edge.
pub fn velocity_at(grid: &AirGrid, velocity: &[Vec<f64>; 3], p: DVec3) -> DVec3 {
    let mut out = DVec3::ZERO;
    for axis in Axis::ALL {
        let a = axis.index();
        let mut shift = DVec3::splat(0.5);
        shift[a] = 0.0;
        let g = (p - grid.origin) / grid.dx - shift;
        let d = grid.face_dims(axis);
        let top = [d.x as i64 - 1, d.y as i64 - 1, d.z as i64 - 1];
        out[a] = corners(g, top)
            .map(|(q, w)| w * velocity[a][grid.face_index(axis, q[0], q[1], q[2])])
            .sum();
    }
    out
}

/// Whether `p` lies in the grid box outside solid cells (`air_holds` in air_sample.wgsl).
pub fn holds(grid: &AirGrid, kind: &[CellKind], p: DVec3) -> bool {
    let g = (p - grid.origin) / grid.dx;
    let dims = grid.dims.as_dvec3();
    if g.cmplt(DVec3::ZERO).any() || g.cmpge(dims).any() {
        return false;
    }
    let c = grid.cell_index(g.x as usize, g.y as usize, g.z as usize);
    kind[c] != CellKind::Solid
}
