//! Alg. 4.2 (Sec. 4.4.2; Alg. 4.1 line 16): evaporation from and condensation into the rigid
//! surfaces' texels, the f64 reference of the `phase_texel_*` passes ([`crate::phase::gpu`]),
//! over plain arrays.
//!
//! Implementation form (design note §1.3, §2.7, A5, A6, A9):
//! - "for all Cell c" = the ≤ 8 cells with trilinear weight α_tc > 0 around x_t; corners outside
//!   the grid and, where a scene has them, static solid cells dropped and the rest renormalised,
//!   so Σ_c α_tc = 1 ([`texel_stencils_in_air`]: A9's "air cells only" alternative, since a solid
//!   cell's vapour is neither advected nor diffused: a mirror thinner than a cell had 7/8 of its
//!   front's weight in its own solid cell, which drained and starved the face);
//! - one rate per texel (A6) from the interpolated p_c(x_t) = Σ_c α_tc ρ_c R_w T_c,K (Eq. 4.4
//!   per cell, then interpolated) and the air speed ‖u(x_t)‖ (trilinear from the faces, A7):
//!   E_t = max(r_t, 0) dτ (Eq. 4.10), C_t = max(−A_t a (p_sat(T_t) − p_c), 0) dτ (Eq. 4.11;
//!   0 for a texel wetted recently, A15);
//! - Phase 2: Ê_t = w^eva_t E_t, w^eva_t = min(m_t / E_t, 1); Ĉ_t = w^cond_t C_t,
//!   w^cond_t = min((m^max_t − m_t) / C_t, 1); per cell
//!   w^cond_c = clamp((m_c + Σ_t α_tc Ê_t) / Σ_t α_tc Ĉ_t, 0, 1) (line 16 with "+", A5);
//!   min(x/0, 1) := 1;
//! - Phase 3: m_t += Σ_c α_tc Ĉ_t w^cond_c − Ê_t; m_c −= Σ_t α_tc (Ĉ_t w^cond_c − Ê_t).
//!
//! Afterwards 0 ≤ m_t ≤ m^max_t, m_c ≥ 0 and Σ_t m_t + Σ_c m_c is unchanged (every pair's
//! transfer appears on both sides).

use glam::DVec3;

use super::model::{balance_factor, condensation_rate, surface_rate, PhaseParams};
use crate::air::humidity::vapour_pressure;
use crate::air::sample::velocity_at;
use crate::air::AirGrid;

/// One texel as the exchange sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Texel {
    /// Position x_t [m].
    pub x: DVec3,
    /// Area A_t [m²].
    pub area: f64,
    /// m^max_t [kg].
    pub max_mass: f64,
    /// m_t [kg].
    pub mass: f64,
    /// T_t [°C].
    pub t: f64,
    /// A fluid particle touched it recently (wetting history, A15): no condensation.
    pub wetted: bool,
}

/// The cells a point exchanges with: up to 8 (cell index, weight α), Σ α = 1 (or none).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct CellStencil {
    pub cells: [u32; 8],
    pub weights: [f64; 8],
    pub len: usize,
}

impl CellStencil {
    /// The same stencil with its weights rounded to f32 (what the GPU holds), so that a CPU
    /// twin run uses the GPU's very weights.
    pub fn rounded(&self) -> CellStencil {
        let mut s = *self;
        for w in &mut s.weights {
            *w = *w as f32 as f64;
        }
        s
    }

    /// The pairs (cell, α).
    /// The stencil over the cells `keep` accepts, its weights renormalised (empty when it
    /// accepts none): particle evaporation's stencil over air cells only
    /// (`shaders/common/phase_air_cells.wgsl`).
    pub fn restricted(&self, keep: impl Fn(usize) -> bool) -> CellStencil {
        let mut out = CellStencil {
            cells: [0; 8],
            weights: [0.0; 8],
            len: 0,
        };
        for (c, w) in self.pairs() {
            if keep(c) {
                out.cells[out.len] = c as u32;
                out.weights[out.len] = w;
                out.len += 1;
            }
        }
        let sum: f64 = out.weights[..out.len].iter().sum();
        if sum > 0.0 {
            for w in &mut out.weights[..out.len] {
                *w /= sum;
            }
        } else {
            out.len = 0;
        }
        out
    }

    pub fn pairs(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        (0..self.len).map(|k| (self.cells[k] as usize, self.weights[k]))
    }
}

/// The trilinear stencil of `x` over the cell centres (A6, A9): the corners with α > 0 inside
/// the grid, renormalised; empty when none is.
pub fn cell_stencil(grid: &AirGrid, x: DVec3) -> CellStencil {
    let u = (x - grid.origin) / grid.dx - DVec3::splat(0.5);
    let base = u.floor();
    let f = u - base;
    let dims = grid.dims.as_ivec3();
    let mut out = CellStencil::default();
    let mut sum = 0.0;
    for corner in 0..8 {
        let o = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
        let mut w = 1.0;
        let mut c = [0i64; 3];
        for a in 0..3 {
            c[a] = base[a] as i64 + o[a] as i64;
            w *= if o[a] == 1 { f[a] } else { 1.0 - f[a] };
        }
        if (0..3).any(|a| c[a] < 0 || c[a] >= dims[a] as i64) || w <= 0.0 {
            continue;
        }
        out.cells[out.len] = grid.cell_index(c[0] as usize, c[1] as usize, c[2] as usize) as u32;
        out.weights[out.len] = w;
        out.len += 1;
        sum += w;
    }
    if sum > 0.0 {
        for w in &mut out.weights[..out.len] {
            *w /= sum;
        }
    } else {
        out.len = 0;
    }
    out
}

/// The static cell → texel list (CSR) of the exchange's cell passes: the texels of cell c are
/// `texel[start[c]..start[c + 1]]` with weights α_tc, in ascending texel order.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CellTexels {
    pub start: Vec<u32>,
    pub texel: Vec<u32>,
    /// α_tc as the GPU holds it (f32).
    pub weight: Vec<f32>,
}

/// [`CellTexels`] of `stencils` (one per texel) over `cell_count` cells.
pub fn cell_texels(cell_count: usize, stencils: &[CellStencil]) -> CellTexels {
    let mut count = vec![0u32; cell_count + 1];
    for s in stencils {
        for (c, _) in s.pairs() {
            count[c + 1] += 1;
        }
    }
    for c in 0..cell_count {
        count[c + 1] += count[c];
    }
    let n = count[cell_count] as usize;
    let mut fill = count.clone();
    let mut out = CellTexels {
        start: count,
        texel: vec![0; n],
        weight: vec![0.0; n],
    };
    for (t, s) in stencils.iter().enumerate() {
        for (c, w) in s.pairs() {
            let at = fill[c] as usize;
            out.texel[at] = t as u32;
            out.weight[at] = w as f32;
            fill[c] += 1;
        }
    }
    out
}

/// The stencils of texels at `positions` ([`cell_stencil`] each).
pub fn texel_stencils(grid: &AirGrid, positions: &[DVec3]) -> Vec<CellStencil> {
    texel_stencils_in_air(grid, &[], positions)
}

/// The stencils of texels at `positions` over the cells that are not `solid` (per cell; empty
/// for none): each [`cell_stencil`] without its solid corners, renormalised. A texel whose
/// corners are all solid keeps its full stencil (it still exchanges, and conserves, but with
/// the solid cells).
///
/// A solid cell's vapour is neither advected nor diffused (`air::reference::transport`), so a
/// texel that exchanges with one takes the vapour of that cell only: the front of a mirror
/// thinner than a cell weighted it 7/8 and stayed dry while its back, 3/8 in air, fogged.
pub fn texel_stencils_in_air(
    grid: &AirGrid,
    solid: &[bool],
    positions: &[DVec3],
) -> Vec<CellStencil> {
    positions
        .iter()
        .map(|&x| {
            let full = cell_stencil(grid, x);
            if solid.is_empty() {
                return full;
            }
            let mut air = CellStencil::default();
            let mut sum = 0.0;
            for (c, w) in full.pairs() {
                if !solid[c] {
                    air.cells[air.len] = c as u32;
                    air.weights[air.len] = w;
                    air.len += 1;
                    sum += w;
                }
            }
            if sum <= 0.0 {
                return full;
            }
            for w in &mut air.weights[..air.len] {
                *w /= sum;
            }
            air
        })
        .collect()
}

/// The air as the exchange reads it: per cell the vapour mass m_c = ρ_c Δx³ [kg] (updated)
/// and T_c [°C], and the face velocities [m/s] in the layouts of [`AirGrid`].
pub struct ExchangeAir<'a> {
    pub grid: &'a AirGrid,
    pub vapour_mass: &'a mut [f64],
    pub temperature: &'a [f64],
    pub velocity: &'a [Vec<f64>; 3],
}

impl ExchangeAir<'_> {
    /// p_c(x) = Σ_c α_c ρ_c R_w T_c,K over `stencil` (Eq. 4.4 per cell, then interpolated).
    pub fn vapour_pressure_at(&self, stencil: &CellStencil) -> f64 {
        let v = self.grid.cell_volume();
        stencil
            .pairs()
            .map(|(c, w)| w * vapour_pressure(self.vapour_mass[c] / v, self.temperature[c]))
            .sum()
    }

    /// u(x), trilinear from the faces (A7).
    pub fn velocity_at(&self, x: DVec3) -> DVec3 {
        velocity_at(self.grid, self.velocity, x)
    }
}

/// What one step of Alg. 4.2 did: per texel Ê_t, Ĉ_t [kg] and the factors, per cell
/// w^cond_c.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExchangeStep {
    pub evaporated: Vec<f64>,
    pub condensing: Vec<f64>,
    pub w_eva: Vec<f64>,
    pub w_cond_texel: Vec<f64>,
    pub w_cond_cell: Vec<f64>,
}

/// Phase 1 and the texel half of Phase 2 for one texel: (Ê_t, Ĉ_t, w^eva_t, w^cond_t).
pub fn texel_estimate(
    p: &PhaseParams,
    texel: &Texel,
    p_c: f64,
    speed: f64,
    dt: f64,
) -> (f64, f64, f64, f64) {
    let e = surface_rate(p, texel.area, speed, texel.t, p_c).max(0.0) * dt;
    let c = if texel.wetted {
        0.0
    } else {
        condensation_rate(p, texel.area, texel.t, p_c) * dt
    };
    let w_eva = balance_factor(texel.mass, e);
    let room = (texel.max_mass - texel.mass).max(0.0);
    let w_cond = balance_factor(room, c);
    // Limited: exactly what the texel holds / has room for (no rounding past the bound).
    let e_hat = if w_eva < 1.0 { texel.mass } else { e };
    let c_hat = if w_cond < 1.0 { room } else { c };
    (e_hat, c_hat, w_eva, w_cond)
}

/// One step of Alg. 4.2 of `dt` seconds: updates `texels[t].mass` and `air.vapour_mass`.
/// `stencils[t]` is texel t's ([`texel_stencils`], or its [`CellStencil::rounded`] twin).
pub fn exchange_step(
    air: &mut ExchangeAir,
    texels: &mut [Texel],
    stencils: &[CellStencil],
    p: &PhaseParams,
    dt: f64,
) -> ExchangeStep {
    let n_cells = air.vapour_mass.len();
    let mut out = ExchangeStep {
        w_cond_cell: vec![1.0; n_cells],
        ..Default::default()
    };
    // Phase 1 and the texels' balance (lines 1–14), from the state before the step.
    for (texel, st) in texels.iter().zip(stencils) {
        let (e, c, we, wc) = if st.len == 0 {
            (0.0, 0.0, 1.0, 1.0)
        } else {
            let p_c = air.vapour_pressure_at(st);
            let speed = air.velocity_at(texel.x).length();
            texel_estimate(p, texel, p_c, speed, dt)
        };
        out.evaporated.push(e);
        out.condensing.push(c);
        out.w_eva.push(we);
        out.w_cond_texel.push(wc);
    }
    // The cells' balance (lines 15–17).
    let mut gain = vec![0.0; n_cells];
    let mut demand = vec![0.0; n_cells];
    for (t, st) in stencils.iter().enumerate() {
        for (c, w) in st.pairs() {
            gain[c] += w * out.evaporated[t];
            demand[c] += w * out.condensing[t];
        }
    }
    for c in 0..n_cells {
        out.w_cond_cell[c] = balance_factor(air.vapour_mass[c] + gain[c], demand[c]);
    }
    // Phase 3 (lines 18–23).
    let mut cell_delta = vec![0.0; n_cells];
    for (t, st) in stencils.iter().enumerate() {
        let mut received = 0.0;
        for (c, w) in st.pairs() {
            let cond = w * out.condensing[t] * out.w_cond_cell[c];
            let eva = w * out.evaporated[t];
            received += cond;
            cell_delta[c] += cond - eva;
        }
        if st.len > 0 {
            let m = texels[t].mass + received - out.evaporated[t];
            texels[t].mass = m.max(0.0);
        }
    }
    for (m, d) in air.vapour_mass.iter_mut().zip(&cell_delta) {
        *m -= d;
    }
    out
}
