//! The f64 twin of the air passes of Alg. 4.1 lines 7–8 (`src/air/gpu/classify.rs`,
//! `src/air/gpu/forces.rs`): cell classification, vorticity confinement [FSJ01], buoyancy
//! (Eq. 4.3, implementation form of design note A2) and the boundary faces. Each function does
//! what one GPU pass does, in the same order of operations, so tests compare pass by pass.
//!
//! The step, as the GPU encodes it ([`forces_step`]):
//! 1. [`classify`] (line 7): kinds, boundary velocities of liquid and inlet cells, the inlets'
//!    T_c and ρ_c;
//! 2. [`enforce_boundary`] (line 8, "enforce boundary conditions"): every face that is not free
//!    gets its boundary velocity, before the curl so that ω next to walls sees them;
//! 3. [`curl`] and [`confinement`]: ω = ∇×u at cell centres, N = ∇|ω| / |∇|ω||,
//!    f = ε Δx (N × ω) [FSJ01 Eq. 11–12];
//! 4. [`apply_forces`] (line 8, "add forces"): u += Δτ (a_buoy + f) on free faces only.
//!
//! Forces touch free faces only and the boundary pass the others, so after the step every
//! non-free face holds exactly its boundary velocity (design note G2) and the projection, which
//! also changes free faces only, keeps it.

use glam::{DVec3, UVec3};

use crate::air::grid::{AirGrid, Axis, CellKind, DomainFace, FaceBoundary};
use crate::air::params::{AirInlet, AirParams};
use crate::air::pressure::face_is_free;
use crate::air::AirFields;

/// Below this |∇|ω|| [1/(m s)] the confinement direction N fades out (the "small number to
/// prevent division by zero" of [FSJ01] Eq. 11): far below any resolved gradient (ω of
/// 1e-3 1/s over a cell of 1 m still gives 1e-3) and far above f32 underflow. Used by the GPU
/// pass too (`FORCES_CONFINE_TINY`).
pub const CONFINE_TINY: f64 = 1e-10;

/// The SPH side of the classification: the neighbour grid's cell ends and the particles'
/// velocities in sorted order, as `SolverBuffers::cells` and `SortedState::velocity` hold them.
#[derive(Clone, Debug, PartialEq)]
pub struct SphCells {
    /// Cells of the SPH grid along x, y, z (cell size h, same origin as the air grid).
    pub dims: UVec3,
    /// `ends[c]`: the end of SPH cell c in the sorted order (inclusive prefix sum of counts).
    pub ends: Vec<u32>,
    /// Velocity of each particle in sorted order [m/s].
    pub velocity: Vec<DVec3>,
}

impl SphCells {
    /// The counting sort of the SPH neighbour grid on the CPU (`sph_grid_*`): particles at
    /// `positions` with `velocities`, sorted by the cell of size `h` from `origin` that holds
    /// them (clamped to the grid, as `cell_coord` in common/sph.wgsl), stable within a cell.
    pub fn sort(
        origin: DVec3,
        h: f64,
        dims: UVec3,
        positions: &[DVec3],
        velocities: &[DVec3],
    ) -> SphCells {
        let n_cells = (dims.x * dims.y * dims.z) as usize;
        let cell = |p: DVec3| -> usize {
            let q = ((p - origin) / h).floor();
            let c = [q.x, q.y, q.z];
            let d = [dims.x, dims.y, dims.z];
            let mut idx = [0usize; 3];
            for a in 0..3 {
                idx[a] = (c[a].max(0.0) as usize).min(d[a] as usize - 1);
            }
            idx[0] + dims.x as usize * (idx[1] + dims.y as usize * idx[2])
        };
        let mut order: Vec<(usize, usize)> = positions
            .iter()
            .enumerate()
            .map(|(i, &p)| (cell(p), i))
            .collect();
        order.sort();
        let mut counts = vec![0u32; n_cells];
        for &(c, _) in &order {
            counts[c] += 1;
        }
        let mut ends = Vec::with_capacity(n_cells);
        let mut sum = 0u32;
        for c in counts {
            sum += c;
            ends.push(sum);
        }
        SphCells {
            dims,
            ends,
            velocity: order.iter().map(|&(_, i)| velocities[i]).collect(),
        }
    }

    /// The sorted velocity buffer's contents (`vec4<f32>`: velocity, material bits 0).
    pub fn velocity_gpu(&self) -> Vec<[f32; 4]> {
        self.velocity
            .iter()
            .map(|v| [v.x as f32, v.y as f32, v.z as f32, 0.0])
            .collect()
    }
}

/// Alg. 4.1 line 7 on every cell: Solid where `solid[c]`; else Inlet where an inlet holds the
/// cell centre (the first in the list wins; T_c and ρ_c take the inlet's values); else Liquid
/// where at least one particle lies in the cell's k³ SPH cells (clamped at the SPH grid's end),
/// with the particles' mean velocity; else Air. `cell_velocity` is zero in air and solid cells.
pub fn classify(
    grid: &AirGrid,
    solid: &[bool],
    inlets: &[AirInlet],
    sph: &SphCells,
    fields: &mut AirFields<f64>,
) {
    let k = grid.k as usize;
    let sd = [
        sph.dims.x as usize,
        sph.dims.y as usize,
        sph.dims.z as usize,
    ];
    for (c, &is_solid) in solid.iter().enumerate().take(grid.cell_count()) {
        let (i, j, kk) = grid.cell_coords(c);
        fields.cell_velocity[c] = [0.0; 3];
        if is_solid {
            fields.kind[c] = CellKind::Solid;
            continue;
        }
        let centre = grid.cell_centre(i, j, kk);
        if let Some(inlet) = inlets.iter().find(|n| n.shape.contains(centre, grid.dx)) {
            fields.kind[c] = CellKind::Inlet;
            fields.cell_velocity[c] = inlet.velocity.to_array();
            fields.temperature[c] = inlet.temperature;
            fields.vapour[c] = inlet.vapour;
            continue;
        }
        // The k³ SPH cells as k² rows of k contiguous cells (one sorted range per row).
        let (x0, x1) = (k * i, (k * i + k).min(sd[0]));
        let mut sum = DVec3::ZERO;
        let mut count = 0u32;
        if x0 < x1 {
            for sz in k * kk..(k * kk + k).min(sd[2]) {
                for sy in k * j..(k * j + k).min(sd[1]) {
                    let first = x0 + sd[0] * (sy + sd[1] * sz);
                    let last = x1 - 1 + sd[0] * (sy + sd[1] * sz);
                    let begin = if first > 0 { sph.ends[first - 1] } else { 0 };
                    for p in begin..sph.ends[last] {
                        sum += sph.velocity[p as usize];
                        count += 1;
                    }
                }
            }
        }
        if count > 0 {
            fields.kind[c] = CellKind::Liquid;
            fields.cell_velocity[c] = (sum / count as f64).to_array();
        } else {
            fields.kind[c] = CellKind::Air;
        }
    }
}

/// The boundary velocity of every face that is not free (`pressure::face_is_free`): closed
/// domain walls 0; a face touching a solid cell 0 (rigid bodies are at rest, so neither the air
/// nor the liquid crosses them); between air (or the outside of an open face) and a liquid or
/// inlet cell, that cell's `cell_velocity` along the face normal; between two liquid/inlet
/// cells the mean of theirs.
pub fn enforce_boundary(grid: &AirGrid, fields: &mut AirFields<f64>) {
    for axis in Axis::ALL {
        let a = axis.index();
        for f in 0..grid.face_count(axis) {
            let (i, j, k) = grid.face_coords(axis, f);
            if face_is_free(grid, &fields.kind, axis, (i, j, k)) {
                continue;
            }
            let idx = [i, j, k];
            let n = grid.dims[a] as usize;
            let cell = |m: usize| {
                let mut c = idx;
                c[a] = m;
                grid.cell_index(c[0], c[1], c[2])
            };
            let lo = (idx[a] > 0).then(|| cell(idx[a] - 1));
            let hi = (idx[a] < n).then(|| cell(idx[a]));
            let wall_closed = (lo.is_none()
                && grid.boundary(DomainFace::ALL[a * 2]) == FaceBoundary::Closed)
                || (hi.is_none()
                    && grid.boundary(DomainFace::ALL[a * 2 + 1]) == FaceBoundary::Closed);
            let moving = |c: usize| !fields.kind[c].is_air();
            let solid = |c: Option<usize>| c.is_some_and(|c| fields.kind[c] == CellKind::Solid);
            let u = if wall_closed || solid(lo) || solid(hi) {
                0.0
            } else {
                let vel = |c: usize| fields.cell_velocity[c][a];
                match (lo.filter(|&c| moving(c)), hi.filter(|&c| moving(c))) {
                    (Some(l), Some(h)) => 0.5 * (vel(l) + vel(h)),
                    (Some(c), None) | (None, Some(c)) => vel(c),
                    // Not free but no non-air cell: cannot happen (kept at 0).
                    (None, None) => 0.0,
                }
            };
            fields.velocity[a][f] = u;
        }
    }
}

/// The cell-centred velocity: each component the mean of the cell's two faces on its axis.
pub fn centre_velocity(grid: &AirGrid, fields: &AirFields<f64>) -> Vec<DVec3> {
    (0..grid.cell_count())
        .map(|c| {
            let (i, j, k) = grid.cell_coords(c);
            let mut v = [0.0; 3];
            for axis in Axis::ALL {
                let a = axis.index();
                let mut hi = [i, j, k];
                hi[a] += 1;
                let u = &fields.velocity[a];
                v[a] = 0.5
                    * (u[grid.face_index(axis, i, j, k)]
                        + u[grid.face_index(axis, hi[0], hi[1], hi[2])]);
            }
            DVec3::from_array(v)
        })
        .collect()
}

/// ∂q/∂x_b at cell `(i, j, k)` of a cell-centred field: central differences inside, one-sided
/// at the grid's edge, 0 along an axis of one cell.
fn derivative<T>(grid: &AirGrid, q: &[T], (i, j, k): (usize, usize, usize), b: usize) -> T
where
    T: Copy + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T> + Default,
{
    let n = grid.dims[b] as usize;
    if n < 2 {
        return T::default();
    }
    let idx = [i, j, k];
    let at = |m: usize| {
        let mut c = idx;
        c[b] = m;
        q[grid.cell_index(c[0], c[1], c[2])]
    };
    let m = idx[b];
    let (lo, hi) = (m.saturating_sub(1), (m + 1).min(n - 1));
    (at(hi) - at(lo)) * (1.0 / ((hi - lo) as f64 * grid.dx))
}

/// ω = ∇×u at every cell centre ([FSJ01] Eq. 10), from the centre velocities by
/// [`derivative`].
pub fn curl(grid: &AirGrid, fields: &AirFields<f64>) -> Vec<DVec3> {
    let uc = centre_velocity(grid, fields);
    (0..grid.cell_count())
        .map(|c| {
            let ijk = grid.cell_coords(c);
            let dx = derivative(grid, &uc, ijk, 0);
            let dy = derivative(grid, &uc, ijk, 1);
            let dz = derivative(grid, &uc, ijk, 2);
            DVec3::new(dy.z - dz.y, dz.x - dx.z, dx.y - dy.x)
        })
        .collect()
}

/// N = η / (|η| + tiny), η = ∇|ω| ([FSJ01] Eq. 11), written with η scaled by its largest
/// component first so that f32 (the GPU twin) neither underflows nor overflows in |η|.
pub fn confinement_direction(eta: DVec3) -> DVec3 {
    let m = eta.abs().max_element();
    if m == 0.0 {
        return DVec3::ZERO;
    }
    let s = eta / m;
    s / (s.length() + CONFINE_TINY / m)
}

/// The confinement force per unit mass at every cell centre, f = ε Δx (N × ω)
/// ([FSJ01] Eq. 12), ε = `params.vorticity`.
pub fn confinement(grid: &AirGrid, params: &AirParams, omega: &[DVec3]) -> Vec<DVec3> {
    let mag: Vec<f64> = omega.iter().map(|w| w.length()).collect();
    (0..grid.cell_count())
        .map(|c| {
            let ijk = grid.cell_coords(c);
            let eta = DVec3::new(
                derivative(grid, &mag, ijk, 0),
                derivative(grid, &mag, ijk, 1),
                derivative(grid, &mag, ijk, 2),
            );
            let n = confinement_direction(eta);
            n.cross(omega[c]) * (params.vorticity * grid.dx)
        })
        .collect()
}

/// Eq. 4.3 in the implementation form of `AirParams::alpha` (design note A2): the buoyancy
/// acceleration's component along `axis` for cell values `t` [°C] and `rho` [kg/m³].
pub fn buoyancy(params: &AirParams, axis: Axis, t: f64, rho: f64) -> f64 {
    let g = DVec3::from_array(params.gravity);
    let len = g.length();
    if len == 0.0 {
        return 0.0;
    }
    let g_hat = g[axis.index()] / len;
    g_hat
        * (params.alpha * (rho - params.ambient_vapour)
            - params.beta * (t - params.ambient_temperature))
}

/// u += Δτ (a_buoy + f) on every free face: a_buoy from the mean T_c and ρ_c of the face's two
/// cells (the one inside at an open domain face), f the mean of `force` (cell centres) there.
pub fn apply_forces(
    grid: &AirGrid,
    params: &AirParams,
    force: &[DVec3],
    dt: f64,
    fields: &mut AirFields<f64>,
) {
    for axis in Axis::ALL {
        let a = axis.index();
        for f in 0..grid.face_count(axis) {
            let (i, j, k) = grid.face_coords(axis, f);
            if !face_is_free(grid, &fields.kind, axis, (i, j, k)) {
                continue;
            }
            let idx = [i, j, k];
            let n = grid.dims[a] as usize;
            let cell = |m: usize| {
                let mut c = idx;
                c[a] = m;
                grid.cell_index(c[0], c[1], c[2])
            };
            let cells: Vec<usize> = [
                (idx[a] > 0).then(|| cell(idx[a] - 1)),
                (idx[a] < n).then(|| cell(idx[a])),
            ]
            .into_iter()
            .flatten()
            .collect();
            let mean = |v: &dyn Fn(usize) -> f64| {
                if cells.len() == 2 {
                    0.5 * (v(cells[0]) + v(cells[1]))
                } else {
                    v(cells[0])
                }
            };
            let t = mean(&|c| fields.temperature[c]);
            let rho = mean(&|c| fields.vapour[c]);
            let conf = mean(&|c| force[c][a]);
            fields.velocity[a][f] += dt * (buoyancy(params, axis, t, rho) + conf);
        }
    }
}

/// What [`forces_step`] computed on the way (tests compare them with the GPU's scratch).
#[derive(Clone, Debug, PartialEq)]
pub struct ForcesScratch {
    /// ω per cell.
    pub omega: Vec<DVec3>,
    /// f = ε Δx (N × ω) per cell.
    pub confinement: Vec<DVec3>,
}

/// Lines 7–8 of Alg. 4.1 in the GPU's order: classify, boundary faces, curl, confinement,
/// forces.
pub fn forces_step(
    grid: &AirGrid,
    params: &AirParams,
    solid: &[bool],
    inlets: &[AirInlet],
    sph: &SphCells,
    dt: f64,
    fields: &mut AirFields<f64>,
) -> ForcesScratch {
    classify(grid, solid, inlets, sph, fields);
    enforce_boundary(grid, fields);
    let omega = curl(grid, fields);
    let confinement = confinement(grid, params, &omega);
    apply_forces(grid, params, &confinement, dt, fields);
    ForcesScratch { omega, confinement }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: u32) -> AirGrid {
        AirGrid::new(
            DVec3::ZERO,
            DVec3::splat(n as f64 * 0.1),
            0.05,
            2,
            [FaceBoundary::Closed; 6],
        )
    }

    #[test]
    fn the_curl_of_a_solid_body_rotation_is_twice_its_rate() {
        // u = Ω × (x − x0) with Ω = (0, 0, 2): ω = 2Ω everywhere, exactly (u is linear, and
        // both the face-to-centre average and the differences are exact on linear fields).
        let g = grid(6);
        let mut f = AirFields::<f64>::uniform(&g, 20.0, 0.0);
        let x0 = DVec3::splat(0.3);
        for axis in Axis::ALL {
            for (fi, u) in f.velocity[axis.index()].iter_mut().enumerate() {
                let (i, j, k) = g.face_coords(axis, fi);
                let p = g.face_centre(axis, i, j, k) - x0;
                *u = DVec3::new(0.0, 0.0, 2.0).cross(p)[axis.index()];
            }
        }
        for w in curl(&g, &f) {
            assert!((w - DVec3::new(0.0, 0.0, 4.0)).length() < 1e-12, "{w}");
        }
    }

    #[test]
    fn buoyancy_follows_the_implementation_form() {
        let p = AirParams {
            alpha: 2.0,
            beta: 0.5,
            ambient_vapour: 0.01,
            ..AirParams::default()
        };
        // Warm: up (+y against gravity −y), β ΔT.
        assert_eq!(buoyancy(&p, Axis::Y, 30.0, 0.01), 0.5 * 10.0);
        // Humid (α > 0): down, α Δρ.
        assert!((buoyancy(&p, Axis::Y, 20.0, 0.02) + 2.0 * 0.01).abs() < 1e-15);
        assert_eq!(buoyancy(&p, Axis::X, 30.0, 0.02), 0.0);
        assert_eq!(buoyancy(&p, Axis::Y, 20.0, 0.01), 0.0);
    }
}
