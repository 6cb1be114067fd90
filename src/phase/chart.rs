//! Charts of the texel atlas on rigid surfaces (dissertation Sec. 4.2.3): every rigid shape's
//! surface is a set of charts, each a rectangle of `nu × nv` texels over the parameter square
//! (u, v) ∈ [0, 1]² mapped analytically onto the surface. sphlux's rigid bodies are analytic
//! shapes (boxes, containers, spheres, cups), so a chart gives exact positions, normals and
//! texel areas — no meshes, no UV unwrapping. The GPU twin is `shaders/common/phase_chart.wgsl`
//! (`GpuChart` is kept in sync with its `Chart`).
//!
//! Texel (i, j) of a chart covers u ∈ [i/nu, (i+1)/nu], v ∈ [j/nv, (j+1)/nv]; its index in the
//! atlas is `offset + j·nu + i`. The normal points away from the solid, into the fluid and air.

use bytemuck::{Pod, Zeroable};
use glam::DVec3;

/// The analytic map of a chart from (u, v) ∈ [0, 1]² onto the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChartShape {
    /// A parallelogram: x = origin + u·axis_u + v·axis_v (box and container faces).
    Plane {
        origin: DVec3,
        axis_u: DVec3,
        axis_v: DVec3,
    },
    /// One face of a cube-sphere: x = centre + R·normalize(face + (2u−1)·axis_u + (2v−1)·axis_v)
    /// (`face`, `axis_u`, `axis_v` orthonormal). Six faces cover a sphere with texels of nearly
    /// equal area (the ratio of the largest to the smallest is 1.84 at any resolution, against
    /// a lat-long map's pole singularity).
    SphereFace {
        centre: DVec3,
        radius: f64,
        face: DVec3,
        axis_u: DVec3,
        axis_v: DVec3,
    },
    /// The side of a cylinder: x = base + R·(cos 2πu·e1 + sin 2πu·e2) + v·axis, with
    /// e2 = normalize(axis) × e1 (`e1` a unit vector ⟂ axis).
    Cylinder {
        base: DVec3,
        radius: f64,
        axis: DVec3,
        e1: DVec3,
    },
    /// A flat ring between radii r0 < r1 (a disc when r0 = 0) in the plane through `centre`
    /// with unit normal `normal`: x = centre + r(u)·(cos 2πv·e1 + sin 2πv·e2),
    /// r(u) = √(r0² + u(r1² − r0²)) so that all texels have the same area; e2 = normal × e1.
    Annulus {
        centre: DVec3,
        normal: DVec3,
        e1: DVec3,
        r0: f64,
        r1: f64,
    },
}

/// One chart of the atlas: its shape, resolution, first texel and which side is out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chart {
    pub shape: ChartShape,
    pub nu: u32,
    pub nv: u32,
    /// Index of texel (0, 0) in the atlas.
    pub offset: u32,
    /// Index of the boundary (`settings.boundaries[...]`) the chart lies on.
    pub boundary: u32,
    /// +1 when the shape's natural normal (∂x/∂u × ∂x/∂v for planes, outward for spheres and
    /// cylinders, `normal` for rings) points away from the solid, −1 when it points into it.
    pub outward: f64,
}

impl Chart {
    pub fn texel_count(&self) -> u32 {
        self.nu * self.nv
    }

    /// The point at (u, v).
    pub fn point(&self, u: f64, v: f64) -> DVec3 {
        match self.shape {
            ChartShape::Plane {
                origin,
                axis_u,
                axis_v,
            } => origin + u * axis_u + v * axis_v,
            ChartShape::SphereFace {
                centre,
                radius,
                face,
                axis_u,
                axis_v,
            } => {
                centre
                    + radius
                        * (face + (2.0 * u - 1.0) * axis_u + (2.0 * v - 1.0) * axis_v).normalize()
            }
            ChartShape::Cylinder {
                base,
                radius,
                axis,
                e1,
            } => {
                let e2 = axis.normalize().cross(e1);
                let phi = std::f64::consts::TAU * u;
                base + radius * (phi.cos() * e1 + phi.sin() * e2) + v * axis
            }
            ChartShape::Annulus {
                centre,
                normal,
                e1,
                r0,
                r1,
            } => {
                let e2 = normal.cross(e1);
                let r = (r0 * r0 + u * (r1 * r1 - r0 * r0)).sqrt();
                let phi = std::f64::consts::TAU * v;
                centre + r * (phi.cos() * e1 + phi.sin() * e2)
            }
        }
    }

    /// The unit normal at (u, v), pointing away from the solid.
    pub fn normal(&self, u: f64, v: f64) -> DVec3 {
        let n = match self.shape {
            ChartShape::Plane { axis_u, axis_v, .. } => axis_u.cross(axis_v).normalize(),
            ChartShape::SphereFace { centre, .. } => (self.point(u, v) - centre).normalize(),
            ChartShape::Cylinder { axis, e1, .. } => {
                let e2 = axis.normalize().cross(e1);
                let phi = std::f64::consts::TAU * u;
                phi.cos() * e1 + phi.sin() * e2
            }
            ChartShape::Annulus { normal, .. } => normal,
        };
        self.outward * n
    }

    /// The area of the whole chart (exact).
    pub fn area(&self) -> f64 {
        self.area_of(0.0, 1.0, 0.0, 1.0)
    }

    /// The exact area of texel (i, j).
    pub fn texel_area(&self, i: u32, j: u32) -> f64 {
        let (nu, nv) = (self.nu as f64, self.nv as f64);
        self.area_of(
            i as f64 / nu,
            (i + 1) as f64 / nu,
            j as f64 / nv,
            (j + 1) as f64 / nv,
        )
    }

    /// The centre (in parameter space) of texel (i, j).
    pub fn texel_centre(&self, i: u32, j: u32) -> (f64, f64) {
        (
            (i as f64 + 0.5) / self.nu as f64,
            (j as f64 + 0.5) / self.nv as f64,
        )
    }

    /// The atlas index of the texel holding (u, v) (clamped to the chart), as `chart_texel` in
    /// WGSL.
    pub fn texel_at(&self, u: f64, v: f64) -> u32 {
        let i = ((u * self.nu as f64).floor().max(0.0) as u32).min(self.nu - 1);
        let j = ((v * self.nv as f64).floor().max(0.0) as u32).min(self.nv - 1);
        self.offset + j * self.nu + i
    }

    /// The exact area of the parameter rectangle [u0, u1] × [v0, v1].
    fn area_of(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> f64 {
        match self.shape {
            ChartShape::Plane { axis_u, axis_v, .. } => {
                axis_u.cross(axis_v).length() * (u1 - u0) * (v1 - v0)
            }
            ChartShape::SphereFace { radius, .. } => {
                // The solid angle of the gnomonic rectangle [x0, x1] × [y0, y1] on a cube face
                // at distance 1: F(x1, y1) − F(x0, y1) − F(x1, y0) + F(x0, y0) with
                // F(x, y) = atan(xy / √(1 + x² + y²)).
                let f = |x: f64, y: f64| (x * y / (1.0 + x * x + y * y).sqrt()).atan();
                let (x0, x1) = (2.0 * u0 - 1.0, 2.0 * u1 - 1.0);
                let (y0, y1) = (2.0 * v0 - 1.0, 2.0 * v1 - 1.0);
                radius * radius * (f(x1, y1) - f(x0, y1) - f(x1, y0) + f(x0, y0))
            }
            ChartShape::Cylinder { radius, axis, .. } => {
                std::f64::consts::TAU * radius * axis.length() * (u1 - u0) * (v1 - v0)
            }
            ChartShape::Annulus { r0, r1, .. } => {
                std::f64::consts::PI * (r1 * r1 - r0 * r0) * (u1 - u0) * (v1 - v0)
            }
        }
    }

    /// The GPU form.
    pub fn gpu(&self) -> GpuChart {
        let f = |v: DVec3| v.as_vec3().to_array();
        let (kind, a, b, c, d, r0, r1) = match self.shape {
            ChartShape::Plane {
                origin,
                axis_u,
                axis_v,
            } => (CHART_PLANE, origin, axis_u, axis_v, DVec3::ZERO, 0.0, 0.0),
            ChartShape::SphereFace {
                centre,
                radius,
                face,
                axis_u,
                axis_v,
            } => (CHART_SPHERE_FACE, centre, axis_u, axis_v, face, radius, 0.0),
            ChartShape::Cylinder {
                base,
                radius,
                axis,
                e1,
            } => (CHART_CYLINDER, base, e1, axis, DVec3::ZERO, radius, 0.0),
            ChartShape::Annulus {
                centre,
                normal,
                e1,
                r0,
                r1,
            } => (CHART_ANNULUS, centre, e1, normal, DVec3::ZERO, r0, r1),
        };
        GpuChart {
            a: f(a),
            kind,
            b: f(b),
            nu: self.nu,
            c: f(c),
            nv: self.nv,
            d: f(d),
            offset: self.offset,
            r0: r0 as f32,
            r1: r1 as f32,
            outward: self.outward as f32,
            boundary: self.boundary,
        }
    }
}

/// `GpuChart::kind` values (`CHART_*` in `shaders/common/phase_chart.wgsl`).
pub const CHART_PLANE: u32 = 0;
pub const CHART_SPHERE_FACE: u32 = 1;
pub const CHART_CYLINDER: u32 = 2;
pub const CHART_ANNULUS: u32 = 3;

/// Kept in sync with `Chart` in `shaders/common/phase_chart.wgsl`. The vectors by kind:
/// plane a = origin, b = axis_u, c = axis_v; sphere face a = centre, b = axis_u, c = axis_v,
/// d = face, r0 = radius; cylinder a = base, b = e1, c = axis, r0 = radius; annulus a = centre,
/// b = e1, c = normal, r0, r1 the radii.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuChart {
    pub a: [f32; 3],
    pub kind: u32,
    pub b: [f32; 3],
    pub nu: u32,
    pub c: [f32; 3],
    pub nv: u32,
    pub d: [f32; 3],
    pub offset: u32,
    pub r0: f32,
    pub r1: f32,
    pub outward: f32,
    pub boundary: u32,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn charts() -> Vec<Chart> {
        let chart = |shape, outward| Chart {
            shape,
            nu: 7,
            nv: 5,
            offset: 3,
            boundary: 0,
            outward,
        };
        let c = DVec3::new(0.1, -0.2, 0.3);
        vec![
            chart(
                ChartShape::Plane {
                    origin: c,
                    axis_u: DVec3::new(0.2, 0.0, 0.0),
                    axis_v: DVec3::new(0.0, 0.0, -0.1),
                },
                1.0,
            ),
            chart(
                ChartShape::SphereFace {
                    centre: c,
                    radius: 0.05,
                    face: DVec3::Y,
                    axis_u: DVec3::Z,
                    axis_v: DVec3::X,
                },
                1.0,
            ),
            chart(
                ChartShape::Cylinder {
                    base: c,
                    radius: 0.04,
                    axis: DVec3::new(0.0, 0.12, 0.0),
                    e1: DVec3::X,
                },
                -1.0,
            ),
            chart(
                ChartShape::Annulus {
                    centre: c,
                    normal: DVec3::Y,
                    e1: DVec3::Z,
                    r0: 0.02,
                    r1: 0.05,
                },
                1.0,
            ),
        ]
    }

    #[test]
    fn texel_areas_sum_to_the_charts_exact_area() {
        let expected = [
            0.2 * 0.1,
            4.0 * PI * 0.05f64.powi(2) / 6.0,
            2.0 * PI * 0.04 * 0.12,
            PI * (0.05f64.powi(2) - 0.02f64.powi(2)),
        ];
        for (chart, want) in charts().iter().zip(expected) {
            let sum: f64 = (0..chart.nv)
                .flat_map(|j| (0..chart.nu).map(move |i| (i, j)))
                .map(|(i, j)| chart.texel_area(i, j))
                .sum();
            assert!(
                (sum / want - 1.0).abs() < 1e-12,
                "{chart:?}: {sum} for {want}"
            );
            assert!((chart.area() / want - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn a_sphere_face_texels_area_matches_a_fine_quadrature() {
        // Independent of the closed form: sum small flat triangles of the mapped texel.
        let chart = charts()[1];
        let (i, j) = (1, 3);
        let n = 200;
        let (u0, v0) = (i as f64 / 7.0, j as f64 / 5.0);
        let (du, dv) = (1.0 / 7.0 / n as f64, 1.0 / 5.0 / n as f64);
        let mut sum = 0.0;
        for a in 0..n {
            for b in 0..n {
                let p = |x: usize, y: usize| chart.point(u0 + x as f64 * du, v0 + y as f64 * dv);
                let (p00, p10, p01, p11) = (p(a, b), p(a + 1, b), p(a, b + 1), p(a + 1, b + 1));
                sum += 0.5 * (p10 - p00).cross(p01 - p00).length()
                    + 0.5 * (p10 - p11).cross(p01 - p11).length();
            }
        }
        let exact = chart.texel_area(i, j);
        assert!((sum / exact - 1.0).abs() < 1e-4, "{sum} vs {exact}");
    }

    #[test]
    fn normals_are_unit_and_orthogonal_to_the_surface() {
        for chart in charts() {
            for (u, v) in [(0.1, 0.2), (0.5, 0.5), (0.9, 0.7)] {
                let n = chart.normal(u, v);
                assert!((n.length() - 1.0).abs() < 1e-12);
                let e = 1e-6;
                let du = chart.point(u + e, v) - chart.point(u - e, v);
                let dv = chart.point(u, v + e) - chart.point(u, v - e);
                assert!(n.dot(du).abs() < 1e-6 * du.length().max(1e-12), "{chart:?}");
                assert!(n.dot(dv).abs() < 1e-6 * dv.length().max(1e-12), "{chart:?}");
                // Orientation: `outward` times the natural normal (planes, rings) or the
                // radial direction (spheres, cylinders).
                let x = chart.point(u, v);
                let natural = match chart.shape {
                    ChartShape::Plane { .. } | ChartShape::Annulus { .. } => du.cross(dv),
                    ChartShape::SphereFace { centre, .. } => x - centre,
                    ChartShape::Cylinder { base, axis, .. } => {
                        let r = x - base;
                        r - r.dot(axis.normalize()) * axis.normalize()
                    }
                };
                let sign = n.dot(natural).signum();
                let expected = chart.outward;
                assert_eq!(sign, expected, "{chart:?}");
            }
        }
    }

    #[test]
    fn texel_lookup_inverts_texel_centres() {
        for chart in charts() {
            for j in 0..chart.nv {
                for i in 0..chart.nu {
                    let (u, v) = chart.texel_centre(i, j);
                    assert_eq!(chart.texel_at(u, v), chart.offset + j * chart.nu + i);
                }
            }
            assert_eq!(
                chart.texel_at(-0.5, 2.0),
                chart.offset + (chart.nv - 1) * chart.nu
            );
        }
    }
}
