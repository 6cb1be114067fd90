//! The transfer function of the volume renderer (dissertation Sec. 5.1, 5.3.1), in one place:
//! the colour map (re-exported from [`super::colormap`]) and the opacity curve sampled into the
//! table the GPU reads, the value range mapped onto it, its CPU lookup, and the 2-D table of
//! colour and absorption bounds over every value interval that the error analysis reads.

pub use super::colormap::ColorMap;
use crate::render::colormap::opacity_at;
use crate::settings::{RenderSettings, VolumeSettings};

/// Entries of the transfer-function table (`TF_SIZE` in WGSL).
pub const TF_SIZE: usize = 256;

/// The transfer function as the GPU reads it: the colour map's linear RGB and the opacity curve.
pub fn transfer_table(colormap: &ColorMap, volume: &VolumeSettings) -> Vec<[f32; 4]> {
    let curve = volume.opacity_curve(colormap);
    (0..TF_SIZE)
        .map(|i| {
            let q = i as f32 / (TF_SIZE - 1) as f32;
            let c = colormap.sample(q);
            [c[0], c[1], c[2], opacity_at(curve, q)]
        })
        .collect()
}

/// The value range mapped onto [0, 1]: `settings.range`, or `auto` when that is [0, 0].
pub fn value_range(settings: &RenderSettings, auto: [f32; 2]) -> [f32; 2] {
    if settings.range == [0.0, 0.0] {
        auto
    } else {
        settings.range
    }
}

/// The transfer function at `q` (colour, κ), interpolated linearly between table entries as
/// `transfer_at` in shaders/raycast_march.wgsl.
pub fn transfer_at(transfer: &[[f32; 4]], absorption: f64, q: f64) -> ([f64; 3], f64) {
    let x = q.clamp(0.0, 1.0) * (TF_SIZE - 1) as f64;
    let i = (x.floor() as usize).min(TF_SIZE - 2);
    let f = x - i as f64;
    let v: [f64; 4] =
        std::array::from_fn(|k| transfer[i][k] as f64 * (1.0 - f) + transfer[i + 1][k] as f64 * f);
    ([v[0], v[1], v[2]], v[3] * absorption)
}

/// Min and max of colour and absorption κ of the transfer function over every interval of
/// table nodes [lo, hi] (the 2-D lookup texture of Sec. 5.3.1). A sample's radiance
/// c (1 − e^(−κ Δs)) grows with c and with κ, so these bound it.
pub struct TransferBounds {
    /// [colour_min rgb, κ_min, colour_max rgb, κ_max] at lo · TF_SIZE + hi.
    table: Vec<[f32; 8]>,
}

impl TransferBounds {
    pub fn new(transfer: &[[f32; 4]], absorption: f32) -> Self {
        let value = |i: usize| {
            let t = transfer[i];
            [t[0], t[1], t[2], t[3] * absorption]
        };
        let mut table = vec![[0.0f32; 8]; TF_SIZE * TF_SIZE];
        for lo in 0..TF_SIZE {
            let mut acc = {
                let v = value(lo);
                [v[0], v[1], v[2], v[3], v[0], v[1], v[2], v[3]]
            };
            for hi in lo..TF_SIZE {
                let v = value(hi);
                for c in 0..4 {
                    acc[c] = acc[c].min(v[c]);
                    acc[4 + c] = acc[4 + c].max(v[c]);
                }
                table[lo * TF_SIZE + hi] = acc;
            }
        }
        Self { table }
    }

    /// The whole table, [colour_min rgb, κ_min, colour_max rgb, κ_max] at lo · TF_SIZE + hi
    /// (what the GPU's analysis pass reads as `tf_bounds`).
    pub fn entries(&self) -> &[[f32; 8]] {
        &self.table
    }

    /// [colour_min rgb, κ_min, colour_max rgb, κ_max] over Q in [q_lo, q_hi] (values in
    /// [0, 1]); the table is interpolated linearly, so the nodes around the interval bound it.
    pub fn over(&self, q_lo: f32, q_hi: f32) -> [f32; 8] {
        let n = (TF_SIZE - 1) as f32;
        let lo = (q_lo.clamp(0.0, 1.0) * n).floor() as usize;
        let hi = ((q_hi.clamp(0.0, 1.0) * n).ceil() as usize).max(lo);
        self.table[lo * TF_SIZE + hi.min(TF_SIZE - 1)]
    }
}
