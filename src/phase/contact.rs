//! The wetting history (Sec. 4.2.3, 4.4.3; design note §2.10, A15), f64: a texel touched by a
//! liquid particle (one within the contact radius, one particle spacing) records the time; for
//! `wetting_time` seconds after its last contact it takes no condensate (Alg. 4.2: C_t = 0)
//! and its seed emits no particle. The reference of `shaders/phase_texel_contact.wgsl`.

use glam::DVec3;

/// Last contact time of a texel never touched [s].
pub const NEVER: f64 = -1e30;

/// One step of the history at time `now`: `last_contact` is updated in place for the texels
/// within `radius` of a particle of `particles` (position, mass weight; w ≤ 0: dead, ignored);
/// returns the wetted flag of every texel after it.
pub fn contact_step(
    texels: &[DVec3],
    particles: &[(DVec3, f64)],
    radius: f64,
    now: f64,
    wetting_time: f64,
    last_contact: &mut [f64],
) -> Vec<bool> {
    texels
        .iter()
        .zip(last_contact.iter_mut())
        .map(|(x, last)| {
            if particles
                .iter()
                .any(|(p, w)| *w > 0.0 && (*x - *p).length_squared() < radius * radius)
            {
                *last = now;
            }
            now - *last < wetting_time
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_touched_texel_stays_wetted_for_the_wetting_time() {
        let texels = [DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0)];
        let mut last = [NEVER; 2];
        let near = [(DVec3::new(0.0, 0.005, 0.0), 1.0)];
        let w = contact_step(&texels, &near, 0.01, 1.0, 0.5, &mut last);
        assert_eq!(w, [true, false]);
        assert_eq!(last, [1.0, NEVER]);
        // Gone: wetted until 1.5 s, then dry.
        assert_eq!(
            contact_step(&texels, &[], 0.01, 1.4, 0.5, &mut last),
            [true, false]
        );
        assert_eq!(
            contact_step(&texels, &[], 0.01, 1.5, 0.5, &mut last),
            [false, false]
        );
        // A dead particle touches nothing.
        let dead = [(DVec3::ZERO, 0.0)];
        assert_eq!(
            contact_step(&texels, &dead, 0.01, 2.0, 0.5, &mut last),
            [false, false]
        );
    }
}
