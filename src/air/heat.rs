//! Heat exchange between the air grid and the particles (Sec. 4.3.1, Eq. 4.7–4.9; Alg. 4.1
//! line 13): the f64 reference of `shaders/air_heat_*.wgsl` ([`crate::air::gpu::heat`]).
//!
//! Energy-conserving form (design note §2.2, A3, A4): per pair (particle i, air cell c)
//!
//!   Q̇_ic = A_i U_i α_ic s_ic (T_c − T_i),   U_i = 2 κ_i κ_air / (h (κ_i + κ_air)),
//!
//! the particle gains dτ Σ_c Q̇_ic / (m_i C_i) (Eq. 4.8) and the cell loses
//! dτ Σ_i Q̇_ic / (ρ_air C_air Δx³) (Eq. 4.9, the missing volume restored). Both sides evaluate
//! Q̇_ic from the same start-of-phase temperatures, so every pair is antisymmetric and
//! Σ_i m_i C_i T_i + Σ_c ρ_air C_air Δx³ T_c is constant (thermostat particles excepted: they
//! are an infinite reservoir).
//!
//! Choices beyond the thesis (each said where it is made):
//! - **Air cells only.** α_ic are the trilinear weights of x_i over the 8 nearest cell centres
//!   (Eq. 4.8), kept only for cells of kind `Air` and renormalised over them: a liquid cell's
//!   T_c is not the air's (it holds liquid), a solid cell holds no air, an inlet cell's T_c is
//!   imposed every step (heat given to it would vanish). A particle without an air cell in its
//!   stencil does not exchange: that is "only the area exposed to air". With the
//!   renormalisation a particle's flux is A_i U_i (T̄_air − T_i) whatever the grid's alignment.
//! - **Calibrated area.** A_i is Eq. 3.18 divided by [`area_calibration`] (1.138 at h = 2s:
//!   Eq. 3.18 is not normalised, design note §3.5).
//! - **Stability** (design §2.2): s_i = min(1, f m_i C_i / (dτ U_i A_i)),
//!   s_c = min(1, f ρ C Δx³ / (dτ Σ_i U_i A_i α_ic)), s_ic = min(s_i, s_c), f =
//!   [`HeatParams::max_fraction`] (0.5): no side moves more than half way to its partners in
//!   one step, and the pair flux stays antisymmetric.

use glam::DVec3;

use super::fields::AirFields;
use super::grid::{AirGrid, CellKind};
use crate::sim::kernels::w_poly6;

/// Air-side constants of the exchange.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeatParams {
    /// ρ_air [kg/m³] (`AirParams::density`).
    pub air_density: f64,
    /// C_air [J/(kg K)].
    pub air_heat_capacity: f64,
    /// κ_air [W/(m K)] (U of Eq. 4.8).
    pub air_conductivity: f64,
    /// The SPH support radius h [m]: U bridges it (Sec. 4.3.1, footnote 2).
    pub h: f64,
    /// The stability bound f of the module doc (0.5).
    pub max_fraction: f64,
}

impl HeatParams {
    /// Air at 20 °C: C = 1005 J/(kg K), κ = 0.0257 W/(m K), with density `air_density`.
    pub fn air(air_density: f64, h: f64) -> Self {
        HeatParams {
            air_density,
            air_heat_capacity: 1005.0,
            air_conductivity: 0.0257,
            h,
            max_fraction: 0.5,
        }
    }

    /// ρ_air C_air Δx³: the heat capacity of one cell [J/K].
    pub fn cell_capacity(&self, grid: &AirGrid) -> f64 {
        self.air_density * self.air_heat_capacity * grid.cell_volume()
    }
}

/// U = 2 κ_i κ_air / (h (κ_i + κ_air)) [W/(m² K)] (Sec. 4.3.1): the harmonic mean of the
/// conductivities over the support radius; 0 when both are 0.
pub fn transfer_coefficient(kappa: f64, kappa_air: f64, h: f64) -> f64 {
    if kappa + kappa_air > 0.0 {
        2.0 * kappa * kappa_air / (h * (kappa + kappa_air))
    } else {
        0.0
    }
}

/// One particle as the exchange sees it (liquid or rigid).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeatParticle {
    pub x: DVec3,
    /// m_i C_i [J/K].
    pub capacity: f64,
    /// κ_i [W/(m K)].
    pub conductivity: f64,
    /// Calibrated surface area A_i [m²] (Eq. 3.18 / c_A; rigid: s² on the air-facing layer).
    pub area: f64,
    /// T_i [°C].
    pub t: f64,
    /// A thermostat (a fixed-temperature wall): exchanges, but its T is not updated.
    pub fixed: bool,
}

/// The air cells a particle exchanges with: up to 8 (cell index, normalised weight α_ic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stencil {
    pub cells: [usize; 8],
    pub weights: [f64; 8],
    pub len: usize,
}

/// The trilinear stencil of `x` (Eq. 4.8) over the air cells, renormalised (module doc);
/// None without an air cell in it.
pub fn stencil(grid: &AirGrid, kind: &[CellKind], x: DVec3) -> Option<Stencil> {
    let u = (x - grid.origin) / grid.dx - DVec3::splat(0.5);
    let base = u.floor();
    let f = u - base;
    let dims = grid.dims.as_ivec3();
    let mut out = Stencil {
        cells: [0; 8],
        weights: [0.0; 8],
        len: 0,
    };
    let mut sum = 0.0;
    for corner in 0..8 {
        let o = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
        let mut w = 1.0;
        let mut c = [0i32; 3];
        for a in 0..3 {
            c[a] = base[a] as i32 + o[a];
            w *= if o[a] == 1 { f[a] } else { 1.0 - f[a] };
        }
        if (0..3).any(|a| c[a] < 0 || c[a] >= dims[a]) || w <= 0.0 {
            continue;
        }
        let idx = grid.cell_index(c[0] as usize, c[1] as usize, c[2] as usize);
        if kind[idx] != CellKind::Air {
            continue;
        }
        out.cells[out.len] = idx;
        out.weights[out.len] = w;
        out.len += 1;
        sum += w;
    }
    if out.len == 0 || sum <= 0.0 {
        return None;
    }
    for w in &mut out.weights[..out.len] {
        *w /= sum;
    }
    Some(out)
}

/// Figures of one exchange.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExchangeStats {
    /// Particles with an air cell in their stencil and a non-zero area.
    pub exchanging: usize,
    /// Σ A_i over them [m²].
    pub exposed_area: f64,
    /// Pairs whose flux the stability bound scaled down.
    pub limited_pairs: usize,
}

/// One explicit exchange step of `dt` seconds (Eq. 4.8, 4.9 in the module doc's form): updates
/// the particles' T (not the fixed ones') and the air cells' T_c in `fields`.
pub fn exchange(
    grid: &AirGrid,
    fields: &mut AirFields<f64>,
    particles: &mut [HeatParticle],
    p: &HeatParams,
    dt: f64,
) -> ExchangeStats {
    let mut stats = ExchangeStats::default();
    let cell_cap = p.cell_capacity(grid);
    let stencils: Vec<Option<Stencil>> = particles
        .iter()
        .map(|q| stencil(grid, &fields.kind, q.x))
        .collect();
    let ua: Vec<f64> = particles
        .iter()
        .map(|q| transfer_coefficient(q.conductivity, p.air_conductivity, p.h) * q.area)
        .collect();
    // s_i: the particle's own bound.
    let s_particle: Vec<f64> = particles
        .iter()
        .zip(&ua)
        .map(|(q, &ua)| {
            if q.fixed {
                1.0
            } else {
                particle_limit(q.capacity, ua, dt, p.max_fraction)
            }
        })
        .collect();
    // s_c: Σ_i U A α per cell first.
    let mut rate = vec![0.0; grid.cell_count()];
    for (st, &ua) in stencils.iter().zip(&ua) {
        if let Some(st) = st {
            for k in 0..st.len {
                rate[st.cells[k]] += ua * st.weights[k];
            }
        }
    }
    let s_cell: Vec<f64> = rate
        .iter()
        .map(|&r| particle_limit(cell_cap, r, dt, p.max_fraction))
        .collect();
    let t_cell = fields.temperature.clone();
    let mut heat_cell = vec![0.0; grid.cell_count()];
    for (i, q) in particles.iter_mut().enumerate() {
        let Some(st) = stencils[i] else { continue };
        if ua[i] <= 0.0 {
            continue;
        }
        stats.exchanging += 1;
        stats.exposed_area += q.area;
        let mut heat = 0.0;
        for k in 0..st.len {
            let c = st.cells[k];
            let s = s_particle[i].min(s_cell[c]);
            if s < 1.0 {
                stats.limited_pairs += 1;
            }
            let flow = ua[i] * st.weights[k] * s * (t_cell[c] - q.t);
            heat += flow;
            heat_cell[c] -= flow;
        }
        if !q.fixed {
            q.t += dt * heat / q.capacity;
        }
    }
    for (t, h) in fields.temperature.iter_mut().zip(&heat_cell) {
        *t += dt * h / cell_cap;
    }
    stats
}

/// Σ_i m_i C_i T_i + Σ_c ρ_air C_air Δx³ T_c over the non-fixed particles and all cells
/// [J, relative to 0 °C].
pub fn total_heat(
    grid: &AirGrid,
    fields: &AirFields<f64>,
    particles: &[HeatParticle],
    p: &HeatParams,
) -> f64 {
    let cells: f64 = fields.temperature.iter().sum::<f64>() * p.cell_capacity(grid);
    let parts: f64 = particles
        .iter()
        .filter(|q| !q.fixed)
        .map(|q| q.capacity * q.t)
        .sum();
    cells + parts
}

/// c_A(h/s): Σ A_i (Eq. 3.17, 3.18 as the solver computes them: poly6, Shepard weights over
/// fluid particles, d = s/2) per unit area of a flat face, measured on an infinite slab of the
/// rest lattice (design note §3.5: 1.138 at h = 2s). Every particle of one lattice layer has the
/// same values, so one column of the slab stands for all of it (lattice sums over the layers,
/// no sampling). Divide Eq. 3.18's A_i by it.
pub fn area_calibration(spacing: f64, h: f64) -> f64 {
    let s = spacing;
    let n = (h / s).ceil() as i64;
    // Enough layers that the middle ones are bulk (two faces, each ~2h deep).
    let layers = (4 * n + 4) as usize;
    let v = crate::sim::setup::rest_volume(s, h);
    // Σ over the lateral offsets of one layer at vertical distance dy of f(r²).
    let lateral = |dy: f64, f: &dyn Fn(f64) -> f64| -> f64 {
        let mut sum = 0.0;
        for i in -n..=n {
            for k in -n..=n {
                let r2 = (i * i + k * k) as f64 * s * s + dy * dy;
                sum += f(r2);
            }
        }
        sum
    };
    let pairs = |l: usize, m: usize| (l as f64 - m as f64) * s;
    let near = |l: usize| {
        let lo = l.saturating_sub(n as usize);
        let hi = (l + n as usize).min(layers - 1);
        lo..=hi
    };
    // Number density n_l = Σ v W, volume V_l = v / n_l (Eq. 3.10, 3.11).
    let volume: Vec<f64> = (0..layers)
        .map(|l| {
            let nd: f64 = near(l)
                .map(|m| v * lateral(pairs(l, m), &|r2| w_poly6(r2, h)))
                .sum();
            v / nd
        })
        .collect();
    let d = 0.5 * s;
    // Shepard sums and φ (Eq. 3.17): lateral components of the centre cancel.
    let mut shepard = vec![0.0; layers];
    let mut delta = vec![0.0; layers];
    for l in 0..layers {
        let (mut sw, mut centre) = (0.0, 0.0);
        for m in near(l) {
            let w = volume[m] * lateral(pairs(l, m), &|r2| w_poly6(r2, h));
            sw += w;
            centre += w * (m as f64 * s);
        }
        shepard[l] = sw;
        let phi = (l as f64 * s - centre / sw).abs() - d;
        delta[l] = if phi < 0.0 { (1.0 + phi / d) / d } else { 0.0 };
    }
    // A_l = V_l Σ δ_m V_m W / Σ V_m W (Eq. 3.18).
    let total: f64 = (0..layers)
        .map(|l| {
            let a: f64 = near(l)
                .map(|m| delta[m] * volume[m] * lateral(pairs(l, m), &|r2| w_poly6(r2, h)))
                .sum();
            volume[l] * a / shepard[l]
        })
        .sum();
    // One column carries s² of each of the two faces.
    total / (2.0 * s * s)
}

/// The stability bound of one explicit step for a side of capacity `capacity` [J/K] coupled
/// by `ua` = Σ U A α [W/K] (s_i, s_c of the module doc).
pub fn particle_limit(capacity: f64, ua: f64, dt: f64, max_fraction: f64) -> f64 {
    if ua <= 0.0 || dt <= 0.0 {
        1.0
    } else {
        (max_fraction * capacity / (dt * ua)).min(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slab_calibration_is_the_design_notes_figure() {
        // Design note §3.5 measured 0.436 / 1.138 / 1.793 on periodic slabs (independent code).
        for (ratio, want) in [(1.5, 0.436), (2.0, 1.138), (2.5, 1.793)] {
            let c = area_calibration(0.01, ratio * 0.01);
            assert!(
                (c - want).abs() < 2e-3,
                "h/s = {ratio}: c_A = {c}, note {want}"
            );
        }
    }

    #[test]
    fn transfer_coefficient_is_the_harmonic_mean_over_h() {
        assert_eq!(transfer_coefficient(0.0, 0.0, 0.1), 0.0);
        // κ = κ_air: U = κ / h.
        assert!((transfer_coefficient(0.5, 0.5, 0.1) - 5.0).abs() < 1e-12);
    }
}
