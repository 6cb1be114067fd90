use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::Camera;

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    45.0
}

/// One camera keyframe.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    /// Time in seconds; keyframes must be in strictly increasing time order.
    pub time: f32,
    pub eye: [f32; 3],
    pub target: [f32; 3],
    /// Up vector. Default [0, 1, 0].
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    /// Vertical field of view in degrees. Default 45.
    #[serde(default = "default_fov")]
    pub fov_deg: f32,
}

/// Orbit shorthand: `turns` full circles around `center` in `duration` seconds.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Orbit {
    pub center: [f32; 3],
    pub radius: f32,
    /// Elevation above the horizontal plane in degrees. Default 20.
    #[serde(default = "default_elevation")]
    pub elevation_deg: f32,
    /// Number of full turns (negative turns clockwise). Default 1.
    #[serde(default = "default_turns")]
    pub turns: f32,
    /// Seconds for all turns. Default 4.
    #[serde(default = "default_duration")]
    pub duration: f32,
    /// Azimuth at time 0 in degrees (0 looks along -z). Default 0.
    #[serde(default)]
    pub start_deg: f32,
    /// Vertical field of view in degrees. Default 45.
    #[serde(default = "default_fov")]
    pub fov_deg: f32,
}

fn default_elevation() -> f32 {
    20.0
}
fn default_turns() -> f32 {
    1.0
}
fn default_duration() -> f32 {
    4.0
}

fn check_fov(fov: f32) -> Result<(), String> {
    if fov.is_finite() && fov > 1.0 && fov < 179.0 {
        Ok(())
    } else {
        Err("must lie in (1, 179) degrees".into())
    }
}

/// A camera path that is neither an orbit nor keyframes, or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PathShapeError {
    #[error("give either an orbit or keyframes, not both")]
    Both,
    #[error("a camera path needs an [orbit] or at least one [[keyframes]]")]
    Neither,
}

impl Orbit {
    /// Returns the offending field and why (every number is finite: checked before).
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(("radius", "must be positive".into()));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(("duration", "must be positive".into()));
        }
        if !self.elevation_deg.is_finite() || self.elevation_deg.abs() >= 89.9 {
            return Err(("elevation_deg", "must lie in (-89.9, 89.9) degrees".into()));
        }
        check_fov(self.fov_deg).map_err(|m| ("fov_deg", m))
    }

    pub fn camera_at(&self, t: f32) -> Camera {
        let az = (self.start_deg + 360.0 * self.turns * t / self.duration).to_radians();
        let el = self.elevation_deg.to_radians();
        let c = Vec3::from(self.center);
        let dir = Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos());
        Camera {
            eye: c + self.radius * dir,
            target: c,
            up: Vec3::Y,
            fov_deg: self.fov_deg,
        }
    }
}

/// Checks keyframes; returns the keyframe index, field and why. Whether every number is
/// finite is checked before, over the whole tree (`settings::check_finite`).
pub(crate) fn validate_keyframes(keys: &[Keyframe]) -> Result<(), (usize, &'static str, String)> {
    for (i, k) in keys.iter().enumerate() {
        if i > 0 && k.time <= keys[i - 1].time {
            return Err((
                i,
                "time",
                format!(
                    "keyframe times must increase strictly ({} follows {})",
                    k.time,
                    keys[i - 1].time
                ),
            ));
        }
        let eye = Vec3::from(k.eye);
        let target = Vec3::from(k.target);
        if eye.distance(target) < 1e-6 {
            return Err((i, "target", "must differ from eye".into()));
        }
        let up = Vec3::from(k.up);
        if up.length() < 1e-6 || (target - eye).normalize().cross(up.normalize()).length() < 1e-4 {
            return Err((
                i,
                "up",
                "must be non-zero and not parallel to the view direction".into(),
            ));
        }
        check_fov(k.fov_deg).map_err(|m| (i, "fov_deg", m))?;
    }
    Ok(())
}

/// Contents of a camera path file: `[orbit]` or `[[keyframes]]`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct CameraPathFile {
    pub orbit: Option<Orbit>,
    pub keyframes: Vec<Keyframe>,
}

/// A camera as a function of time.
#[derive(Clone, Debug, PartialEq)]
pub enum CameraPath {
    Orbit(Orbit),
    /// At least one keyframe, in increasing time order.
    Keyframes(Vec<Keyframe>),
}

impl CameraPath {
    /// Exactly one of an orbit or a non-empty keyframe list.
    pub fn from_parts(
        orbit: Option<Orbit>,
        keyframes: Vec<Keyframe>,
    ) -> Result<Self, PathShapeError> {
        match (orbit, keyframes.is_empty()) {
            (Some(_), false) => Err(PathShapeError::Both),
            (Some(o), true) => Ok(CameraPath::Orbit(o)),
            (None, false) => Ok(CameraPath::Keyframes(keyframes)),
            (None, true) => Err(PathShapeError::Neither),
        }
    }

    /// A slow orbit that frames the box `min`..`max`.
    pub fn default_for_bounds(min: Vec3, max: Vec3) -> Self {
        let center = 0.5 * (min + max);
        let half = (0.5 * (max - min)).length().max(1e-3);
        let fov: f32 = 40.0;
        CameraPath::Orbit(Orbit {
            center: center.into(),
            radius: 1.15 * half / (0.5 * fov.to_radians()).tan(),
            elevation_deg: 25.0,
            turns: 0.25,
            duration: 4.0,
            start_deg: 30.0,
            fov_deg: fov,
        })
    }

    /// Length of the path in seconds (time of the last keyframe, or the orbit's duration).
    pub fn duration(&self) -> f32 {
        match self {
            CameraPath::Orbit(o) => o.duration,
            CameraPath::Keyframes(k) => k.last().map_or(0.0, |k| k.time),
        }
    }

    /// The camera at time `t` seconds. Keyframe paths hold their ends outside their time span.
    pub fn camera_at(&self, t: f32) -> Camera {
        match self {
            CameraPath::Orbit(o) => o.camera_at(t),
            CameraPath::Keyframes(keys) => {
                let eye = catmull_rom(keys, t, |k| Vec3::from(k.eye));
                let target = catmull_rom(keys, t, |k| Vec3::from(k.target));
                let up = catmull_rom(keys, t, |k| Vec3::from(k.up).normalize());
                let fov = catmull_rom(keys, t, |k| Vec3::splat(k.fov_deg)).x;
                Camera {
                    eye,
                    target,
                    up: up.try_normalize().unwrap_or(Vec3::Y),
                    fov_deg: fov.clamp(1.0, 179.0),
                }
            }
        }
    }
}

/// Non-uniform Catmull-Rom (cubic Hermite with tangents from the neighbouring keyframes,
/// one-sided at the ends): passes through every keyframe with a continuous first derivative.
fn catmull_rom(keys: &[Keyframe], t: f32, value: impl Fn(&Keyframe) -> Vec3) -> Vec3 {
    let n = keys.len();
    if n == 1 || t <= keys[0].time {
        return value(&keys[0]);
    }
    if t >= keys[n - 1].time {
        return value(&keys[n - 1]);
    }
    let k = keys.partition_point(|key| key.time <= t) - 1;
    let tangent = |i: usize| -> Vec3 {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        (value(&keys[b]) - value(&keys[a])) / (keys[b].time - keys[a].time)
    };
    let (t0, t1) = (keys[k].time, keys[k + 1].time);
    let dt = t1 - t0;
    let s = (t - t0) / dt;
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    h00 * value(&keys[k])
        + h10 * dt * tangent(k)
        + h01 * value(&keys[k + 1])
        + h11 * dt * tangent(k + 1)
}
