// Stream feathers, step 2 (dissertation Sec. 6.4): the traced lines drawn as lit stream tubes
// with arrows and feather barbs. wgpu has no geometry shaders, so the vertex shader expands
// instanced primitives: one tube segment of SIDES quads per pair of consecutive points, and two
// barbs (triangles) per BARB_EVERY-th point, drawn indirectly from the lists the tracer appends.
// - Tube radius ∝ the transported concentration c of the traced flux.
// - Arrows: chevrons whose period is a fixed integration time, so that their spacing and size
//   along the tube are proportional to the transport speed.
// - Barbs point along the diffusive (advective) flux where it deviates from the traced one,
//   1 − |ĵ_t · ĵ_other| > ε; their length is proportional to that flux's magnitude
//   (BARB_LENGTH tube radii at |j| = c_ref v_d^max, times barb_scale, capped).
// - Tubes coloured by the dominant flux, red advection to blue diffusion, blended between.
// Every fragment also records its view depth in `tube_depth` (atomic max of the inverted bits:
// the nearest wins, 0 = none), where the volume ray casting stops (raycast_march.wgsl).
//!include common/feathers.wgsl

// Keep in sync with `DrawParams` in src/render/feathers.rs.
struct DrawParams {
    // World to view space, and view to clip space.
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
    // Direction towards the light in view space, and the ambient fraction.
    light: vec3<f32>,
    ambient: f32,
    // Tube colour when not coloured by flux (linear), and the specular strength.
    base_color: vec3<f32>,
    specular: f32,
    // Radius at the reference concentration (m).
    tube_radius: f32,
    concentration_ref: f32,
    // Integration time per arrow (s).
    arrow_period: f32,
    barb_scale: f32,
    epsilon: f32,
    // v_d^max (m/s): with concentration_ref the unit of barb length.
    max_diffusive_speed: f32,
    // FLUX_* of the traced flux.
    kind: u32,
    // DRAW_* flags.
    flags: u32,
    // Target size in pixels (for tube_depth).
    size: vec2<u32>,
    // Points per line slot (steps + 1), and lines.
    max_points: u32,
    seed_count: u32,
}

// From the prelude: DRAW_COLOR_BY_FLUX, SIDES (of a tube), BARB_LENGTH (at |j| = c_ref v_d^max,
// in tube radii) and MAX_RELATIVE_LENGTH (the cap relative to it); see src/feathers/barbs.rs.
// Thinnest tube, relative to tube_radius (a line of no concentration stays visible).
const MIN_RADIUS: f32 = 0.2;
const MAX_RADIUS: f32 = 2.0;
const TAU: f32 = 6.28318530718;
const ADVECTION_RED: vec3<f32> = vec3<f32>(0.9, 0.12, 0.08);
const DIFFUSION_BLUE: vec3<f32> = vec3<f32>(0.1, 0.3, 1.0);

@group(0) @binding(0) var<uniform> draw: DrawParams;
@group(0) @binding(1) var<storage, read> points: array<StreamVertex>;
@group(0) @binding(2) var<storage, read> lengths: array<u32>;
@group(0) @binding(3) var<storage, read_write> tube_depth: array<atomic<u32>>;
// Point slots of the traced segments and barb points (feathers_trace.wgsl), one per instance.
@group(0) @binding(4) var<storage, read> segments: array<u32>;
@group(0) @binding(5) var<storage, read> barb_points: array<u32>;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    // View space.
    @location(0) view_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec3<f32>,
    @location(3) color: vec3<f32>,
    // Integration time (for the arrows), and 1 on tubes, 0 on barbs.
    @location(4) time: f32,
    @location(5) arrows: f32,
}

fn nothing() -> VsOut {
    var out: VsOut;
    // All three corners at one point: no area, nothing drawn.
    out.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0);
    out.view_pos = vec3<f32>(0.0);
    out.normal = vec3<f32>(0.0, 0.0, 1.0);
    out.tangent = vec3<f32>(1.0, 0.0, 0.0);
    out.color = vec3<f32>(0.0);
    out.time = 0.0;
    out.arrows = 0.0;
    return out;
}

fn to_view(p: vec3<f32>) -> vec3<f32> {
    return (draw.view * vec4<f32>(p, 1.0)).xyz;
}

fn dir_to_view(d: vec3<f32>) -> vec3<f32> {
    return (draw.view * vec4<f32>(d, 0.0)).xyz;
}

// Unit tangent at point k of a line of n points starting at `base` (central differences).
fn tangent_at(base: u32, k: u32, n: u32) -> vec3<f32> {
    let a = points[base + select(k - 1u, k, k == 0u)].position;
    let b = points[base + min(k + 1u, n - 1u)].position;
    let d = b - a;
    if dot(d, d) > 0.0 {
        return normalize(d);
    }
    return vec3<f32>(1.0, 0.0, 0.0);
}

// Red for advection, blue for diffusion, blended by their shares of |j_a| + |j_d|.
fn flux_color(p: StreamVertex) -> vec3<f32> {
    if (draw.flags & DRAW_COLOR_BY_FLUX) == 0u {
        return draw.base_color;
    }
    let a = length(p.advective);
    let d = length(p.diffusive);
    let share = select(0.5, a / (a + d), a + d > 0.0);
    return mix(DIFFUSION_BLUE, ADVECTION_RED, share);
}

fn tube_radius(c: f32) -> f32 {
    let rel = c / max(draw.concentration_ref, 1e-12);
    return draw.tube_radius * clamp(rel, MIN_RADIUS, MAX_RADIUS);
}

@vertex
fn tube_vs(@builtin(vertex_index) vi: u32, @builtin(instance_index) ii: u32) -> VsOut {
    let m = draw.max_points;
    let slot = segments[ii];
    let s = slot / m;
    let k = slot % m;
    let n = lengths[s];
    if s >= draw.seed_count || k + 1u >= n {
        return nothing();
    }
    let quad = vi / 6u;
    let corner = vi % 6u;
    // Corners (end, around) of the quad's two triangles: (0,0) (1,0) (0,1), (0,1) (1,0) (1,1).
    let end = (50u >> corner) & 1u;
    let around = (44u >> corner) & 1u;
    let base = s * m;
    let idx = k + end;
    let p = points[base + idx];
    let centre = to_view(p.position);
    let tangent = normalize(dir_to_view(tangent_at(base, idx, n)));
    // A ring frame that faces the eye: no twist between segments, whatever the line does.
    var side = cross(tangent, -centre);
    if dot(side, side) < 1e-20 {
        side = cross(tangent, vec3<f32>(0.0, 1.0, 0.0));
    }
    side = normalize(side);
    let up = cross(side, tangent);
    let angle = f32(quad + around) / f32(SIDES) * TAU;
    let normal = cos(angle) * side + sin(angle) * up;
    let pos = centre + tube_radius(p.concentration) * normal;
    var out: VsOut;
    out.clip = draw.proj * vec4<f32>(pos, 1.0);
    out.view_pos = pos;
    out.normal = normal;
    out.tangent = tangent;
    out.color = flux_color(p);
    out.time = p.time;
    out.arrows = 1.0;
    return out;
}

@vertex
fn barb_vs(@builtin(vertex_index) vi: u32, @builtin(instance_index) ii: u32) -> VsOut {
    let m = draw.max_points;
    let slot = barb_points[ii];
    let s = slot / m;
    let k = slot % m;
    let n = lengths[s];
    if s >= draw.seed_count || k >= n {
        return nothing();
    }
    // Barb 0 along j_d (not when tracing a diffusive flux), barb 1 along j_a (not when
    // tracing the advective flux).
    let barb = vi / 3u;
    let corner = vi % 3u;
    let diffusive_traced = draw.kind == FLUX_DIFFUSIVE_MEAN || draw.kind == FLUX_DIFFUSIVE_MAX;
    if (barb == 0u && diffusive_traced) || (barb == 1u && draw.kind == FLUX_ADVECTIVE) {
        return nothing();
    }
    let base = s * m;
    let p = points[base + k];
    let other = select(p.advective, p.diffusive, barb == 0u);
    let traced = p.concentration * p.velocity;
    let lo = length(other);
    let lt = length(traced);
    if !(lo > 0.0) || !(lt > 0.0) {
        return nothing();
    }
    let o = other / lo;
    if 1.0 - abs(dot(traced / lt, o)) <= draw.epsilon {
        return nothing();
    }
    let centre = to_view(p.position);
    let tangent = normalize(dir_to_view(tangent_at(base, k, n)));
    let ov = normalize(dir_to_view(o));
    var perp = ov - dot(ov, tangent) * tangent;
    if dot(perp, perp) < 1e-12 {
        return nothing();
    }
    perp = normalize(perp);
    let r = tube_radius(p.concentration);
    // Length ∝ the flux's magnitude, in units of c_ref · v_d^max (a flux that carries the
    // reference concentration at the bound of diffusive speed), capped so that a strong
    // advective barb on a diffusive line stays a barb.
    let relative = lo / max(draw.concentration_ref * draw.max_diffusive_speed, 1e-12);
    let barb_length = max(draw.barb_scale * BARB_LENGTH * draw.tube_radius * min(relative, MAX_RELATIVE_LENGTH), r);
    let root = centre + perp * (0.8 * r);
    var pos = root + ov * barb_length;
    if corner == 0u {
        pos = root - tangent * (0.7 * r);
    } else if corner == 1u {
        pos = root + tangent * (0.7 * r);
    }
    var out: VsOut;
    out.clip = draw.proj * vec4<f32>(pos, 1.0);
    out.view_pos = pos;
    out.normal = normalize(cross(tangent, perp));
    out.tangent = tangent;
    out.color = select(ADVECTION_RED, DIFFUSION_BLUE, barb == 0u);
    if (draw.flags & DRAW_COLOR_BY_FLUX) == 0u {
        out.color = mix(draw.base_color, out.color, 0.6);
    }
    out.time = 0.0;
    out.arrows = 0.0;
    return out;
}

@fragment
fn feathers_fs(in: VsOut) -> @location(0) vec4<f32> {
    let view_dir = normalize(-in.view_pos);
    var n = normalize(in.normal);
    if dot(n, view_dir) < 0.0 {
        // Two-sided: barbs, and the inside of an open tube end.
        n = -n;
    }
    var albedo = in.color;
    if in.arrows > 0.5 {
        // Chevrons pointing downstream: the band is later at the centre line than at the rim.
        let side = cross(normalize(in.tangent), view_dir);
        let lateral = clamp(dot(normalize(in.normal), normalize(side)), -1.0, 1.0);
        let phase = fract(in.time / draw.arrow_period + 0.5 * abs(lateral));
        let band = 1.0 - smoothstep(0.28, 0.34, phase) + smoothstep(0.96, 1.0, phase);
        albedo = mix(albedo, albedo * 0.25, clamp(band, 0.0, 1.0));
    }
    let l = normalize(draw.light);
    let diffuse = max(dot(n, l), 0.0);
    let half_vector = normalize(l + view_dir);
    let spec = draw.specular * pow(max(dot(n, half_vector), 0.0), 40.0);
    let rgb = albedo * (draw.ambient + (1.0 - draw.ambient) * diffuse) + vec3<f32>(spec);
    let px = vec2<u32>(in.clip.xy);
    if px.x < draw.size.x && px.y < draw.size.y {
        // Positive floats order as their bits: the largest inverted value is the nearest.
        atomicMax(&tube_depth[px.y * draw.size.x + px.x], ~bitcast<u32>(-in.view_pos.z));
    }
    return vec4<f32>(rgb, 1.0);
}
