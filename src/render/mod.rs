//! Rendering: the render seam [`FrameRenderer::render`] (used by the window and by headless
//! output alike) and its passes.

pub mod air;
pub mod bounds;
pub mod colormap;
pub mod feathers;
mod frame;
pub mod particles;
pub mod raycast;
pub mod reference;
pub mod rigid;
mod target;
pub mod transfer;

pub use frame::{FrameInputs, FrameRenderer, DEPTH_FORMAT};
pub use target::{OffscreenTarget, OFFSCREEN_FORMAT};

/// sRGB-encoded component (0..1) to linear light.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear light (0..1) to an sRGB-encoded component.
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.0031308 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}
