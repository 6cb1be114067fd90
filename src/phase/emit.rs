//! Particle condensation, texture → particles (dissertation Sec. 4.4.3, Alg. 4.1 line 17), the
//! f64 reference. The thesis says only that "particles are emitted at the seed positions" once
//! "sufficient mass is present", and that the wetting history keeps particles from being
//! emitted next to texels already covered by liquid (design note A14, A15). Read here as:
//!
//! - each Poisson seed σ owns a footprint, the texels whose nearest seed it is; it holds
//!   M_σ = Σ_{t ∈ σ} m_t;
//! - σ emits when M_σ ≥ w_emit·m0, no texel of its footprint was touched by liquid within the
//!   wetting time, and no liquid particle lies within the contact radius of the seed;
//! - the new particle has weight w = min(M_σ / m0, 1), sits at the seed (one particle radius
//!   off the wall), is at rest, has the footprint's mass-weighted temperature and no dye;
//! - the footprint gives exactly w·m0, each texel in proportion to its mass
//!   (m_t ← m_t (1 − w m0 / M_σ)), so no texel goes below 0 and the total is kept.
//!
//! Emitted particles are listed in seed order, which is the order the GPU's prefix scan gives
//! them their slots (deterministic).

use glam::DVec3;

/// The constants of one emission pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitParams {
    /// Mass of a full particle m0 = ρ0 v, kg.
    pub particle_mass: f64,
    /// A footprint emits once it holds `emit_weight · m0`.
    pub emit_weight: f64,
    /// Seconds after a contact during which a texel blocks its seed.
    pub wetting_time: f64,
    /// No emission with a liquid particle closer than this to the seed, m (the spacing s).
    pub contact_radius: f64,
}

/// One emitted particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Emitted {
    pub seed: u32,
    pub position: DVec3,
    /// Mass weight w ∈ (0, 1].
    pub weight: f64,
    /// °C: the footprint's mass-weighted texel temperature.
    pub temperature: f64,
}

/// Seeds and their footprints: `texels[offsets[σ]..offsets[σ + 1]]` are seed σ's texels.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Footprints {
    pub positions: Vec<DVec3>,
    pub offsets: Vec<u32>,
    pub texels: Vec<u32>,
}

impl Footprints {
    /// From each texel's seed (`seed_of[t]`, `u32::MAX` = none) and the seeds' positions.
    pub fn from_texel_seeds(positions: Vec<DVec3>, seed_of: &[u32]) -> Self {
        let mut counts = vec![0u32; positions.len() + 1];
        for &s in seed_of {
            if (s as usize) < positions.len() {
                counts[s as usize + 1] += 1;
            }
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let offsets = counts.clone();
        let mut next = counts;
        let mut texels = vec![0u32; offsets.last().copied().unwrap_or(0) as usize];
        for (t, &s) in seed_of.iter().enumerate() {
            if (s as usize) < positions.len() {
                texels[next[s as usize] as usize] = t as u32;
                next[s as usize] += 1;
            }
        }
        Self {
            positions,
            offsets,
            texels,
        }
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Seed σ's texels, in texel order.
    pub fn of(&self, seed: usize) -> &[u32] {
        &self.texels[self.offsets[seed] as usize..self.offsets[seed + 1] as usize]
    }
}

/// The texels' dynamic state the emission reads and changes.
pub struct TexelState<'a> {
    pub mass: &'a mut [f64],
    pub temperature: &'a [f64],
    /// Time of the last liquid contact, s (−∞ or a large negative number: never).
    pub last_contact: &'a [f64],
}

/// One emission pass at time `now`: the particles emitted, in seed order; `texels.mass` loses
/// exactly their mass. `liquid` are the live particles' positions.
pub fn emit(
    seeds: &Footprints,
    texels: TexelState<'_>,
    liquid: &[DVec3],
    now: f64,
    p: &EmitParams,
) -> Vec<Emitted> {
    let mut out = Vec::new();
    let r2 = p.contact_radius * p.contact_radius;
    for (s, &x) in seeds.positions.iter().enumerate() {
        let footprint = seeds.of(s);
        let mass: f64 = footprint.iter().map(|&t| texels.mass[t as usize]).sum();
        if mass <= 0.0 || mass < p.emit_weight * p.particle_mass {
            continue;
        }
        let touched = footprint
            .iter()
            .any(|&t| now - texels.last_contact[t as usize] < p.wetting_time);
        if touched || liquid.iter().any(|&q| (q - x).length_squared() < r2) {
            continue;
        }
        // Below a full particle the footprint gives all it holds (keep = 0 exactly, not a
        // rounding error below it).
        let (weight, keep) = if mass >= p.particle_mass {
            (1.0, 1.0 - p.particle_mass / mass)
        } else {
            (mass / p.particle_mass, 0.0)
        };
        let temperature = footprint
            .iter()
            .map(|&t| texels.mass[t as usize] * texels.temperature[t as usize])
            .sum::<f64>()
            / mass;
        for &t in footprint {
            texels.mass[t as usize] *= keep;
        }
        out.push(Emitted {
            seed: s as u32,
            position: x,
            weight,
            temperature,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random sequence in [0, 1) (SplitMix64).
    fn rng(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// 40 seeds on a line, 6 texels each, random masses around the threshold.
    fn case(state: &mut u64) -> (Footprints, Vec<f64>, Vec<f64>, Vec<f64>) {
        let seeds: Vec<DVec3> = (0..40)
            .map(|i| DVec3::new(i as f64 * 0.01, 0.0, 0.0))
            .collect();
        let seed_of: Vec<u32> = (0..240).map(|t| t / 6).collect();
        let mass: Vec<f64> = (0..240).map(|_| rng(state) * 0.1e-6).collect();
        let temp: Vec<f64> = (0..240).map(|_| 5.0 + 10.0 * rng(state)).collect();
        let contact: Vec<f64> = (0..240)
            .map(|_| if rng(state) < 0.02 { 0.9 } else { -1e30 })
            .collect();
        (
            Footprints::from_texel_seeds(seeds, &seed_of),
            mass,
            temp,
            contact,
        )
    }

    const P: EmitParams = EmitParams {
        particle_mass: 1e-6,
        emit_weight: 0.25,
        wetting_time: 0.5,
        contact_radius: 0.01,
    };

    #[test]
    fn emission_takes_exactly_the_emitted_mass_from_the_texels() {
        let mut state = 7;
        for _ in 0..20 {
            let (seeds, mut mass, temp, contact) = case(&mut state);
            let before = mass.clone();
            let liquid = [DVec3::new(0.1, 0.005, 0.0)];
            let out = emit(
                &seeds,
                TexelState {
                    mass: &mut mass,
                    temperature: &temp,
                    last_contact: &contact,
                },
                &liquid,
                1.0,
                &P,
            );
            assert!(!out.is_empty());
            let taken: f64 = before.iter().sum::<f64>() - mass.iter().sum::<f64>();
            let emitted: f64 = out.iter().map(|e| e.weight * P.particle_mass).sum();
            assert!(
                (taken - emitted).abs() <= 1e-12 * emitted,
                "{taken} {emitted}"
            );
            for e in &out {
                let s = e.seed as usize;
                let m: f64 = seeds.of(s).iter().map(|&t| before[t as usize]).sum();
                assert!(m >= P.emit_weight * P.particle_mass);
                assert!(e.weight > 0.0 && e.weight <= 1.0);
                assert!((e.position - liquid[0]).length() >= P.contact_radius);
                assert!(seeds
                    .of(s)
                    .iter()
                    .all(|&t| 1.0 - contact[t as usize] >= 0.5));
                let (lo, hi) = seeds
                    .of(s)
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(lo, hi), &t| {
                        (lo.min(temp[t as usize]), hi.max(temp[t as usize]))
                    });
                assert!(e.temperature >= lo - 1e-12 && e.temperature <= hi + 1e-12);
            }
            // What did not emit kept its mass, and nothing went negative.
            for s in 0..seeds.len() {
                if !out.iter().any(|e| e.seed as usize == s) {
                    for &t in seeds.of(s) {
                        assert_eq!(mass[t as usize], before[t as usize]);
                    }
                }
            }
            assert!(mass.iter().all(|&m| m >= 0.0));
        }
    }

    #[test]
    fn a_full_footprint_emits_one_full_particle_and_keeps_the_rest() {
        let seeds = Footprints::from_texel_seeds(vec![DVec3::ZERO], &[0, 0, u32::MAX, 0]);
        assert_eq!(seeds.of(0), &[0, 1, 3]);
        let mut mass = vec![1.5e-6, 0.5e-6, 9.0, 1.0e-6];
        let out = emit(
            &seeds,
            TexelState {
                mass: &mut mass,
                temperature: &[10.0, 20.0, 99.0, 30.0],
                last_contact: &[-1e30; 4],
            },
            &[],
            0.0,
            &P,
        );
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].weight, 1.0);
        // (1.5·10 + 0.5·20 + 1·30) / 3 = 55/3.
        assert!((out[0].temperature - 55.0 / 3.0).abs() < 1e-12);
        // 3 µg held, 1 µg taken: each texel keeps 2/3; the texel of no seed is untouched.
        for (got, want) in mass.iter().zip([1.0e-6, 1.0e-6 / 3.0, 9.0, 2.0e-6 / 3.0]) {
            assert!((got - want).abs() < 1e-18, "{got} {want}");
        }
    }
}
