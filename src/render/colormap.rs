//! Colour maps (1-D transfer functions): files in `assets/transfer_functions/` list sRGB colours
//! evenly spaced over [0, 1]; they are expanded into a 256-entry linear-RGB table shared by the
//! GPU (a storage buffer) and the CPU reference.

use serde::Deserialize;

use crate::settings::{parse_with_spans, SettingsError, VolumeSettings, DEFAULT_OPACITY};

/// Entries in the lookup table.
pub const LUT_SIZE: usize = 256;

/// A colour map file.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ColorMapFile {
    #[serde(default)]
    name: String,
    #[serde(default)]
    description: String,
    /// sRGB colours as `#rrggbb`, evenly spaced from 0 to 1 (at least two).
    colors: Vec<String>,
    /// Optional opacity curve of the volume renderer: [value, opacity] points (values
    /// increasing, opacities in [0, 1]); used where `render.volume.opacity` is not set.
    #[serde(default)]
    opacity: Vec<[f32; 2]>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ColorMap {
    pub name: String,
    pub description: String,
    /// Linear RGBA, `LUT_SIZE` entries.
    pub lut: Vec<[f32; 4]>,
    /// The file's opacity curve for volume rendering (empty: none).
    pub opacity: Vec<[f32; 2]>,
}

fn parse_hex(s: &str) -> Option<[f32; 3]> {
    let h = s.strip_prefix('#')?;
    if h.len() != 6 {
        return None;
    }
    let v = u32::from_str_radix(h, 16).ok()?;
    Some(
        [
            (v >> 16) as f32,
            ((v >> 8) & 0xff) as f32,
            (v & 0xff) as f32,
        ]
        .map(|c| c / 255.0),
    )
}

impl ColorMap {
    /// Parses a colour map file.
    pub fn parse(text: &str, file: &str) -> Result<Self, SettingsError> {
        let f: ColorMapFile = parse_with_spans(text, file)?;
        let invalid = |message: String| SettingsError::Invalid {
            file: file.into(),
            pos: None,
            field: Some("colors".into()),
            message,
        };
        if !crate::settings::valid_opacity_curve(&f.opacity) && !f.opacity.is_empty() {
            return Err(SettingsError::Invalid {
                file: file.into(),
                pos: None,
                field: Some("opacity".into()),
                message:
                    "needs [value, opacity] points with increasing values and opacities in [0, 1]"
                        .into(),
            });
        }
        if f.colors.len() < 2 {
            return Err(invalid("needs at least two colours".into()));
        }
        let stops = f
            .colors
            .iter()
            .map(|c| {
                parse_hex(c).ok_or_else(|| invalid(format!("\"{c}\" is not a #rrggbb colour")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let segments = (stops.len() - 1) as f32;
        let lut = (0..LUT_SIZE)
            .map(|i| {
                let x = i as f32 / (LUT_SIZE - 1) as f32 * segments;
                let k = (x.floor() as usize).min(stops.len() - 2);
                let f = x - k as f32;
                let c: [f32; 3] =
                    std::array::from_fn(|j| stops[k][j] + f * (stops[k + 1][j] - stops[k][j]));
                [
                    super::srgb_to_linear(c[0]),
                    super::srgb_to_linear(c[1]),
                    super::srgb_to_linear(c[2]),
                    1.0,
                ]
            })
            .collect();
        Ok(Self {
            name: f.name,
            description: f.description,
            lut,
            opacity: f.opacity,
        })
    }

    /// A built-in map by name (`viridis`) or a colour map file by path.
    pub fn resolve(name_or_path: &str) -> Result<Self, SettingsError> {
        if let Some(asset) = crate::assets::find(crate::assets::TRANSFER_FUNCTIONS, name_or_path) {
            let mut map = Self::parse(asset.text, &format!("assets/{}", asset.path))?;
            if map.name.is_empty() {
                map.name = crate::assets::stem(asset.path).into();
            }
            return Ok(map);
        }
        let text = std::fs::read_to_string(name_or_path).map_err(|source| SettingsError::Io {
            file: name_or_path.into(),
            source,
        })?;
        Self::parse(&text, name_or_path)
    }

    /// Linear RGB at `t` in [0, 1], interpolating the table (same as `sample_colormap` in WGSL).
    pub fn sample(&self, t: f32) -> [f32; 3] {
        let x = t.clamp(0.0, 1.0) * (LUT_SIZE - 1) as f32;
        let i = (x.floor() as usize).min(LUT_SIZE - 2);
        let f = x - i as f32;
        std::array::from_fn(|j| self.lut[i][j] + f * (self.lut[i + 1][j] - self.lut[i][j]))
    }
}

// The opacity half of the transfer function (the colour map gives the radiance): the scene's
// curve, else the colour map file's, else the default, interpolated linearly.

/// Opacity at `q` in [0, 1] on the curve `pts` (sorted by value; constant beyond the ends).
pub fn opacity_at(pts: &[[f32; 2]], q: f32) -> f32 {
    let Some(first) = pts.first() else {
        return 1.0;
    };
    if q <= first[0] {
        return first[1];
    }
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if q <= b[0] {
            let f = if b[0] > a[0] {
                (q - a[0]) / (b[0] - a[0])
            } else {
                1.0
            };
            return a[1] + f * (b[1] - a[1]);
        }
    }
    pts[pts.len() - 1][1]
}

// Defined here rather than in `settings`, which knows nothing of colour maps (an inherent impl
// may sit anywhere in the crate, so callers keep writing `volume.opacity_curve(&map)`).
impl VolumeSettings {
    /// The opacity curve in effect with colour map `map` (see `opacity`).
    pub fn opacity_curve<'a>(&'a self, map: &'a ColorMap) -> &'a [[f32; 2]] {
        if !self.opacity.is_empty() {
            &self.opacity
        } else if !map.opacity.is_empty() {
            &map.opacity
        } else {
            &DEFAULT_OPACITY
        }
    }
}
