//! Decompositions of the concentration flux into a transported concentration c and a transport
//! velocity v with j = c · v (dissertation Sec. 6.3), the fields that streamlines follow.

use glam::DVec3;

use super::flux::FluxSample;

// Which flux a stream line follows: a setting (`feathers.flux`), so it lives in the settings.
pub use crate::settings::FluxKind;

/// A flux as concentration × velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decomposed {
    pub concentration: f64,
    pub velocity: DVec3,
}

impl Decomposed {
    /// j = c · v.
    pub fn flux(&self) -> DVec3 {
        self.concentration * self.velocity
    }
}

fn normalize_or_zero(v: DVec3) -> DVec3 {
    let l = v.length();
    if l > 0.0 {
        v / l
    } else {
        DVec3::ZERO
    }
}

/// Mean diffusive velocity (Eq. 6.6): j_d / c, its length bounded by `v_max` (c → 0 diverges).
pub fn diffusive_mean(j_d: DVec3, c: f64, v_max: f64) -> Decomposed {
    let v = if c > 0.0 { j_d / c } else { DVec3::ZERO };
    let speed = v.length();
    let velocity = if c <= 0.0 && j_d.length_squared() > 0.0 {
        // No concentration: the bound decides the speed.
        normalize_or_zero(j_d) * v_max
    } else if speed > v_max {
        v * (v_max / speed)
    } else {
        v
    };
    let s = velocity.length();
    Decomposed {
        // c such that c · v = j_d along the velocity (c unchanged unless the bound applied).
        concentration: if s > 0.0 { j_d.length() / s } else { c },
        velocity,
    }
}

/// Maximum velocity decomposition (Eq. 6.7): speed v_max along j_d, c_d = |j_d| / v_max.
pub fn diffusive_max(j_d: DVec3, v_max: f64) -> Decomposed {
    Decomposed {
        concentration: j_d.length() / v_max,
        velocity: normalize_or_zero(j_d) * v_max,
    }
}

/// Eq. 6.11: the concentration carried by v_m, from the parts of v_a and v_d along it.
pub fn unified_max_concentration(c_a: f64, v_a: DVec3, c_d: f64, v_d: DVec3, v_m: DVec3) -> f64 {
    let m = normalize_or_zero(v_m);
    let wa = normalize_or_zero(v_a).dot(m).max(0.0) * v_a.length();
    let wd = normalize_or_zero(v_d).dot(m).max(0.0) * v_d.length();
    if wa + wd > 0.0 {
        (wa * c_a + wd * c_d) / (wa + wd)
    } else {
        0.5 * (c_a + c_d)
    }
}

/// The flux `kind` at a sample, as c · v.
pub fn decompose(kind: FluxKind, s: &FluxSample, v_max: f64) -> Decomposed {
    let c = s.concentration;
    let advective = Decomposed {
        concentration: c,
        velocity: s.velocity,
    };
    match kind {
        // The air's flux (`flux::AirFlux`) is its velocity with c = 1.
        FluxKind::Advective | FluxKind::Air => advective,
        FluxKind::DiffusiveMean => diffusive_mean(s.diffusive, c, v_max),
        FluxKind::DiffusiveMax => diffusive_max(s.diffusive, v_max),
        FluxKind::UnifiedMean => {
            // Eq. 6.8 with c_t = c: j_t = c (v_a + v_d^mean) (= j_a + j_d unless the bound cut
            // v_d^mean).
            let d = diffusive_mean(s.diffusive, c, v_max);
            Decomposed {
                concentration: c,
                velocity: s.velocity + d.velocity,
            }
        }
        FluxKind::UnifiedMax => {
            let d = diffusive_max(s.diffusive, v_max);
            let v_m = s.velocity + d.velocity;
            Decomposed {
                concentration: unified_max_concentration(
                    c,
                    s.velocity,
                    d.concentration,
                    d.velocity,
                    v_m,
                ),
                velocity: v_m,
            }
        }
    }
}
