//! Dynamic particle adjustment (Sec. 4.2.1, 4.4.4; Alg. 4.1 l. 18; design note §2.11, A17).
//!
//! Evaporation and condensation leave particles with mass weights w ∈ (0, 1] (`position.w`).
//! Each step, a particle with w_i < 1 − 10⁻⁶ proposes one fluid neighbour j of its material
//! within [`AdjustParams::merge_radius`]:
//!
//! - **merge** with the smallest w_j such that w_i + w_j ≤ 1: w_n = w_i + w_j,
//!   x_n = (x_i w_i + x_j w_j)/w_n (Eq. 4.12), velocity, temperature and concentration the
//!   w-weighted averages (momentum, heat at equal C, dye conserved); j is marked dead
//!   (w = 0) and dropped by the next step's grid build;
//! - else **redistribute** with the largest w_j when |w_i − w_j| > threshold: the larger one
//!   gives Δw = w_big − (w_i + w_j)/2 to the smaller one, whose v, T, c become
//!   (w_s q_s + Δw q_big)/(w_s + Δw); positions unchanged (A17). Both end at (w_i + w_j)/2.
//!
//! Ties go to the smaller index. Pairing is order-independent (u32 `atomicMin` on a slot of
//! the partner, then an accept pass: the pair is valid iff it won the partner's slot, the
//! partner proposed nobody (or, mutually, the proposer is the smaller index) and nobody else
//! proposed the proposer), so every particle is in at most one operation per step and two
//! runs are bit-identical.
//!
//! [`reference`] is the CPU twin (f32 decisions as on the GPU, f64 arithmetic); [`gpu`] the
//! passes `phase_adjust_propose`, `_accept`, `_apply`. They run after the SPH step (a
//! [`crate::sim::gpu::StepExtension`]) on state A, which is in the cell order of the step's
//! neighbour grid then: the candidates are the particles listed in the 27 grid cells around
//! the proposer's current cell (the grid is the one the step started from, so a particle that
//! moved more than h − r during the step is not seen: no candidate, never a wrong one).

pub mod gpu;
pub mod reference;

use crate::gpu::Constant;

/// Parameters of the adjustment (the lead wires them to settings `[phase]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdjustParams {
    /// Whether particles merge and redistribute at all.
    pub enabled: bool,
    /// Neighbour radius of a proposal, in particle spacings s (A17: 1.5). At most h/s: the
    /// search covers the 27 grid cells around the particle.
    pub merge_radius: f64,
    /// Redistribute only when |w_i − w_j| exceeds this (A17: 0.2).
    pub redistribute_threshold: f64,
}

impl Default for AdjustParams {
    fn default() -> Self {
        Self {
            enabled: true,
            merge_radius: 1.5,
            redistribute_threshold: 0.2,
        }
    }
}

impl AdjustParams {
    /// The neighbour radius in metres for spacing `s` and support radius `h` (≤ h, the
    /// reach of the 27-cell search).
    pub fn radius(&self, spacing: f32, h: f32) -> f32 {
        ((self.merge_radius as f32) * spacing).clamp(0.0, h)
    }
}

/// Particles with a weight at or above this do not propose (they are full).
pub const FULL_WEIGHT: f32 = 1.0 - 1e-6;

/// No particle (an empty slot or proposal).
pub const NONE: u32 = u32::MAX;

/// Threads per workgroup of the adjustment passes (`ADJUST_WG` in WGSL).
pub const WORKGROUP: u32 = 64;

/// The constants of the `phase_adjust_*` passes' prelude.
pub fn wgsl_constants() -> Vec<Constant> {
    vec![
        Constant::u32("ADJUST_WG", WORKGROUP),
        Constant::u32("ADJUST_NONE", NONE),
        Constant::f32("ADJUST_FULL_WEIGHT", FULL_WEIGHT),
        Constant::u32(
            "ADJUST_MAX_GROUPS",
            crate::gpu::live::MAX_GROUPS_PER_DIMENSION,
        ),
        Constant::u32(
            "STEP_STEPPING_WORD",
            (std::mem::offset_of!(crate::sim::gpu_types::StepState, stepping) / 4) as u32,
        ),
    ]
}
