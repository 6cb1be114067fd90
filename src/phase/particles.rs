//! Evaporation of liquid particles into the air (Sec. 4.4.3; Alg. 4.1 line 15; design note
//! §2.8, A18), the f64 reference of `phase_evap_particles.wgsl` and `phase_evap_cells.wgsl`.
//!
//! Per fluid particle i with A_i > 0 and w_i > 0:
//! r_i = A_i (a + b ‖u(x_i) − v_i‖)(p_sat(T_i) − p_c(x_i)) (Eq. 4.6, relative speed A7),
//! E_i = max(r_i, 0) dτ (no condensation onto particles, Sec. 4.4.3);
//! w^eva_i = min(w_i m0 / E_i, 1), Ê_i = w^eva_i E_i, w_i ← w_i − Ê_i / m0 ("a similar
//! correction as outlined in Alg. 4.2", on weights; m0 = ρ0 v the mass of a full particle);
//! if then w_i < w_min the rest w_i m0 goes to the air too and the particle is dead (w = 0,
//! A18). The cells of x_i's trilinear stencil gain α_ic Ê_i: cells only gain, so no cell factor
//! is needed.

use glam::DVec3;

use super::exchange::{cell_stencil, ExchangeAir};
use super::model::{balance_factor, surface_rate, PhaseParams};

/// One liquid particle as the evaporation sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvapParticle {
    pub x: DVec3,
    /// Velocity v_i [m/s].
    pub v: DVec3,
    /// Mass weight w_i (mass w_i m0); 0 = dead.
    pub w: f64,
    /// T_i [°C].
    pub t: f64,
    /// Air-exposed area A_i [m²], calibrated (Eq. 3.18 / c_A).
    pub area: f64,
}

/// Ê_i [kg] of one particle and its new weight (0 when it evaporated completely).
pub fn particle_evaporation(
    p: &PhaseParams,
    particle: &EvapParticle,
    p_c: f64,
    speed: f64,
    m0: f64,
    dt: f64,
) -> (f64, f64) {
    if particle.w <= 0.0 || particle.area <= 0.0 {
        return (0.0, particle.w.max(0.0));
    }
    let e = surface_rate(p, particle.area, speed, particle.t, p_c).max(0.0) * dt;
    if e <= 0.0 {
        return (0.0, particle.w);
    }
    let held = particle.w * m0;
    let w_eva = balance_factor(held, e);
    let e_hat = if w_eva < 1.0 { held } else { e };
    let w = particle.w - e_hat / m0;
    if w < p.min_weight {
        // A18: the rest goes to the air in the same step.
        return (held, 0.0);
    }
    (e_hat, w)
}

/// One evaporation step of `dt` seconds: updates the particles' weights and the cells'
/// vapour masses; returns Ê_i per particle [kg].
pub fn evaporate_particles(
    air: &mut ExchangeAir,
    particles: &mut [EvapParticle],
    p: &PhaseParams,
    m0: f64,
    dt: f64,
) -> Vec<f64> {
    evaporate_particles_into(air, particles, p, m0, dt, None)
}

/// [`evaporate_particles`] into the cells `air_cells` marks only (the air cells of the step:
/// liquid, solid and inlet cells take no vapour, `shaders/common/phase_air_cells.wgsl`);
/// `None`: every cell.
pub fn evaporate_particles_into(
    air: &mut ExchangeAir,
    particles: &mut [EvapParticle],
    p: &PhaseParams,
    m0: f64,
    dt: f64,
    air_cells: Option<&[bool]>,
) -> Vec<f64> {
    let mut gain = vec![0.0; air.vapour_mass.len()];
    let mut out = Vec::with_capacity(particles.len());
    for q in particles.iter_mut() {
        let mut st = cell_stencil(air.grid, q.x);
        if let Some(cells) = air_cells {
            st = st.restricted(|c| cells[c]);
        }
        if st.len == 0 {
            out.push(0.0);
            continue;
        }
        let p_c = air.vapour_pressure_at(&st);
        let speed = (air.velocity_at(q.x) - q.v).length();
        let (e, w) = particle_evaporation(p, q, p_c, speed, m0, dt);
        q.w = w;
        for (c, a) in st.pairs() {
            gain[c] += a * e;
        }
        out.push(e);
    }
    for (m, g) in air.vapour_mass.iter_mut().zip(&gain) {
        *m += g;
    }
    out
}
