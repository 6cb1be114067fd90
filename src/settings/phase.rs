//! `phase`: evaporation and condensation of ch. 4 (Sec. 4.4) — the surface evaporation rate
//! (Eq. 4.6, 4.10, 4.11), particles that shrink and vanish (Sec. 4.4.3), water films on
//! textured rigid surfaces (Alg. 4.2), particles emitted from the films, and the merging of
//! small particles (Sec. 4.4.4, Eq. 4.12). Which boundaries carry films is each boundary's
//! `texture` table; this branch holds the process's own constants.

use serde::{Deserialize, Serialize};

use super::{positive, Invalid, Settings, Warning};

/// Evaporation and condensation.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PhaseSettings {
    /// Evaporate liquid into the air and condense vapour onto textured boundaries (needs
    /// `air.enabled`). Default false.
    pub enabled: bool,
    /// a of Eq. 4.6 in s/m (kg/(m²·s·Pa)): the still-air mass transfer coefficient. The thesis
    /// gives no value; the default is the Carrier/ASHRAE pool formula at the 74 % Smith et al.
    /// measured for undisturbed pools (design note A8). Default 2.7e-8.
    pub a: f64,
    /// b of Eq. 4.6 in s²/m²: how much the air's speed raises evaporation (never condensation,
    /// Eq. 4.11). Default 2.4e-8.
    pub b: f64,
    /// Multiplies a and b: at the physical values a 25 mm drop at 100 °C takes about 2.5 hours
    /// to evaporate, so demonstration scenes exaggerate the rates (about 1000) to see it in
    /// seconds. Default 1.
    pub exaggeration: f64,
    /// Density of the water in films and emitted particles' source, ρ_w in kg/m³ (a texel holds
    /// at most ρ_w A_t δ_max). Default 1000.
    pub film_density: f32,
    /// Mass weight w_min below which an evaporating particle vanishes, its rest going to the
    /// air (design note A18). Default 0.02.
    pub min_weight: f32,
    /// Merge small particles with neighbours and share mass between unequal ones
    /// (Sec. 4.4.4, Eq. 4.12). Default true.
    pub merge: bool,
    /// How far a particle looks for a partner to merge or share with, in particle spacings.
    /// Default 1.5.
    pub merge_radius: f32,
    /// Share mass between two neighbours whose weights differ by more than this (when they
    /// cannot merge, w_i + w_j > 1). Default 0.2.
    pub redistribute_threshold: f32,
    /// Let films emit particles (Sec. 4.4.3): a seed's footprint that holds enough water and
    /// has no liquid near becomes a particle. Default true.
    pub emission: bool,
    /// The mass a footprint must hold to emit, as a fraction of a full particle's mass.
    /// Default 0.25.
    pub emit_weight: f32,
    /// Seconds after a liquid particle touched a texel during which the texel takes no
    /// condensate and emits nothing (the wetting history, Sec. 4.2.3). Default 0.5.
    pub wetting_time: f32,
    /// Room for particles beyond the scene's, for emission; 0 = one per seed. Default 0.
    pub extra_particles: u32,
}

impl Default for PhaseSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            a: 2.7e-8,
            b: 2.4e-8,
            exaggeration: 1.0,
            film_density: 1000.0,
            min_weight: 0.02,
            merge: true,
            merge_radius: 1.5,
            redistribute_threshold: 0.2,
            emission: true,
            emit_weight: 0.25,
            wetting_time: 0.5,
            extra_particles: 0,
        }
    }
}

/// Most extra particles (`phase.extra_particles`).
pub const MAX_EXTRA_PARTICLES: u32 = 4_000_000;

impl PhaseSettings {
    /// Whether going from `a` to `b` needs the run built again: switching the process on or
    /// off, or the room for emitted particles (the particle buffers' capacity). Everything
    /// else is taken live ([`crate::phase::sim::PhaseSim::set_settings`]).
    pub fn needs_restart(a: &PhaseSettings, b: &PhaseSettings) -> bool {
        a.enabled != b.enabled || a.extra_particles != b.extra_particles
    }

    /// The effective a and b of Eq. 4.6 (× `exaggeration`).
    pub fn rates(&self) -> (f64, f64) {
        (self.a * self.exaggeration, self.b * self.exaggeration)
    }

    /// Checks the values at `path` (`phase`).
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        for (field, v) in [("a", self.a), ("b", self.b)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Invalid::at(
                    path,
                    field,
                    "must be a non-negative number (Eq. 4.6)",
                ));
            }
        }
        if !(self.exaggeration.is_finite() && self.exaggeration > 0.0 && self.exaggeration <= 1e9) {
            return Err(Invalid::at(path, "exaggeration", "must lie in (0, 1e9]"));
        }
        if !positive(self.film_density) {
            return Err(Invalid::at(path, "film_density", "must be positive"));
        }
        for (field, v, max) in [
            ("min_weight", self.min_weight, 0.5),
            ("redistribute_threshold", self.redistribute_threshold, 1.0),
            ("emit_weight", self.emit_weight, 1.0),
        ] {
            if !(v.is_finite() && v >= 0.0 && v <= max) {
                return Err(Invalid::at(path, field, format!("must lie in [0, {max}]")));
            }
        }
        if !(self.merge_radius.is_finite() && (0.5..=3.0).contains(&self.merge_radius)) {
            return Err(Invalid::at(
                path,
                "merge_radius",
                "must lie in [0.5, 3] particle spacings (the neighbour search reaches 2h)",
            ));
        }
        if !(self.wetting_time.is_finite() && self.wetting_time >= 0.0) {
            return Err(Invalid::at(path, "wetting_time", "must not be negative"));
        }
        if self.extra_particles > MAX_EXTRA_PARTICLES {
            return Err(Invalid::at(
                path,
                "extra_particles",
                format!("must be at most {MAX_EXTRA_PARTICLES}"),
            ));
        }
        Ok(())
    }

    /// Valid but probably not what was meant.
    pub fn warnings(&self, settings: &Settings, out: &mut Vec<Warning>) {
        if self.enabled && !settings.air.enabled {
            out.push(Warning::new(
                "phase.enabled",
                "is true but air.enabled is false: nothing evaporates or condenses without the \
                 air's vapour",
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rates_are_scaled_by_the_exaggeration() {
        let p = PhaseSettings {
            exaggeration: 1000.0,
            ..Default::default()
        };
        let (a, b) = p.rates();
        assert!((a / 2.7e-5 - 1.0).abs() < 1e-12 && (b / 2.4e-5 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_values_name_their_field() {
        type Break = fn(&mut PhaseSettings);
        let cases: [(&str, Break); 7] = [
            ("a", |p| p.a = -1.0),
            ("b", |p| p.b = f64::NAN),
            ("exaggeration", |p| p.exaggeration = 0.0),
            ("min_weight", |p| p.min_weight = 0.6),
            ("merge_radius", |p| p.merge_radius = 5.0),
            ("emit_weight", |p| p.emit_weight = 1.5),
            ("wetting_time", |p| p.wetting_time = -1.0),
        ];
        for (field, breaks) in cases {
            let mut p = PhaseSettings::default();
            assert!(p.validate("phase").is_ok());
            breaks(&mut p);
            let e = p.validate("phase").unwrap_err();
            assert_eq!(e.path, format!("phase.{field}"), "{e:?}");
        }
    }
}
