//! Cameras and camera paths. A path gives the camera at any time; headless rendering samples it
//! at `frame / fps`. Keyframes are interpolated with non-uniform Catmull-Rom splines (C¹, through
//! every keyframe); the orbit shorthand circles a centre.

mod controller;
mod path;

pub use controller::OrbitController;
pub use path::{CameraPath, CameraPathFile, Keyframe, Orbit, PathShapeError};

use glam::{Mat4, Vec3};

pub(crate) use path::validate_keyframes;

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub fov_deg: f32,
}

impl Camera {
    pub fn view(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye, self.target, self.up)
    }

    /// Perspective projection with wgpu's 0..1 depth range. Near and far planes follow the
    /// distance to the target so that scenes of any scale keep depth precision.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let dist = self.eye.distance(self.target).max(1e-4);
        Mat4::perspective_rh(
            self.fov_deg.to_radians(),
            aspect.max(1e-4),
            dist * 0.01,
            dist * 100.0,
        )
    }
}
