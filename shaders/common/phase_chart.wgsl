// Charts of the texel atlas on rigid surfaces (Sec. 4.2.3): the analytic map of a chart from
// (u, v) in [0, 1]^2 onto its surface, its outward normal and texel lookup. Twin of
// src/phase/chart.rs (which documents each shape); types and functions only.

const CHART_PLANE: u32 = 0u;
const CHART_SPHERE_FACE: u32 = 1u;
const CHART_CYLINDER: u32 = 2u;
const CHART_ANNULUS: u32 = 3u;
const CHART_TAU: f32 = 6.283185307179586;

// Kept in sync with GpuChart in src/phase/chart.rs. By kind: plane a = origin, b = axis_u,
// c = axis_v; sphere face a = centre, b = axis_u, c = axis_v, d = face, r0 = radius;
// cylinder a = base, b = e1, c = axis, r0 = radius; annulus a = centre, b = e1, c = normal,
// r0 and r1 the radii.
struct Chart {
    a: vec3<f32>,
    kind: u32,
    b: vec3<f32>,
    nu: u32,
    c: vec3<f32>,
    nv: u32,
    d: vec3<f32>,
    // Index of texel (0, 0) in the atlas.
    offset: u32,
    r0: f32,
    r1: f32,
    // +1 or -1: which side of the natural normal is away from the solid.
    outward: f32,
    boundary: u32,
}

fn chart_point(ch: Chart, uv: vec2<f32>) -> vec3<f32> {
    switch ch.kind {
        case 1u: {
            return ch.a + ch.r0 * normalize(ch.d + (2.0 * uv.x - 1.0) * ch.b + (2.0 * uv.y - 1.0) * ch.c);
        }
        case 2u: {
            let e2 = cross(normalize(ch.c), ch.b);
            let phi = CHART_TAU * uv.x;
            return ch.a + ch.r0 * (cos(phi) * ch.b + sin(phi) * e2) + uv.y * ch.c;
        }
        case 3u: {
            let e2 = cross(ch.c, ch.b);
            let r = sqrt(ch.r0 * ch.r0 + uv.x * (ch.r1 * ch.r1 - ch.r0 * ch.r0));
            let phi = CHART_TAU * uv.y;
            return ch.a + r * (cos(phi) * ch.b + sin(phi) * e2);
        }
        default: {
            return ch.a + uv.x * ch.b + uv.y * ch.c;
        }
    }
}

// Unit normal at uv, pointing away from the solid.
fn chart_normal(ch: Chart, uv: vec2<f32>) -> vec3<f32> {
    var n: vec3<f32>;
    switch ch.kind {
        case 1u: {
            n = normalize(ch.d + (2.0 * uv.x - 1.0) * ch.b + (2.0 * uv.y - 1.0) * ch.c);
        }
        case 2u: {
            let e2 = cross(normalize(ch.c), ch.b);
            let phi = CHART_TAU * uv.x;
            n = cos(phi) * ch.b + sin(phi) * e2;
        }
        case 3u: {
            n = ch.c;
        }
        default: {
            n = normalize(cross(ch.b, ch.c));
        }
    }
    return ch.outward * n;
}

// Atlas index of the texel holding uv (clamped to the chart).
fn chart_texel(ch: Chart, uv: vec2<f32>) -> u32 {
    let i = min(u32(max(floor(uv.x * f32(ch.nu)), 0.0)), ch.nu - 1u);
    let j = min(u32(max(floor(uv.y * f32(ch.nv)), 0.0)), ch.nv - 1u);
    return ch.offset + j * ch.nu + i;
}
