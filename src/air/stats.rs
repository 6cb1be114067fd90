//! What the air is doing, for `run.json` and the statistics panel: vapour mass (the quantity
//! issue 18's phase changes must conserve with the liquid's), air temperature and humidity
//! ranges, the fastest air and the last pressure solve. Sums are f64 over the f32 fields read
//! back, in cell order, so the same run gives the same numbers.

use serde::Serialize;

use super::gpu::projection::GpuPressureReport;
use super::humidity::relative_humidity;
use super::{AirFields, AirGrid, Axis};

/// One frame's look at the air (`run.json` `frames[].air`).
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct AirStats {
    /// Cells that hold air this step (not liquid, solid or inlet).
    pub air_cells: usize,
    /// Σ ρ_c Δx³ over air cells, kg (Eq. 4.2).
    pub vapour_mass_kg: f64,
    /// Mean, lowest and highest air temperature T_c over air cells, °C.
    pub temperature_mean_c: f64,
    pub temperature_min_c: f64,
    pub temperature_max_c: f64,
    /// Highest relative humidity over air cells (Eq. 4.4, 4.5), 1 = saturated.
    pub relative_humidity_max: f64,
    /// Highest face speed |u_f| of any face, m/s.
    pub speed_max_m_s: f64,
    /// The last pressure solve of the step before the frame (absent when not read).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pressure: Option<PressureStats>,
}

/// The last projection (Alg. 4.1 line 11) of a frame.
#[derive(Serialize, Clone, Copy, Debug, PartialEq)]
pub struct PressureStats {
    pub iterations: u32,
    pub relative_residual: f32,
    pub converged: bool,
}

impl From<GpuPressureReport> for PressureStats {
    fn from(r: GpuPressureReport) -> Self {
        PressureStats {
            iterations: r.iterations,
            relative_residual: r.relative_residual,
            converged: r.converged,
        }
    }
}

impl AirStats {
    /// The statistics of `fields` on `grid` (no pressure report).
    pub fn of(grid: &AirGrid, fields: &AirFields<f32>) -> AirStats {
        let volume = grid.cell_volume();
        let mut air_cells = 0;
        let mut vapour = 0.0;
        let (mut sum_t, mut min_t, mut max_t) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
        let mut rh_max: f64 = 0.0;
        for (c, kind) in fields.kind.iter().enumerate() {
            if !kind.is_air() {
                continue;
            }
            let t = fields.temperature[c] as f64;
            let rho = fields.vapour[c] as f64;
            vapour += rho * volume;
            air_cells += 1;
            sum_t += t;
            min_t = min_t.min(t);
            max_t = max_t.max(t);
            rh_max = rh_max.max(relative_humidity(rho, t));
        }
        let speed_max = Axis::ALL
            .iter()
            .flat_map(|a| fields.velocity[a.index()].iter())
            .fold(0.0f64, |m, &u| m.max((u as f64).abs()));
        let (mean, min_t, max_t) = if air_cells == 0 {
            (0.0, 0.0, 0.0)
        } else {
            (sum_t / air_cells as f64, min_t, max_t)
        };
        AirStats {
            air_cells,
            vapour_mass_kg: vapour,
            temperature_mean_c: mean,
            temperature_min_c: min_t,
            temperature_max_c: max_t,
            relative_humidity_max: rh_max,
            speed_max_m_s: speed_max,
            pressure: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::air::humidity::vapour_density;
    use crate::air::{CellKind, FaceBoundary};
    use glam::DVec3;

    fn grid() -> AirGrid {
        AirGrid::new(
            DVec3::ZERO,
            DVec3::splat(0.4),
            0.05,
            2,
            [FaceBoundary::Closed; 6],
        )
    }

    #[test]
    fn sums_and_ranges_follow_the_definitions() {
        let g = grid();
        let rho = vapour_density(0.5, 20.0) as f32;
        let mut f = AirFields::uniform(&g, 20.0f32, rho);
        f.temperature[3] = 35.0;
        f.temperature[4] = -5.0;
        // A liquid cell counts for neither the vapour nor the temperatures.
        f.kind[5] = CellKind::Liquid;
        f.temperature[5] = 90.0;
        f.velocity[1][7] = -2.5;
        let s = AirStats::of(&g, &f);
        let n = g.cell_count();
        assert_eq!(s.air_cells, n - 1);
        let expected = rho as f64 * g.cell_volume() * (n - 1) as f64;
        assert!((s.vapour_mass_kg - expected).abs() < 1e-12 * expected);
        assert_eq!((s.temperature_min_c, s.temperature_max_c), (-5.0, 35.0));
        let mean = (20.0 * (n - 3) as f64 + 30.0) / (n - 1) as f64;
        assert!((s.temperature_mean_c - mean).abs() < 1e-12);
        // The −5 °C cell holds the 20 °C / 50 % vapour: supersaturated there (p_sat(−5) ≈ 4.2 hPa).
        assert!(s.relative_humidity_max > 1.0, "{}", s.relative_humidity_max);
        assert_eq!(s.speed_max_m_s, 2.5);
    }
}
