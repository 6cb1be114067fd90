//! The per-frame parameters of the ray-casting passes, derived on the CPU from the camera and
//! the settings: a pure function ([`raycast_params`]), so that what each setting changes can be
//! tested without a GPU.

use super::gpu_types::{self, RaycastParams};
use crate::camera::Camera;
use crate::gpu::live::MAX_GROUPS_PER_DIMENSION;
use crate::render::srgb_to_linear;
use crate::settings::{RenderSettings, VolumeDiagnostic};
use crate::sim::gpu_types::SCAN_BLOCK;

/// Σ (1 − r²/h_s²)³ over a full neighbourhood of unit-volume particles at spacing s, for
/// h_s / s = `ratio`: the integral (32π/105) (h_s / s)³, which the iso value is relative to.
pub fn surface_full_sum(ratio: f32) -> f32 {
    32.0 * std::f32::consts::PI / 105.0 * ratio.powi(3)
}

/// Rendering support radius for particles of spacing `s`: the solver's h = 2 s.
pub fn support_radius(spacing: f32) -> f32 {
    2.0 * spacing
}

/// Most depth cells M_z per bundle column that the grid's scans handle for `bundles` ray
/// bundles: the cells (plus the total) must fit in one dispatch row of scan blocks.
pub fn depth_cell_cap(bundles: [u32; 2]) -> u32 {
    (MAX_GROUPS_PER_DIMENSION * SCAN_BLOCK / (bundles[0] * bundles[1]).max(1)).max(1)
}

/// Everything the passes need to know about one frame: the view, the perspective grid's
/// resolution (Eq. 5.6–5.8: bundles M_x × M_y, at most `max_depth_cells` M_z, the log depth
/// step from the sampling rate), the quantity's mapping onto the transfer function (`range`),
/// the error analysis (E_I, E_relax, the RC_* flags of Sec. 5.3–5.4), the iso-surface and its
/// shading, and the room of the pair list (`pair_capacity`).
pub fn raycast_params(
    camera: &Camera,
    size: (u32, u32),
    settings: &RenderSettings,
    h: f32,
    range: [f32; 2],
    pair_capacity: u32,
) -> RaycastParams {
    let v = &settings.volume;
    let (w, ht) = (size.0.max(1), size.1.max(1));
    let tan_y = (camera.fov_deg.to_radians() * 0.5).tan();
    let tan_x = tan_y * w as f32 / ht as f32;
    let bundles = [w.div_ceil(v.bundle), ht.div_ceil(v.bundle)];
    let pixel_angle = 2.0 * tan_y / ht as f32;
    let span = range[1] - range[0];
    let mode = settings.mode;
    let sf = &settings.surface;
    let surface_h = h * sf.support_scale;
    let grid_h = match (mode.shows_volume(), mode.shows_surface()) {
        (true, true) => h.max(surface_h),
        (false, true) => surface_h,
        _ => h,
    };
    let l = glam::Vec3::from(settings.light_direction).normalize_or(glam::Vec3::Z);
    let flag = |on: bool, bit: u32| (on as u32) * bit;
    RaycastParams {
        view: camera.view().to_cols_array_2d(),
        size: [w, ht],
        bundles,
        tan_half: [tan_x, tan_y],
        h,
        inv_h2: 1.0 / (h * h),
        grid_h,
        max_depth_cells: v.max_depth_cells.min(depth_cell_cap(bundles)),
        pair_capacity,
        near_clip: camera.eye.distance(camera.target).max(1e-4) * 0.01,
        log_step: (pixel_angle / v.sampling_rate).ln_1p(),
        quantity: settings.color_by.index(),
        range_min: range[0],
        range_scale: if span > 0.0 { 1.0 / span } else { 0.0 },
        absorption: v.absorption,
        // The surface alone has nothing to adapt.
        error_tolerance: if mode.shows_volume() {
            v.error_tolerance
        } else {
            0.0
        },
        relax: v.relax,
        flags: flag(v.super_pixels, gpu_types::RC_SUPER_PIXELS)
            | flag(v.greedy, gpu_types::RC_GREEDY)
            | flag(v.surface_detection, gpu_types::RC_SURFACE_DETECTION)
            | flag(v.merge_cells, gpu_types::RC_MERGE_CELLS)
            | flag(v.adapt_surface_cells, gpu_types::RC_ADAPT_SURFACE)
            | flag(
                v.diagnostic == VolumeDiagnostic::Cells,
                gpu_types::RC_DIAGNOSTIC_CELLS,
            )
            | flag(
                v.diagnostic == VolumeDiagnostic::Error,
                gpu_types::RC_DIAGNOSTIC_ERROR,
            )
            | flag(mode.shows_volume(), gpu_types::RC_VOLUME)
            | flag(mode.shows_surface(), gpu_types::RC_SURFACE),
        background: settings.background.map(srgb_to_linear),
        surface_color: sf.color.map(srgb_to_linear),
        surface_h,
        surface_inv_h2: 1.0 / (surface_h * surface_h),
        surface_iso: sf.iso * surface_full_sum(surface_h / (0.5 * h)),
        surface_opacity: if mode.shows_volume() { sf.opacity } else { 1.0 },
        // View space has z towards the viewer; depth points away.
        light: [l.x, l.y, -l.z],
        ambient: settings.ambient,
        specular: settings.specular,
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::RenderMode;
    use glam::Vec3;

    fn camera() -> Camera {
        Camera {
            eye: Vec3::new(0.0, 0.0, 2.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_deg: 60.0,
        }
    }

    fn params(settings: &RenderSettings) -> RaycastParams {
        raycast_params(&camera(), (100, 50), settings, 0.1, [2.0, 6.0], 1000)
    }

    #[test]
    fn the_grid_follows_the_image_and_the_bundle_size() {
        let mut s = RenderSettings::default();
        s.volume.bundle = 8;
        let p = params(&s);
        assert_eq!(p.size, [100, 50]);
        // ⌈100 / 8⌉ × ⌈50 / 8⌉ bundles.
        assert_eq!(p.bundles, [13, 7]);
        let tan_y = (std::hint::black_box(camera().fov_deg).to_radians() * 0.5).tan();
        assert_eq!(p.tan_half, [tan_y * 100.0 / 50.0, tan_y]);
        assert_eq!(p.pair_capacity, 1000);
        // The camera is 2 m from its target.
        assert_eq!(p.near_clip, 0.02);
        // ln(1 + pixel angle / sampling rate).
        let pixel = 2.0 * tan_y / 50.0;
        assert_eq!(p.log_step, (pixel / s.volume.sampling_rate).ln_1p());
        // A zero-sized target counts as one pixel.
        let z = raycast_params(&camera(), (0, 0), &s, 0.1, [0.0, 1.0], 1);
        assert_eq!((z.size, z.bundles), ([1, 1], [1, 1]));
    }

    #[test]
    fn the_depth_resolution_is_capped_by_the_scans() {
        let mut s = RenderSettings::default();
        s.volume.max_depth_cells = 7;
        assert_eq!(params(&s).max_depth_cells, 7);
        s.volume.max_depth_cells = u32::MAX;
        let p = params(&s);
        assert_eq!(p.max_depth_cells, depth_cell_cap(p.bundles));
        // The cells of the largest grid fit in one row of scan blocks.
        let cells = p.bundles[0] * p.bundles[1] * p.max_depth_cells;
        assert!(cells.div_ceil(SCAN_BLOCK) <= MAX_GROUPS_PER_DIMENSION);
        assert!(
            (cells + p.bundles[0] * p.bundles[1]).div_ceil(SCAN_BLOCK) > MAX_GROUPS_PER_DIMENSION
        );
    }

    #[test]
    fn the_range_maps_onto_the_transfer_function() {
        let p = params(&RenderSettings::default());
        assert_eq!((p.range_min, p.range_scale), (2.0, 0.25));
        // An empty range maps everything to its start.
        let e = raycast_params(
            &camera(),
            (8, 8),
            &RenderSettings::default(),
            0.1,
            [3.0, 3.0],
            1,
        );
        assert_eq!(e.range_scale, 0.0);
    }

    #[test]
    fn the_mode_decides_flags_radii_and_adaptivity() {
        let mut s = RenderSettings::default();
        s.surface.support_scale = 1.5;
        s.volume.error_tolerance = 0.02;
        s.mode = RenderMode::Volume;
        let p = params(&s);
        assert_eq!(
            p.flags & (gpu_types::RC_VOLUME | gpu_types::RC_SURFACE),
            gpu_types::RC_VOLUME
        );
        assert_eq!((p.grid_h, p.error_tolerance), (0.1, 0.02));
        s.mode = RenderMode::Surface;
        let p = params(&s);
        assert_eq!(
            p.flags & (gpu_types::RC_VOLUME | gpu_types::RC_SURFACE),
            gpu_types::RC_SURFACE
        );
        // The surface alone: its own radius, nothing to adapt, opaque.
        assert_eq!(
            (p.grid_h, p.error_tolerance, p.surface_opacity),
            (0.15, 0.0, 1.0)
        );
        s.mode = RenderMode::VolumeSurface;
        let p = params(&s);
        assert_eq!(p.grid_h, 0.15);
        assert_eq!(p.surface_opacity, s.surface.opacity);
        assert_eq!(p.surface_h, 0.15);
        assert_eq!(p.surface_inv_h2, 1.0 / (0.15 * 0.15));
        assert_eq!(p.surface_iso, s.surface.iso * surface_full_sum(3.0));
    }

    #[test]
    fn each_switch_sets_its_own_flag() {
        let base = RenderSettings::default();
        let flags = |f: &dyn Fn(&mut RenderSettings)| {
            let mut s = base.clone();
            f(&mut s);
            params(&s).flags ^ params(&base).flags
        };
        assert_eq!(
            flags(&|s| s.volume.super_pixels = !s.volume.super_pixels),
            gpu_types::RC_SUPER_PIXELS
        );
        assert_eq!(
            flags(&|s| s.volume.greedy = !s.volume.greedy),
            gpu_types::RC_GREEDY
        );
        assert_eq!(
            flags(&|s| s.volume.surface_detection = !s.volume.surface_detection),
            gpu_types::RC_SURFACE_DETECTION
        );
        assert_eq!(
            flags(&|s| s.volume.merge_cells = !s.volume.merge_cells),
            gpu_types::RC_MERGE_CELLS
        );
        assert_eq!(
            flags(&|s| s.volume.adapt_surface_cells = !s.volume.adapt_surface_cells),
            gpu_types::RC_ADAPT_SURFACE
        );
        assert_eq!(
            flags(&|s| s.volume.diagnostic = VolumeDiagnostic::Cells),
            gpu_types::RC_DIAGNOSTIC_CELLS
        );
        assert_eq!(
            flags(&|s| s.volume.diagnostic = VolumeDiagnostic::Error),
            gpu_types::RC_DIAGNOSTIC_ERROR
        );
        // The clip flag is the renderer's (stream feathers), never the settings'.
        assert_eq!(params(&base).flags & gpu_types::RC_CLIP, 0);
    }

    #[test]
    fn light_and_colours_are_in_the_passes_coordinates() {
        let mut s = RenderSettings {
            light_direction: [0.0, 0.0, 2.0],
            background: [1.0, 0.0, 0.5],
            ..Default::default()
        };
        let p = params(&s);
        // Depth points away from the viewer.
        assert_eq!(p.light, [0.0, 0.0, -1.0]);
        assert_eq!(p.background, [1.0, 0.0, srgb_to_linear(0.5)]);
        s.light_direction = [0.0; 3];
        assert_eq!(params(&s).light, [0.0, 0.0, -1.0]);
    }
}
