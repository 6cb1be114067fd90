// The air grid's quantities (ch. 4) seen: emission–absorption ray marching through the grid
// box in one full-screen pass after the opaque parts of the frame, each ray ending at the
// depth buffer, composited over the colour as out = C + T · dst (blend One, SrcAlpha).
// CPU twin: src/render/air.rs (render_reference).
//!include common/air_sample.wgsl

// Kept in sync with AirRenderParams in src/render/air.rs.
struct AirRenderParams {
    // (proj · view)⁻¹: NDC (x, y, depth) to world.
    inv_view_proj: mat4x4<f32>,
    size: vec2<u32>,
    // AirQuantity::index: 1 temperature, 2 vapour, 3 relative humidity, 4 speed.
    quantity: u32,
    max_steps: u32,
    range_min: f32,
    range_max: f32,
    // κ where the opacity curve is 1 [1/m].
    absorption: f32,
    // March step [m].
    step: f32,
}

@group(0) @binding(0) var<uniform> render: AirRenderParams;
@group(0) @binding(1) var<uniform> air_grid: AirGrid;
@group(0) @binding(2) var<storage, read> air_temperature: array<f32>;
@group(0) @binding(3) var<storage, read> air_vapour: array<f32>;
@group(0) @binding(4) var<storage, read> air_kind: array<u32>;
@group(0) @binding(5) var<storage, read> air_velocity_x: array<f32>;
@group(0) @binding(6) var<storage, read> air_velocity_y: array<f32>;
@group(0) @binding(7) var<storage, read> air_velocity_z: array<f32>;
// The transfer function: AIR_RS_TF entries of (linear rgb, opacity) over [range_min, range_max].
@group(0) @binding(8) var<storage, read> transfer: array<vec4<f32>>;
@group(0) @binding(9) var depth: texture_depth_2d;

// Entries of the transfer table (render::transfer::TF_SIZE).
const AIR_RS_TF: u32 = 256u;
// Transmittance below which a ray stops (opacity 0.99).
const AIR_RS_MIN_T: f32 = 0.01;

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the viewport.
    let uv = vec2<f32>(f32((vi << 1u) & 2u), f32(vi & 2u));
    return vec4<f32>(uv * 2.0 - vec2<f32>(1.0), 0.0, 1.0);
}

fn unproject(ndc: vec2<f32>, z: f32) -> vec3<f32> {
    let v = render.inv_view_proj * vec4<f32>(ndc, z, 1.0);
    return v.xyz / v.w;
}

// The transfer function at q in [0, 1], linear between entries (transfer_at in
// src/render/transfer.rs).
fn transfer_at(q: f32) -> vec4<f32> {
    let x = clamp(q, 0.0, 1.0) * f32(AIR_RS_TF - 1u);
    let i = min(u32(floor(x)), AIR_RS_TF - 2u);
    let f = x - f32(i);
    return mix(transfer[i], transfer[i + 1u], f);
}

// The shown quantity at p and the air coverage there.
fn quantity_at(p: vec3<f32>) -> vec2<f32> {
    let s = air_sample_cells(p);
    switch render.quantity {
        case 1u: {
            return vec2<f32>(s.x, s.z);
        }
        case 2u: {
            return vec2<f32>(s.y, s.z);
        }
        case 3u: {
            return vec2<f32>(air_relative_humidity(s.y, s.x), s.z);
        }
        default: {
            return vec2<f32>(length(air_velocity_at(p)), s.z);
        }
    }
}

// A direction component never exactly 0, so that the slab test divides safely.
fn nonzero(d: vec3<f32>) -> vec3<f32> {
    let tiny = vec3<f32>(1e-20);
    return select(d, select(-tiny, tiny, d >= vec3<f32>(0.0)), abs(d) < tiny);
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let px = vec2<u32>(frag.xy);
    let size = vec2<f32>(render.size);
    let ndc = vec2<f32>(frag.x / size.x * 2.0 - 1.0, 1.0 - frag.y / size.y * 2.0);
    let o = unproject(ndc, 0.0);
    let dir = normalize(unproject(ndc, 0.5) - o);
    // The opaque parts (feathers, impostors, outlines) end the ray.
    let d = textureLoad(depth, vec2<i32>(px), 0);
    var t_depth = 3.0e38;
    if d < 1.0 {
        t_depth = dot(unproject(ndc, d) - o, dir);
    }
    let lo = air_grid.origin;
    let hi = air_grid.origin + vec3<f32>(air_grid.dims) * air_grid.dx;
    let inv = vec3<f32>(1.0) / nonzero(dir);
    let ta = (lo - o) * inv;
    let tb = (hi - o) * inv;
    let tn = min(ta, tb);
    let tf = max(ta, tb);
    let t0 = max(max(max(tn.x, tn.y), tn.z), 0.0);
    let t1 = min(min(min(tf.x, tf.y), tf.z), t_depth);
    if !(t1 > t0) {
        discard;
    }
    // Equal steps of at most `step` that span [t0, t1] exactly, midpoint samples.
    let n = min(max(u32(ceil((t1 - t0) / render.step)), 1u), render.max_steps);
    let ds = (t1 - t0) / f32(n);
    let span = max(render.range_max - render.range_min, 1e-30);
    var c = vec3<f32>(0.0);
    var t = 1.0;
    for (var i = 0u; i < n; i++) {
        let p = o + (t0 + (f32(i) + 0.5) * ds) * dir;
        let v = quantity_at(p);
        let tf_v = transfer_at((v.x - render.range_min) / span);
        let kappa = tf_v.w * render.absorption * v.y;
        let a = 1.0 - exp(-kappa * ds);
        c += t * a * tf_v.xyz;
        t *= 1.0 - a;
        if t < AIR_RS_MIN_T {
            break;
        }
    }
    return vec4<f32>(c, t);
}
