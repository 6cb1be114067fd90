//! Constants of one air step (Alg. 4.1 lines 8–11) and the air inlets, filled from the
//! `[air]` settings.

use glam::DVec3;

/// Physical and numerical constants of the air step. SI units, temperatures in °C.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirParams {
    /// Gravity [m/s²] (the scene's, usually (0, −9.81, 0)); buoyancy acts against it.
    pub gravity: [f64; 3],
    /// Ambient temperature T_amb of Eq. 4.3 [°C].
    pub ambient_temperature: f64,
    /// Eq. 4.3's α [m/s² per kg/m³]. Implementation form (design note A2):
    /// a_buoy = α (ρ_c − ρ_amb) ĝ − β (T_c − T_amb) ĝ, ĝ the unit gravity direction: vapour
    /// above ambient sinks, warm air rises. ρ_amb is subtracted (the thesis writes ρ_c) so a
    /// uniformly humid room stays still even with open faces.
    pub alpha: f64,
    /// Eq. 4.3's β [m/(s² K)]; Boussinesq: |g| / T_amb in kelvin (0.0335 at 20 °C).
    pub beta: f64,
    /// Ambient vapour density ρ_amb of Eq. 4.3 [kg/m³].
    pub ambient_vapour: f64,
    /// Vorticity confinement ε ([FSJ01]); 0 turns it off.
    pub vorticity: f64,
    /// Thermal diffusivity of air a_air = κ/(ρ C) [m²/s].
    pub heat_diffusivity: f64,
    /// Diffusivity of water vapour in air D_v [m²/s].
    pub vapour_diffusivity: f64,
    /// Air density ρ_air [kg/m³] (pressure scale, heat capacity of a cell).
    pub density: f64,
    /// Relative residual ‖r‖/‖b‖ at which the pressure solve stops.
    pub pressure_tolerance: f64,
    /// Most CG iterations per step.
    pub pressure_max_iterations: u32,
}

impl Default for AirParams {
    fn default() -> Self {
        AirParams {
            gravity: [0.0, -9.81, 0.0],
            ambient_temperature: 20.0,
            alpha: 0.0,
            beta: 9.81 / 293.15,
            ambient_vapour: 0.0,
            vorticity: 0.0,
            heat_diffusivity: 2.2e-5,
            vapour_diffusivity: 2.5e-5,
            density: 1.204,
            pressure_tolerance: 1e-5,
            pressure_max_iterations: 200,
        }
    }
}

/// Where an inlet imposes its air.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InletShape {
    /// An axis-aligned box [m].
    Box { min: DVec3, max: DVec3 },
    /// A disc one cell thick around `centre`, normal to `normal`.
    Disc {
        centre: DVec3,
        normal: DVec3,
        radius: f64,
    },
}

impl InletShape {
    /// Does the inlet hold point `p` (a cell centre), for cell edge `dx`?
    pub fn contains(&self, p: DVec3, dx: f64) -> bool {
        match *self {
            InletShape::Box { min, max } => p.cmpge(min).all() && p.cmple(max).all(),
            InletShape::Disc {
                centre,
                normal,
                radius,
            } => {
                let n = normal.normalize_or_zero();
                let d = p - centre;
                let along = d.dot(n);
                along.abs() <= 0.5 * dx && (d - along * n).length() <= radius
            }
        }
    }
}

/// An air inlet (Fig. 4.6–4.8: moist warm air blown onto a surface): the cells whose centre
/// it holds become [`super::CellKind::Inlet`] cells that blow `velocity` into their air
/// neighbours and hold `temperature` and `vapour` every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirInlet {
    pub shape: InletShape,
    /// [m/s].
    pub velocity: DVec3,
    /// [°C].
    pub temperature: f64,
    /// Vapour density [kg/m³] (the settings give relative humidity; Eq. 4.4 and 4.5 convert).
    pub vapour: f64,
}
