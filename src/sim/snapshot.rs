//! The particle state read back to the CPU (tests, export, the CPU reference's warm start), and
//! the decoding of what the GPU packs: the surface indicator q = φ/d and the diffusive flux.

use glam::{Vec3, Vec4};

/// The particle state read back to the CPU (cell order, as on the GPU).
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    pub position: Vec<Vec4>,
    pub velocity: Vec<Vec4>,
    pub concentration: Vec<f32>,
    pub temperature: Vec<f32>,
    pub material: Vec<u32>,
    /// (density, pressure, surface δ, surface flag) of the last step.
    pub fields: Vec<Vec4>,
    /// (diffusive flux j_d, surface area A) of the last step.
    pub jd: Vec<Vec4>,
}

/// The solver's per-particle buffers as read back, element for element.
pub struct RawParticles {
    pub position: Vec<Vec4>,
    /// xyz velocity, w the material index as `u32` bits.
    pub velocity: Vec<Vec4>,
    pub concentration: Vec<f32>,
    pub temperature: Vec<f32>,
    /// (ρ, p, q = φ/d, A).
    pub fields: Vec<Vec4>,
    /// j_d packed by `encode_flux` (common/sph.wgsl).
    pub jd: Vec<[u32; 2]>,
}

impl Snapshot {
    /// Decodes the raw buffers; `spacing` is the rest spacing s (d = s/2 in Eq. 3.17).
    pub fn decode(raw: RawParticles, spacing: f32) -> Self {
        let d = 0.5 * spacing;
        Self {
            material: raw.velocity.iter().map(|v| v.w.to_bits()).collect(),
            velocity: raw
                .velocity
                .iter()
                .map(|v| v.truncate().extend(0.0))
                .collect(),
            position: raw.position,
            concentration: raw.concentration,
            temperature: raw.temperature,
            // As surface_delta and is_surface in common/sph.wgsl.
            fields: raw
                .fields
                .iter()
                .map(|f| {
                    let delta = if f.z < 0.0 { (1.0 + f.z) / d } else { 0.0 };
                    let flag = if f.z > -0.5 { 1.0 } else { 0.0 };
                    Vec4::new(f.x, f.y, delta, flag)
                })
                .collect(),
            jd: raw
                .jd
                .iter()
                .zip(&raw.fields)
                .map(|(j, f)| decode_flux(*j).extend(f.w))
                .collect(),
        }
    }

    /// Particles in the snapshot.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}

/// Decodes `encode_flux` of common/sph.wgsl: length as f32 bits, direction octahedral in two
/// 16-bit snorms.
pub fn decode_flux(w: [u32; 2]) -> Vec3 {
    let m = f32::from_bits(w[0]);
    if m.is_nan() || m <= 0.0 {
        return Vec3::ZERO;
    }
    let snorm = |b: u32| ((b & 0xffff) as u16 as i16 as f32 / 32767.0).max(-1.0);
    let (ex, ey) = (snorm(w[1]), snorm(w[1] >> 16));
    let mut n = Vec3::new(ex, ey, 1.0 - ex.abs() - ey.abs());
    if n.z < 0.0 {
        let sx = if ex >= 0.0 { 1.0 } else { -1.0 };
        let sy = if ey >= 0.0 { 1.0 } else { -1.0 };
        n.x = (1.0 - ey.abs()) * sx;
        n.y = (1.0 - ex.abs()) * sy;
    }
    m * n.normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flux_decoding_inverts_the_octahedral_encoding() {
        // The WGSL encoder, transcribed (pack2x16snorm rounds to nearest).
        fn encode(v: Vec3) -> [u32; 2] {
            let m = v.length();
            let n = v / (v.x.abs() + v.y.abs() + v.z.abs());
            let (mut ex, mut ey) = (n.x, n.y);
            if n.z < 0.0 {
                ex = (1.0 - n.y.abs()) * if n.x >= 0.0 { 1.0 } else { -1.0 };
                ey = (1.0 - n.x.abs()) * if n.y >= 0.0 { 1.0 } else { -1.0 };
            }
            let s = |e: f32| ((e.clamp(-1.0, 1.0) * 32767.0).round() as i16 as u16) as u32;
            [m.to_bits(), s(ex) | (s(ey) << 16)]
        }
        for v in [
            Vec3::new(1e-7, -3e-7, 2e-7),
            Vec3::new(-0.3, 0.2, -0.9),
            Vec3::new(0.0, 0.0, -5.0),
            Vec3::new(2.0, -1.0, 0.0),
        ] {
            let d = decode_flux(encode(v));
            assert!((d - v).length() <= 1e-4 * v.length(), "{v} -> {d}");
        }
        assert_eq!(decode_flux([0, 0]), Vec3::ZERO);
    }

    #[test]
    fn decoding_splits_material_and_surface_fields() {
        let raw = RawParticles {
            position: vec![Vec4::new(1.0, 2.0, 3.0, 1.0)],
            velocity: vec![Vec3::new(0.5, 0.0, 0.0).extend(f32::from_bits(3))],
            concentration: vec![0.25],
            temperature: vec![20.0],
            // q = −0.25: inside the surface layer (flag), δ = (1 − 0.25) / d.
            fields: vec![Vec4::new(1000.0, 5.0, -0.25, 0.125)],
            jd: vec![[0, 0]],
        };
        let s = Snapshot::decode(raw, 0.02);
        assert_eq!(s.len(), 1);
        assert_eq!(s.material, [3]);
        assert_eq!(s.velocity[0], Vec4::new(0.5, 0.0, 0.0, 0.0));
        assert_eq!(s.fields[0], Vec4::new(1000.0, 5.0, 0.75 / 0.01, 1.0));
        assert_eq!(s.jd[0], Vec4::new(0.0, 0.0, 0.0, 0.125));
        let empty = RawParticles {
            position: vec![],
            velocity: vec![],
            concentration: vec![],
            temperature: vec![],
            fields: vec![],
            jd: vec![],
        };
        assert!(Snapshot::decode(empty, 0.02).is_empty());
    }
}
