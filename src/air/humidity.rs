//! Water vapour in air: the vapour pressure of a cell (Eq. 4.4, ideal gas [RY96]), the
//! saturation vapour pressure (Eq. 4.5, Magnus's formula with Sonntag's constants over water)
//! and the relative humidity between the two, in f64. Temperatures in °C, pressures in Pa,
//! vapour densities ρ_c in kg/m³.
//!
//! Eq. 4.4 as printed, p_c = m_c R_w (T_c − 273.15 °C) / V_c with T_c in °C, gives a negative
//! pressure at room temperature; the ideal gas law needs the absolute temperature, so the
//! implementation form is p_c = ρ_c R_w (T_c + 273.15) (design note A1).
//!
//! Magnus's formula is fitted for −45…60 °C; within 0…50 °C it stays within a few tenths of a
//! percent of the IAPWS saturation pressure (−0.28 % at 20 °C), at 100 °C it is 2.5 % high
//! (103 845 Pa for 101 418 Pa) and at 150 °C about 7 % (design note A27).

/// Specific gas constant of water vapour R_w [J/(kg·K)] (8.314 462 / 0.018 015 kg/mol).
pub const R_W: f64 = 461.5;
/// 0 °C in kelvin.
pub const KELVIN: f64 = 273.15;
/// Magnus's formula (Eq. 4.5): p_sat = 611.2 Pa · exp(17.62 T / (243.12 °C + T)).
pub const MAGNUS_P0: f64 = 611.2;
pub const MAGNUS_A: f64 = 17.62;
pub const MAGNUS_B: f64 = 243.12;

/// Saturation vapour pressure over water at `t` °C [Pa] (Eq. 4.5). Below −243.12 °C the
/// formula has a pole; temperatures are clamped just above it (0 Pa is the limit).
pub fn saturation_pressure(t: f64) -> f64 {
    let t = t.max(-MAGNUS_B + 1e-3);
    MAGNUS_P0 * (MAGNUS_A * t / (MAGNUS_B + t)).exp()
}

/// Vapour pressure of vapour density `rho_c` at `t` °C [Pa] (Eq. 4.4 corrected:
/// p = ρ_c R_w (T + 273.15)).
pub fn vapour_pressure(rho_c: f64, t: f64) -> f64 {
    rho_c * R_W * (t + KELVIN)
}

/// The vapour density that has pressure `p` at `t` °C (Eq. 4.4 solved for ρ_c) [kg/m³].
pub fn vapour_density_of_pressure(p: f64, t: f64) -> f64 {
    p / (R_W * (t + KELVIN).max(1e-9))
}

/// Saturation vapour density at `t` °C [kg/m³]: ρ_sat = p_sat(T) / (R_w T_K) (17.24 g/m³ at
/// 20 °C).
pub fn saturation_density(t: f64) -> f64 {
    vapour_density_of_pressure(saturation_pressure(t), t)
}

/// Vapour density of air at relative humidity `rh` (0…1) and `t` °C: RH · ρ_sat(T) [kg/m³].
pub fn vapour_density(rh: f64, t: f64) -> f64 {
    rh * saturation_density(t)
}

/// Relative humidity p_c / p_sat of vapour density `rho_c` at `t` °C (above 1: supersaturated,
/// which the air keeps, design note A13).
pub fn relative_humidity(rho_c: f64, t: f64) -> f64 {
    vapour_pressure(rho_c, t) / saturation_pressure(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_design_notes_table_of_eq_4_5() {
        // Design note §1.2: Magnus's values computed there (not from this code).
        for (t, p, rho_g) in [
            (0.0, 611.2, 4.85),
            (10.0, 1226.0, 9.38),
            (20.0, 2332.6, 17.24),
            (30.0, 4233.7, 30.26),
            (100.0, 103845.0, 603.0),
        ] {
            let got = saturation_pressure(t);
            assert!((got / p - 1.0).abs() < 1e-4, "{t} °C: {got} Pa for {p}");
            let rho = saturation_density(t) * 1e3;
            assert!((rho / rho_g - 1.0).abs() < 1e-3, "{t} °C: {rho} g/m³");
        }
    }

    #[test]
    fn relative_humidity_inverts_vapour_density() {
        for t in [-20.0, 0.0, 20.0, 37.5, 90.0] {
            for rh in [0.0, 0.3, 1.0, 1.2] {
                let rho = vapour_density(rh, t);
                assert!((relative_humidity(rho, t) - rh).abs() < 1e-12);
            }
        }
        assert!(saturation_pressure(-300.0).is_finite());
    }
}
