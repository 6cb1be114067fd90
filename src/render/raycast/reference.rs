//! Brute-force CPU volume and iso-surface ray caster: every sample of every ray sums over every
//! particle (no grid), in f64. The reference the GPU's full-rate image is tested against; it
//! mirrors the sample positions, the surface crossing and the compositing of
//! shaders/raycast_march.wgsl.

use glam::{DMat4, DVec3, Mat4, Vec4};

use super::gpu_types::{FrameInfo, RaycastParams};
use crate::render::transfer::transfer_at;

/// The frame's depth range and resolution as shaders/raycast_frame.wgsl finds them (f32).
pub fn frame_info(params: &RaycastParams, samples_per_cell: u32, particles: &[Vec4]) -> FrameInfo {
    let view = Mat4::from_cols_array_2d(&params.view);
    let h = if params.grid_h > 0.0 {
        params.grid_h
    } else {
        params.h
    };
    let (mut near, mut far) = (f32::MAX, 0.0f32);
    for p in particles {
        let depth = -(view * p.truncate().extend(1.0)).z;
        if depth + h > params.near_clip {
            near = near.min((depth - h).max(params.near_clip));
            far = far.max(depth + h);
        }
    }
    let mut f = FrameInfo {
        near,
        far,
        ..Default::default()
    };
    if far > near && near > 0.0 {
        f.log_ratio = (far / near).ln();
        let wanted = (f.log_ratio / (params.log_step * samples_per_cell as f32)).ceil() as u32;
        f.depth_cells = wanted.clamp(1, params.max_depth_cells);
    }
    f.samples = f.depth_cells * samples_per_cell;
    f.cell_count = params.bundles[0] * params.bundles[1] * f.depth_cells;
    f.scan_blocks = (f.cell_count + 1).div_ceil(crate::sim::gpu_types::SCAN_BLOCK);
    f
}

/// Renders (I.rgb, T) per pixel, row-major from the top. `particles`: world position and mass
/// weight; `quantity`: the raw value per particle (mapped through params.range_*).
pub fn render(
    params: &RaycastParams,
    samples_per_cell: u32,
    transfer: &[[f32; 4]],
    particles: &[Vec4],
    quantity: &[f32],
) -> (FrameInfo, Vec<[f32; 4]>) {
    let f = frame_info(params, samples_per_cell, particles);
    let view = Mat4::from_cols_array_2d(&params.view).as_dmat4();
    let h2 = (params.h as f64).powi(2);
    let hs2 = (params.surface_h as f64).powi(2);
    let volume_on = params.flags & super::gpu_types::RC_VOLUME != 0;
    let surface_on = params.flags & super::gpu_types::RC_SURFACE != 0;
    let iso = params.surface_iso as f64;
    let local: Vec<(DVec3, f64, f64)> = particles
        .iter()
        .zip(quantity)
        .map(|(p, &raw)| {
            let v = view_point(&view, p);
            let q = ((raw - params.range_min) * params.range_scale).clamp(0.0, 1.0) as f64;
            (v, q, p.w as f64)
        })
        .collect();
    let (w, ht) = (params.size[0] as usize, params.size[1] as usize);
    let mut image = vec![[0.0f32, 0.0, 0.0, 1.0]; w * ht];
    if f.depth_cells == 0 {
        return (f, image);
    }
    let (near, log_ratio, n) = (f.near as f64, f.log_ratio as f64, f.samples as f64);
    let depth_at = |i: u32| near * (log_ratio * i as f64 / n).exp();
    for py in 0..ht {
        for px in 0..w {
            let ndc_x = (px as f64 + 0.5) / w as f64 * 2.0 - 1.0;
            let ndc_y = (py as f64 + 0.5) / ht as f64 * 2.0 - 1.0;
            let dir = DVec3::new(
                ndc_x * params.tan_half[0] as f64,
                -ndc_y * params.tan_half[1] as f64,
                -1.0,
            );
            let (mut radiance, mut transparency) = (DVec3::ZERO, 1.0f64);
            // Every particle whose support the ray meets (a sphere test per particle, so the
            // reference stays exhaustive while skipping the rest).
            let ray = DVec3::new(dir.x, dir.y, 1.0);
            let met = |r2: f64| -> Vec<&(DVec3, f64, f64)> {
                local
                    .iter()
                    .filter(|(p, _, _)| {
                        let along = ray.dot(*p) / ray.length_squared();
                        (ray * along - *p).length_squared() < r2
                    })
                    .collect()
            };
            let hit = if volume_on { met(h2) } else { Vec::new() };
            let hit_surface = if surface_on { met(hs2) } else { Vec::new() };
            let mut searching = surface_on;
            let (mut prev_phi, mut prev_depth) = (0.0f64, depth_at(0));
            for i in 0..f.samples {
                let s = depth_at(i);
                let x = DVec3::new(dir.x * s, dir.y * s, s);
                if searching {
                    let phi: f64 = hit_surface
                        .iter()
                        .map(|(p, _, vol)| {
                            let k = 1.0 - (x - *p).length_squared() / hs2;
                            if k > 0.0 {
                                vol * k * k * k
                            } else {
                                0.0
                            }
                        })
                        .sum();
                    if phi >= iso {
                        // Linear interpolation between the samples, the normal −∇φ there.
                        let t = ((iso - prev_phi) / (phi - prev_phi).max(1e-20)).clamp(0.0, 1.0);
                        let d = prev_depth + t * (s - prev_depth);
                        let xh = DVec3::new(dir.x * d, dir.y * d, d);
                        let mut grad = DVec3::ZERO;
                        for (p, _, vol) in hit_surface.iter().copied() {
                            let k = 1.0 - (xh - *p).length_squared() / hs2;
                            if k > 0.0 {
                                grad += vol * k * k * (xh - *p);
                            }
                        }
                        let view_dir = -ray.normalize();
                        let n = if grad.length_squared() > 0.0 {
                            grad.normalize()
                        } else {
                            view_dir
                        };
                        let a = params.surface_opacity as f64;
                        radiance += transparency * a * shade(params, n, view_dir);
                        transparency *= 1.0 - a;
                        searching = false;
                    } else {
                        prev_phi = phi;
                        prev_depth = s;
                    }
                }
                if !volume_on {
                    if !searching {
                        break;
                    }
                    continue;
                }
                let (mut qv, mut vw) = (0.0, 0.0);
                for (p, q, vol) in hit.iter().copied() {
                    let r2 = (x - *p).length_squared();
                    let k = 1.0 - r2 / h2;
                    if k > 0.0 {
                        let wk = vol * k * k * k;
                        qv += wk * q;
                        vw += wk;
                    }
                }
                if vw > super::MIN_COVERAGE {
                    let (rgb, kappa) = transfer_at(transfer, params.absorption as f64, qv / vw);
                    let ds = (depth_at(i + 1) - s) * dir.length();
                    let alpha = 1.0 - (-kappa * ds).exp();
                    radiance += transparency * DVec3::from(rgb) * alpha;
                    transparency *= 1.0 - alpha;
                }
            }
            image[py * w + px] = [
                radiance.x as f32,
                radiance.y as f32,
                radiance.z as f32,
                transparency as f32,
            ];
        }
    }
    (f, image)
}

/// Blinn-Phong of the surface as `shade` in shaders/raycast_march.wgsl.
fn shade(params: &RaycastParams, n: DVec3, view: DVec3) -> DVec3 {
    let l = DVec3::from(params.light.map(|c| c as f64)).normalize();
    let ambient = params.ambient as f64;
    let diffuse = n.dot(l).max(0.0);
    let half = (l + view).normalize();
    let spec = params.specular as f64 * n.dot(half).max(0.0).powf(40.0);
    DVec3::from(params.surface_color.map(|c| c as f64)) * (ambient + (1.0 - ambient) * diffuse)
        + DVec3::splat(spec)
}

/// View-space (x, y, depth) of a world position.
fn view_point(view: &DMat4, p: &Vec4) -> DVec3 {
    let v = *view * p.truncate().as_dvec3().extend(1.0);
    DVec3::new(v.x, v.y, -v.z)
}
