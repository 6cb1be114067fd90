//! `camera`: the camera path of a scene.

use serde::{Deserialize, Serialize};

use super::Invalid;

/// The camera path: a file (`file = "camera_paths/flyby.toml"`, relative to the scene file or
/// a built-in path), or inline `[camera.orbit]` or `[[camera.keyframes]]`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSettings {
    /// Camera path file; overrides `orbit` and `keyframes`. Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Orbit shorthand. Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orbit: Option<crate::camera::Orbit>,
    /// Keyframes. Default: none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub keyframes: Vec<crate::camera::Keyframe>,
}

impl CameraSettings {
    /// Checks the inline orbit and keyframes at `path` (`camera`); a camera path file is
    /// checked when it is loaded.
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if let Some(orbit) = &self.orbit {
            orbit.validate().map_err(|(f, m)| Invalid {
                path: format!("{path}.orbit.{f}"),
                message: m,
            })?;
        }
        crate::camera::validate_keyframes(&self.keyframes).map_err(|(i, f, m)| Invalid {
            path: format!("{path}.keyframes.{i}.{f}"),
            message: m,
        })
    }
}
