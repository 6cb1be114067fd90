//! CPU reference of the particle impostor pass (`shaders/particles.wgsl`), for tests that
//! compare GPU frames with it on small inputs. Same math, written plainly: each impostor quad lies
//! at its centre's view depth, so it projects to an axis-aligned rectangle; a pixel is covered when
//! its centre lies inside, and its quad coordinate follows from the view ray through the centre.

use glam::{Vec3, Vec4};

use super::colormap::ColorMap;
use super::particles::{CameraUniform, ParticleParams};
use super::{linear_to_srgb, srgb_to_linear};
use crate::scene::ParticleSet;

/// The shaded colour of a sphere normal `n` with base colour `base` (linear RGB).
pub fn shade(n: Vec3, base: Vec3, params: &ParticleParams) -> Vec3 {
    let l = Vec3::new(params.light[0], params.light[1], params.light[2]);
    let ambient = params.light[3];
    let diffuse = n.dot(l).max(0.0);
    let h = (l + Vec3::Z).normalize();
    let spec = params.shading[0] * n.dot(h).max(0.0).powf(params.shading[1]);
    (base * (ambient + (1.0 - ambient) * diffuse) + Vec3::splat(spec)).clamp(Vec3::ZERO, Vec3::ONE)
}

/// The quantity of particle `i` selected by `params.quantity`.
fn quantity_value(set: &ParticleSet, i: usize, quantity: u32) -> f32 {
    match quantity {
        0 => set.concentration[i],
        1 => set.temperature[i],
        2 => set.velocity[i].length(),
        _ => set.material[i] as f32,
    }
}

/// Renders `set` into an sRGB RGBA8 image of `width`×`height` (row 0 at the top).
pub fn render_particles(
    set: &ParticleSet,
    camera: &CameraUniform,
    params: &ParticleParams,
    colormap: &ColorMap,
    background_srgb: [f32; 3],
    width: u32,
    height: u32,
) -> Vec<u8> {
    let (w, h) = (width as usize, height as usize);
    let bg = background_srgb.map(srgb_to_linear);
    let mut color = vec![Vec3::from(bg); w * h];
    let mut depth = vec![1.0f32; w * h];
    let view = camera.view();
    let proj = camera.proj();
    let r = params.radius;
    let span = (params.range_max - params.range_min).max(1e-12);
    for i in 0..set.len() {
        let c = (view * set.position[i].extend(1.0)).truncate();
        if c.z >= 0.0 {
            continue;
        }
        // Corners project to a rectangle; find its pixel bounds.
        let to_pixel = |p: Vec3| {
            let clip = proj * p.extend(1.0);
            let ndc = clip.truncate() / clip.w;
            (
                (ndc.x * 0.5 + 0.5) * w as f32,
                (0.5 - ndc.y * 0.5) * h as f32,
                clip.w,
            )
        };
        let (x0, y0, w0) = to_pixel(c + Vec3::new(-r, r, 0.0));
        let (x1, y1, _) = to_pixel(c + Vec3::new(r, -r, 0.0));
        if w0 <= 0.0 {
            continue;
        }
        let t =
            ((quantity_value(set, i, params.quantity) - params.range_min) / span).clamp(0.0, 1.0);
        let base = Vec3::from(colormap.sample(t));
        let px0 = (x0 - 0.5).ceil().max(0.0) as usize;
        let py0 = (y0 - 0.5).ceil().max(0.0) as usize;
        let px1 = ((x1 - 0.5).ceil() as isize).min(w as isize).max(0) as usize;
        let py1 = ((y1 - 0.5).ceil() as isize).min(h as isize).max(0) as usize;
        for py in py0..py1 {
            for px in px0..px1 {
                // Pixel centre in NDC → point on the quad's plane z = c.z.
                let ndc_x = (px as f32 + 0.5) / w as f32 * 2.0 - 1.0;
                let ndc_y = 1.0 - (py as f32 + 0.5) / h as f32 * 2.0;
                let x = ndc_x * -c.z / proj.x_axis.x;
                let y = ndc_y * -c.z / proj.y_axis.y;
                let uv = glam::Vec2::new((x - c.x) / r, (y - c.y) / r);
                let d2 = uv.length_squared();
                if d2 > 1.0 {
                    continue;
                }
                let n = uv.extend((1.0 - d2).sqrt());
                let clip: Vec4 = proj * (c + r * n).extend(1.0);
                let z = (clip.z / clip.w).clamp(0.0, 1.0);
                let k = py * w + px;
                if z < depth[k] {
                    depth[k] = z;
                    color[k] = shade(n, base, params);
                }
            }
        }
    }
    color
        .iter()
        .flat_map(|c| {
            let e = |v: f32| (linear_to_srgb(v) * 255.0 + 0.5) as u8;
            [e(c.x), e(c.y), e(c.z), 255]
        })
        .collect()
}
