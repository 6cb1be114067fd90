//! Which feather barbs a traced point grows (dissertation Sec. 6.4): the CPU twin of `barb_vs`
//! in shaders/feathers_draw.wgsl. A barb points along a flux that deviates from the traced one,
//! 1 − |ĵ_t · ĵ_other| > ε: along j_d unless a diffusive flux is traced, along j_a unless the
//! advective flux is traced.

use glam::DVec3;

use super::decompose::FluxKind;

/// One barb: its unit direction and its length in tube radii (before `barb_scale`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Barb {
    pub direction: DVec3,
    pub length: f64,
}

/// Barb length at |j| = c_ref · v_d^max, in tube radii (times `barb_scale`).
pub const BARB_LENGTH: f64 = 8.0;
/// Longest barb, relative to [`BARB_LENGTH`].
pub const MAX_RELATIVE_LENGTH: f64 = 2.5;

/// The barb along `other` on a line following `traced`, if it deviates by more than ε.
pub fn barb(
    traced: DVec3,
    other: DVec3,
    epsilon: f64,
    concentration_ref: f64,
    v_max: f64,
) -> Option<Barb> {
    let (lt, lo) = (traced.length(), other.length());
    if !(lt > 0.0 && lo > 0.0) {
        return None;
    }
    let o = other / lo;
    if 1.0 - (traced / lt).dot(o).abs() <= epsilon {
        return None;
    }
    let relative = lo / (concentration_ref * v_max).max(1e-12);
    Some(Barb {
        direction: o,
        length: BARB_LENGTH * relative.min(MAX_RELATIVE_LENGTH),
    })
}

/// The (diffusive, advective) barbs of a point whose traced flux is `traced`.
pub fn barbs(
    kind: FluxKind,
    traced: DVec3,
    advective: DVec3,
    diffusive: DVec3,
    epsilon: f64,
    concentration_ref: f64,
    v_max: f64,
) -> (Option<Barb>, Option<Barb>) {
    let diffusive_traced = matches!(kind, FluxKind::DiffusiveMean | FluxKind::DiffusiveMax);
    let d = (!diffusive_traced)
        .then(|| barb(traced, diffusive, epsilon, concentration_ref, v_max))
        .flatten();
    let a = (kind != FluxKind::Advective)
        .then(|| barb(traced, advective, epsilon, concentration_ref, v_max))
        .flatten();
    (d, a)
}
