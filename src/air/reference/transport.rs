//! The f64 twin of the transport passes (Alg. 4.1 lines 9–10): semi-Lagrangian advection of
//! the face velocities, T_c and ρ_c (Eq. 4.1, 4.2, [Sta99]) with the conservation correction of
//! the design note's A10, and the diffusion of heat and vapour (line 10, Eq. 2.6 / 2.8 without
//! their advective terms, A11). Every function here follows `shaders/air_advect.wgsl`,
//! `shaders/air_conserve.wgsl` and `shaders/air_diffuse.wgsl` formula by formula, so that the
//! GPU passes and this twin differ only by f32 rounding.
//!
//! Positions are in *grid units* g = (x − origin) / Δx: cell (i, j, k) has its centre at
//! (i + ½, j + ½, k + ½), the x face (i, j, k) sits at (i, j + ½, k + ½) (likewise y, z).
//!
//! Choices (the design note leaves them open):
//! - **Which cells and faces move.** Only air cells and free faces
//!   ([`crate::air::pressure::face_is_free`]) are advected and diffused; solid, liquid and
//!   inlet cells and the other faces keep their values (A9: their scalars stay as they are).
//! - **What a backtrace samples.** Velocity: plain trilinear interpolation of all faces (the
//!   faces of solid and liquid cells hold the boundary velocity, closed walls 0). Scalars:
//!   trilinear interpolation over the *source* cells only, air and inlet cells, with the
//!   weights renormalised; a solid or liquid cell's T_c and ρ_c are not the air's and must not
//!   leak into it, while an inlet cell holds the inlet's T_c and ρ_c and so feeds the air that
//!   leaves it. Where none of the eight cells is a source the cell keeps its own value. The
//!   backtraced point is clamped to the grid box and sample coordinates to the outermost
//!   nodes, so outside the grid a field continues with zero gradient (the open faces'
//!   boundary condition for scalars).
//! - **Conservation** (A10). SL advection does not conserve Σρ_c. The target after the step is
//!   the total before plus the upwind flux through the boundary of the air region: faces to the
//!   outside of an open domain face (the outside holds the cell's own value, zero gradient) and
//!   faces to inlet cells, each `u·n Δτ/Δx ·` upwind value in units of one cell's value (×Δx³
//!   for kilograms); faces to solid and liquid cells and closed walls carry nothing. The defect
//!   (target − after) is computed as Σ(inflow − outflow) − Σ(new − old), never as a difference
//!   of two large totals, so that f32 keeps it to the accuracy of the *change*, and it is
//!   distributed over the air cells in proportion to how much advection changed them,
//!   w_c = |new − old| (for ρ_c and a negative defect w_c = min(|new − old|, new), so no cell
//!   goes negative while |defect| ≤ Σw). Uniform regions stay uniform (a global scale would
//!   also move still, uniform air; for T_c in °C a scale would not even be offset-invariant).
//!   Where nothing changed (Σw = 0) the defect is spread evenly.
//! - **Diffusion** is explicit in flux form (each face's flux leaves one cell and enters the
//!   other: exactly conservative), sub-stepped so that λ = Δτ_sub D/Δx² ≤ 1/8 (stable below
//!   1/6 in 3-D), in pairs of sub-steps (ping-pong back into `AirBuffers`), at most
//!   [`DIFFUSE_MAX_PAIRS`] pairs; beyond that λ is capped at 1/8 (less diffusion than asked,
//!   never a blow-up) and the plan says so. Faces to solid and liquid cells, closed walls and
//!   open faces carry no diffusive flux (zero gradient); inlet cells are fixed values.

use glam::DVec3;

use crate::air::grid::{AirGrid, Axis, CellKind, DomainFace, FaceBoundary};
use crate::air::pressure::face_is_free;
use crate::air::{AirFields, AirParams};

/// Most pairs of diffusion sub-steps per step (`TR_DIFFUSE_MAX_PAIRS` in WGSL).
pub const DIFFUSE_MAX_PAIRS: u32 = 16;
/// Largest λ = Δτ_sub D / Δx² of one explicit diffusion sub-step (`TR_DIFFUSE_MAX_LAMBDA`).
pub const DIFFUSE_MAX_LAMBDA: f64 = 0.125;

/// Cells whose scalars a backtrace may sample: air, and inlets (they feed the air).
pub fn is_source(kind: CellKind) -> bool {
    matches!(kind, CellKind::Air | CellKind::Inlet)
}

/// Lower node, upper node and fraction of a clamped sample coordinate `q` on `n` nodes.
fn bracket(q: f64, n: usize) -> (usize, usize, f64) {
    let q = q.clamp(0.0, (n - 1) as f64);
    let i0 = (q.floor() as usize).min(n.saturating_sub(2));
    let i1 = (i0 + 1).min(n - 1);
    (i0, i1, q - i0 as f64)
}

/// Trilinear sample of the `axis` face component `u` at `g` (grid units).
pub fn sample_face(grid: &AirGrid, u: &[f64], axis: Axis, g: DVec3) -> f64 {
    let d = grid.face_dims(axis);
    let mut q = g - 0.5;
    q[axis.index()] = g[axis.index()];
    let bx = bracket(q.x, d.x as usize);
    let by = bracket(q.y, d.y as usize);
    let bz = bracket(q.z, d.z as usize);
    let mut sum = 0.0;
    for (k, wz) in [(bz.0, 1.0 - bz.2), (bz.1, bz.2)] {
        for (j, wy) in [(by.0, 1.0 - by.2), (by.1, by.2)] {
            for (i, wx) in [(bx.0, 1.0 - bx.2), (bx.1, bx.2)] {
                sum += wx * wy * wz * u[grid.face_index(axis, i, j, k)];
            }
        }
    }
    sum
}

/// The velocity at `g` (grid units), each component from its own faces.
pub fn sample_velocity(grid: &AirGrid, velocity: &[Vec<f64>; 3], g: DVec3) -> DVec3 {
    DVec3::new(
        sample_face(grid, &velocity[0], Axis::X, g),
        sample_face(grid, &velocity[1], Axis::Y, g),
        sample_face(grid, &velocity[2], Axis::Z, g),
    )
}

/// Trilinear sample of cell values `field` at `g` over the source cells ([`is_source`]),
/// weights renormalised; `own` where none of the eight cells is a source.
pub fn sample_scalar(grid: &AirGrid, field: &[f64], kind: &[CellKind], g: DVec3, own: f64) -> f64 {
    let q = g - 0.5;
    let bx = bracket(q.x, grid.nx());
    let by = bracket(q.y, grid.ny());
    let bz = bracket(q.z, grid.nz());
    let (mut sum, mut weight) = (0.0, 0.0);
    for (k, wz) in [(bz.0, 1.0 - bz.2), (bz.1, bz.2)] {
        for (j, wy) in [(by.0, 1.0 - by.2), (by.1, by.2)] {
            for (i, wx) in [(bx.0, 1.0 - bx.2), (bx.1, bx.2)] {
                let c = grid.cell_index(i, j, k);
                if is_source(kind[c]) {
                    let w = wx * wy * wz;
                    sum += w * field[c];
                    weight += w;
                }
            }
        }
    }
    if weight > 0.0 {
        sum / weight
    } else {
        own
    }
}

/// The RK2 (midpoint) backtrace of Alg. 4.1 line 9 from `g` (grid units) over
/// `s = Δτ/Δx`: g − s u(g − ½ s u(g)), each point clamped to the grid box.
pub fn backtrace(grid: &AirGrid, velocity: &[Vec<f64>; 3], g: DVec3, s: f64) -> DVec3 {
    let hi = grid.dims.as_dvec3();
    let mid = (g - 0.5 * s * sample_velocity(grid, velocity, g)).clamp(DVec3::ZERO, hi);
    (g - s * sample_velocity(grid, velocity, mid)).clamp(DVec3::ZERO, hi)
}

/// Semi-Lagrangian advection without the correction: the new fields (air cells' T_c and ρ_c,
/// free faces' velocities; everything else copied).
pub fn advect(grid: &AirGrid, fields: &AirFields<f64>, dt: f64) -> AirFields<f64> {
    let s = dt / grid.dx;
    let mut out = fields.clone();
    for axis in Axis::ALL {
        let a = axis.index();
        for f in 0..grid.face_count(axis) {
            let (i, j, k) = grid.face_coords(axis, f);
            if !face_is_free(grid, &fields.kind, axis, (i, j, k)) {
                continue;
            }
            let mut g = DVec3::new(i as f64, j as f64, k as f64) + 0.5;
            g[a] -= 0.5;
            let src = backtrace(grid, &fields.velocity, g, s);
            out.velocity[a][f] = sample_face(grid, &fields.velocity[a], axis, src);
        }
    }
    for c in 0..grid.cell_count() {
        if !fields.kind[c].is_air() {
            continue;
        }
        let (i, j, k) = grid.cell_coords(c);
        let g = DVec3::new(i as f64, j as f64, k as f64) + 0.5;
        let src = backtrace(grid, &fields.velocity, g, s);
        out.temperature[c] = sample_scalar(
            grid,
            &fields.temperature,
            &fields.kind,
            src,
            fields.temperature[c],
        );
        out.vapour[c] = sample_scalar(grid, &fields.vapour, &fields.kind, src, fields.vapour[c]);
    }
    out
}

/// One quantity's balance over the air cells for one advection step, in units of one cell's
/// value (Σ over cells; ×Δx³ gives kilograms for ρ_c, °C·m³ for T_c).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Balance {
    /// Σ over air cells before advection.
    pub before: f64,
    /// Σ after the uncorrected advection.
    pub after: f64,
    /// Upwind flux into the air region this step (open faces, inlets).
    pub inflow: f64,
    /// Upwind flux out of it.
    pub outflow: f64,
    /// before + inflow − outflow: what the corrected total is.
    pub target: f64,
    /// The defect added by the correction, Σ(inflow − outflow) − Σ(new − old).
    pub correction: f64,
}

/// What one advection step did to ρ_c and T_c (the GPU's `report` buffer, read back).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ConservationReport {
    pub vapour: Balance,
    pub temperature: Balance,
}

/// Per channel (0 ρ_c, 1 T_c) the upwind (inflow, outflow) through the boundary of the air
/// region in one step, from the fields before advection (see the module comment).
pub fn boundary_flux(grid: &AirGrid, fields: &AirFields<f64>, dt: f64) -> [(f64, f64); 2] {
    let s = dt / grid.dx;
    let mut flux = [(0.0, 0.0); 2];
    for c in 0..grid.cell_count() {
        if !fields.kind[c].is_air() {
            continue;
        }
        let (i, j, k) = grid.cell_coords(c);
        for (ch, field) in [&fields.vapour, &fields.temperature]
            .into_iter()
            .enumerate()
        {
            let (inflow, outflow) = cell_flux(grid, fields, field, (i, j, k), s);
            flux[ch].0 += inflow;
            flux[ch].1 += outflow;
        }
    }
    flux
}

/// (inflow, outflow) of one air cell `(i, j, k)` for `field`.
fn cell_flux(
    grid: &AirGrid,
    fields: &AirFields<f64>,
    field: &[f64],
    (i, j, k): (usize, usize, usize),
    s: f64,
) -> (f64, f64) {
    let c = grid.cell_index(i, j, k);
    let (mut inflow, mut outflow) = (0.0, 0.0);
    for axis in Axis::ALL {
        let a = axis.index();
        for up in [false, true] {
            let mut face = [i, j, k];
            if up {
                face[a] += 1;
            }
            let u = fields.velocity[a][grid.face_index(axis, face[0], face[1], face[2])];
            // Velocity along the outward normal of this cell's face.
            let un = if up { u } else { -u };
            let mut nb = [i as i64, j as i64, k as i64];
            nb[a] += if up { 1 } else { -1 };
            let outside = nb[a] < 0 || nb[a] >= grid.dims[a] as i64;
            let upstream = if outside {
                let side = DomainFace::ALL[a * 2 + up as usize];
                if grid.boundary(side) != FaceBoundary::Open {
                    continue;
                }
                // Zero gradient: the outside holds the cell's own value.
                field[c]
            } else {
                let n = grid.cell_index(nb[0] as usize, nb[1] as usize, nb[2] as usize);
                if fields.kind[n] != CellKind::Inlet {
                    continue;
                }
                field[n]
            };
            if un > 0.0 {
                outflow += un * s * field[c];
            } else {
                inflow -= un * s * upstream;
            }
        }
    }
    (inflow, outflow)
}

/// The correction's weight of one air cell: |new − old|, or for a channel kept non-negative
/// (ρ_c) and a negative defect min(|new − old|, new).
fn weight(old: f64, new: f64, positive: bool) -> f64 {
    let change = (new - old).abs();
    if positive {
        change.min(new.max(0.0))
    } else {
        change
    }
}

/// Apply the A10 correction to `new` (the uncorrected advection of `old`) and say what it did.
pub fn conserve(
    grid: &AirGrid,
    old: &AirFields<f64>,
    new: &mut AirFields<f64>,
    dt: f64,
) -> ConservationReport {
    let flux = boundary_flux(grid, old, dt);
    let air: Vec<usize> = (0..grid.cell_count())
        .filter(|&c| old.kind[c].is_air())
        .collect();
    let mut balances = [Balance::default(); 2];
    for (ch, balance) in balances.iter_mut().enumerate() {
        let (o, n) = match ch {
            0 => (&old.vapour, &mut new.vapour),
            _ => (&old.temperature, &mut new.temperature),
        };
        let before: f64 = air.iter().map(|&c| o[c]).sum();
        let after: f64 = air.iter().map(|&c| n[c]).sum();
        let delta: f64 = air.iter().map(|&c| n[c] - o[c]).sum();
        let (inflow, outflow) = flux[ch];
        let defect = inflow - outflow - delta;
        let positive = ch == 0 && defect < 0.0;
        let total_weight: f64 = air.iter().map(|&c| weight(o[c], n[c], positive)).sum();
        if total_weight > 0.0 {
            let k = defect / total_weight;
            for &c in &air {
                n[c] += k * weight(o[c], n[c], positive);
            }
        } else if !air.is_empty() {
            let k = defect / air.len() as f64;
            for &c in &air {
                n[c] += k;
            }
        }
        *balance = Balance {
            before,
            after,
            inflow,
            outflow,
            target: before + inflow - outflow,
            correction: defect,
        };
    }
    ConservationReport {
        vapour: balances[0],
        temperature: balances[1],
    }
}

/// The whole advection step of line 9: SL advection, then the correction.
pub fn advect_conservative(
    grid: &AirGrid,
    fields: &mut AirFields<f64>,
    dt: f64,
) -> ConservationReport {
    let mut new = advect(grid, fields, dt);
    let report = conserve(grid, fields, &mut new, dt);
    *fields = new;
    report
}

/// How one diffusion step is split (`diffuse_control` in `air_diffuse.wgsl`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffusionPlan {
    /// Sub-steps (always even: pairs).
    pub substeps: u32,
    /// λ = Δτ_sub D / Δx² per sub-step for (T_c, ρ_c).
    pub lambda: [f64; 2],
    /// More than [`DIFFUSE_MAX_PAIRS`] pairs were needed: λ is capped, diffusion is short.
    pub limited: bool,
}

/// The sub-steps of one diffusion step of `dt`.
pub fn diffusion_plan(grid: &AirGrid, params: &AirParams, dt: f64) -> DiffusionPlan {
    let scale = (dt / (grid.dx * grid.dx)).max(0.0);
    let lambda = [
        (params.heat_diffusivity * scale).max(0.0),
        (params.vapour_diffusivity * scale).max(0.0),
    ];
    let needed = (lambda[0].max(lambda[1]) / DIFFUSE_MAX_LAMBDA).ceil();
    let pairs_needed = (needed * 0.5).ceil().max(1.0);
    let limited = pairs_needed > DIFFUSE_MAX_PAIRS as f64;
    let pairs = pairs_needed.min(DIFFUSE_MAX_PAIRS as f64) as u32;
    let substeps = 2 * pairs;
    DiffusionPlan {
        substeps,
        lambda: lambda.map(|l| (l / substeps as f64).min(DIFFUSE_MAX_LAMBDA)),
        limited,
    }
}

/// One explicit sub-step of λ on `field` (air cells; the rest copied).
fn diffuse_substep(grid: &AirGrid, kind: &[CellKind], field: &[f64], lambda: f64) -> Vec<f64> {
    let mut out = field.to_vec();
    for c in 0..grid.cell_count() {
        if !kind[c].is_air() {
            continue;
        }
        let (i, j, k) = grid.cell_coords(c);
        let mut sum = 0.0;
        for axis in Axis::ALL {
            for up in [false, true] {
                let mut nb = [i as i64, j as i64, k as i64];
                nb[axis.index()] += if up { 1 } else { -1 };
                if nb[axis.index()] < 0 || nb[axis.index()] >= grid.dims[axis.index()] as i64 {
                    continue;
                }
                let n = grid.cell_index(nb[0] as usize, nb[1] as usize, nb[2] as usize);
                if is_source(kind[n]) {
                    sum += field[n] - field[c];
                }
            }
        }
        out[c] = field[c] + lambda * sum;
    }
    out
}

/// Diffusion of T_c (a_air) and ρ_c (D_v) over one step of `dt` (Alg. 4.1 line 10).
pub fn diffuse(
    grid: &AirGrid,
    fields: &mut AirFields<f64>,
    params: &AirParams,
    dt: f64,
) -> DiffusionPlan {
    let plan = diffusion_plan(grid, params, dt);
    for _ in 0..plan.substeps {
        fields.temperature =
            diffuse_substep(grid, &fields.kind, &fields.temperature, plan.lambda[0]);
        fields.vapour = diffuse_substep(grid, &fields.kind, &fields.vapour, plan.lambda[1]);
    }
    plan
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: [u32; 3], faces: [FaceBoundary; 6]) -> AirGrid {
        AirGrid::new(
            DVec3::ZERO,
            glam::UVec3::from_array(n).as_dvec3() * 0.1,
            0.05,
            2,
            faces,
        )
    }

    #[test]
    fn trilinear_sampling_reproduces_linear_fields() {
        let g = grid([5, 4, 3], [FaceBoundary::Closed; 6]);
        let mut f = AirFields::<f64>::uniform(&g, 0.0, 0.0);
        for c in 0..g.cell_count() {
            let (i, j, k) = g.cell_coords(c);
            f.vapour[c] = 1.0 + 0.5 * i as f64 - 0.25 * j as f64 + 2.0 * k as f64;
        }
        for (axis, u) in Axis::ALL.iter().zip(f.velocity.iter_mut()) {
            for (fi, v) in u.iter_mut().enumerate() {
                let (i, j, k) = g.face_coords(*axis, fi);
                *v = i as f64 + 10.0 * j as f64 + 100.0 * k as f64;
            }
        }
        let p = DVec3::new(2.3, 1.9, 1.2);
        let expect = 1.0 + 0.5 * (p.x - 0.5) - 0.25 * (p.y - 0.5) + 2.0 * (p.z - 0.5);
        let got = sample_scalar(&g, &f.vapour, &f.kind, p, -1.0);
        assert!((got - expect).abs() < 1e-12, "{got} vs {expect}");
        let ux = sample_face(&g, &f.velocity[0], Axis::X, p);
        let expect = p.x + 10.0 * (p.y - 0.5) + 100.0 * (p.z - 0.5);
        assert!((ux - expect).abs() < 1e-12, "{ux} vs {expect}");
    }

    #[test]
    fn solid_cells_do_not_leak_into_the_sample_and_inlets_do() {
        let g = grid([4, 1, 1], [FaceBoundary::Closed; 6]);
        let mut f = AirFields::<f64>::uniform(&g, 0.0, 1.0);
        f.kind[0] = CellKind::Solid;
        f.vapour[0] = 100.0;
        let p = DVec3::new(1.0, 0.5, 0.5);
        assert_eq!(sample_scalar(&g, &f.vapour, &f.kind, p, -1.0), 1.0);
        f.kind[0] = CellKind::Inlet;
        assert!((sample_scalar(&g, &f.vapour, &f.kind, p, -1.0) - 50.5).abs() < 1e-12);
    }

    #[test]
    fn the_diffusion_plan_keeps_lambda_stable() {
        let g = grid([4, 4, 4], [FaceBoundary::Closed; 6]);
        let params = AirParams {
            heat_diffusivity: 0.01,
            vapour_diffusivity: 0.02,
            ..Default::default()
        };
        // λ_ρ = 0.02 · 1 / 0.01 = 2 → 16 sub-steps of 0.125.
        let plan = diffusion_plan(&g, &params, 1.0);
        assert_eq!(plan.substeps, 16);
        assert!(!plan.limited);
        assert!((plan.lambda[1] - 0.125).abs() < 1e-12);
        let plan = diffusion_plan(&g, &params, 100.0);
        assert!(plan.limited);
        assert_eq!(plan.substeps, 2 * DIFFUSE_MAX_PAIRS);
        assert!(plan.lambda.iter().all(|&l| l <= DIFFUSE_MAX_LAMBDA));
    }
}
