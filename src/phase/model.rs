//! The evaporation / condensation model of one surface (Sec. 4.1.2, 4.4.1), f64: the twin of
//! `shaders/common/phase.wgsl`. Temperatures in °C, pressures in Pa, masses in kg.
//!
//! - Eq. 4.4/4.5 (vapour pressure of a cell, saturation pressure): [`crate::air::humidity`];
//! - Eq. 4.6, the surface rate ([SLJ94]): r_s = A_s (a + b‖v‖)(p_sat(T_s) − p_c) [kg/s], a
//!   surface gains (r < 0) or loses (r > 0) water at this rate;
//! - Eq. 4.10: evaRate = max(r_s, 0);
//! - Eq. 4.11: condRate = max(−A_s a (p_sat(T_s) − p_c), 0): the same rate with b = 0, since the
//!   velocity term "introduces energy": it may raise evaporation, never condensation.
//!
//! a [s/m = kg/(m² s Pa)] and b [s²/m²] are not given by the thesis (design note A8); the
//! defaults are the Carrier/ASHRAE form at Smith et al.'s 74 %, and scenes exaggerate both
//! (`exaggeration`, ~10³) to evaporate in seconds rather than hours.

use crate::air::humidity::saturation_pressure;

/// The model's constants (the settings' `[phase]` is wired to it by the caller).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseParams {
    /// a of Eq. 4.6 [s/m] (design note A8: 2.7·10⁻⁸).
    pub a: f64,
    /// b of Eq. 4.6 [s²/m²] (design note A8: 2.4·10⁻⁸).
    pub b: f64,
    /// Factor on both a and b (1: physical; demo scenes ~10³, design note A8).
    pub exaggeration: f64,
    /// Liquid particles whose mass weight falls below this evaporate completely (design note
    /// A18: 0.02).
    pub min_weight: f64,
}

impl Default for PhaseParams {
    fn default() -> Self {
        PhaseParams {
            a: 2.7e-8,
            b: 2.4e-8,
            exaggeration: 1.0,
            min_weight: 0.02,
        }
    }
}

impl PhaseParams {
    /// The a that acts: a × exaggeration [s/m].
    pub fn a_eff(&self) -> f64 {
        self.a * self.exaggeration
    }
    /// The b that acts: b × exaggeration [s²/m²].
    pub fn b_eff(&self) -> f64 {
        self.b * self.exaggeration
    }
}

/// Eq. 4.6: r = A (a + b speed)(p_sat(T_s) − p_c) [kg/s] of a surface of area `area` [m²] at
/// `t_s` °C under air of vapour pressure `p_c` [Pa] moving at `speed` [m/s] relative to it.
pub fn surface_rate(p: &PhaseParams, area: f64, speed: f64, t_s: f64, p_c: f64) -> f64 {
    area * (p.a_eff() + p.b_eff() * speed) * (saturation_pressure(t_s) - p_c)
}

/// Eq. 4.10: the evaporation part max(r, 0) [kg/s].
pub fn evaporation_rate(p: &PhaseParams, area: f64, speed: f64, t_s: f64, p_c: f64) -> f64 {
    surface_rate(p, area, speed, t_s, p_c).max(0.0)
}

/// Eq. 4.11: the condensation part max(−A a (p_sat − p_c), 0) [kg/s] (b = 0: no speed).
pub fn condensation_rate(p: &PhaseParams, area: f64, t_s: f64, p_c: f64) -> f64 {
    (-surface_rate(p, area, 0.0, t_s, p_c)).max(0.0)
}

/// min(x / y, 1) with min(x / 0, 1) := 1 (design note A5), never below 0: the balance factors of
/// Alg. 4.2 lines 8, 9, 16.
pub fn balance_factor(x: f64, y: f64) -> f64 {
    if y > 0.0 {
        (x / y).clamp(0.0, 1.0)
    } else {
        1.0
    }
}
