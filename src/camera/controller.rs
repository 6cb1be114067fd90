use glam::Vec3;

use super::Camera;

/// Mouse orbit camera for the window: drag to rotate, wheel to zoom.
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitController {
    pub target: Vec3,
    pub distance: f32,
    /// Azimuth in radians.
    pub yaw: f32,
    /// Elevation in radians.
    pub pitch: f32,
    pub fov_deg: f32,
}

impl OrbitController {
    /// Starts where `camera` is, looking at its target.
    pub fn from_camera(camera: &Camera) -> Self {
        let d = camera.eye - camera.target;
        let distance = d.length().max(1e-3);
        Self {
            target: camera.target,
            distance,
            yaw: d.x.atan2(d.z),
            pitch: (d.y / distance).clamp(-1.0, 1.0).asin(),
            fov_deg: camera.fov_deg,
        }
    }

    /// Rotates by a mouse drag of `dx`, `dy` pixels.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        const RAD_PER_PIXEL: f32 = 0.008;
        self.yaw -= dx * RAD_PER_PIXEL;
        self.pitch = (self.pitch + dy * RAD_PER_PIXEL).clamp(-1.55, 1.55);
    }

    /// Moves the target (and the eye with it) by a drag of `dx`, `dy` pixels in a view
    /// `height` pixels high, so the point under the cursor follows it.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let cam = self.camera();
        let forward = (cam.target - cam.eye).normalize_or(Vec3::NEG_Z);
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let up = right.cross(forward);
        let per_pixel =
            2.0 * self.distance * (0.5 * self.fov_deg.to_radians()).tan() / height.max(1.0);
        self.target += per_pixel * (-dx * right + dy * up);
    }

    /// Zooms by `lines` wheel steps (positive: closer).
    pub fn zoom(&mut self, lines: f32) {
        self.distance = (self.distance * 0.9f32.powf(lines)).clamp(1e-3, 1e4);
    }

    pub fn camera(&self) -> Camera {
        let dir = Vec3::new(
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
            self.pitch.cos() * self.yaw.cos(),
        );
        Camera {
            eye: self.target + self.distance * dir,
            target: self.target,
            up: Vec3::Y,
            fov_deg: self.fov_deg,
        }
    }
}
