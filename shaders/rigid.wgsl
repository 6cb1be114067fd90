// Rigid surfaces drawn as lit, wettable surfaces (Sec. 4.2.3, Fig. 4.6; src/render/rigid.rs).
// Every chart of the atlas is an instanced grid of quads over its parameter square, mapped onto
// the surface by `chart_point` in the vertex shader (one draw per chart, the instance index
// naming the chart). The fragment shades with the exact normal at its (u, v), looks its texel up
// in the film buffers (when bound) for the fog and the wetting-history trail, cuts container
// walls away on the near side, and records its view depth in the clip buffer the volume ray
// casting stops at (as the stream feathers do, raycast_march.wgsl).

//!include common/phase_chart.wgsl
//!include common/rigid_film.wgsl

// Keep in sync with `RigidParams` in src/render/rigid.rs.
struct RigidParams {
    // World to view space, and view to clip space.
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
    // Direction towards the light in view space (unit), and the ambient fraction.
    light: vec3<f32>,
    ambient: f32,
    // Fully fogged colour (linear), and the specular strength.
    fog_color: vec3<f32>,
    specular: f32,
    // Roughness [dry, wet], and the trail's [darkening, roughness factor].
    roughness: vec2<f32>,
    trail_look: vec2<f32>,
    // Simulated time τ (s), trail_time (s), reference film (kg/m²), RIGID_* flags.
    time: f32,
    trail_time: f32,
    reference_film: f32,
    flags: u32,
    // Target size in pixels (for the clip buffer).
    size: vec2<u32>,
    _pad: vec2<u32>,
}

// Keep in sync with `RigidStyle` in src/render/rigid.rs: per boundary its dry colour (linear),
// STYLE_* flags, and the centre a container's walls are cut away from.
struct RigidStyle {
    color: vec3<f32>,
    flags: u32,
    centre: vec3<f32>,
    _pad: u32,
}

// Keep in sync with `RigidChartDraw` in src/render/rigid.rs: quads per side of a chart's grid.
struct RigidChartDraw {
    tess: vec2<u32>,
    _pad: vec2<u32>,
}

@group(0) @binding(0) var<uniform> params: RigidParams;
@group(0) @binding(1) var<storage, read> charts: array<Chart>;
@group(0) @binding(2) var<storage, read> draws: array<RigidChartDraw>;
@group(0) @binding(3) var<storage, read> styles: array<RigidStyle>;
// Per texel (atlas index): film mass m_t (kg), its maximum m^max_t (kg) and the time of the
// last particle contact (s); one-entry dummies without RIGID_TEXELS.
@group(0) @binding(4) var<storage, read> film_mass: array<f32>;
@group(0) @binding(5) var<storage, read> max_mass: array<f32>;
@group(0) @binding(6) var<storage, read> last_contact: array<f32>;
// Per pixel the nearest clipping surface's view depth (inverted f32 bits, 0 = none).
@group(0) @binding(7) var<storage, read_write> clip_depth: array<atomic<u32>>;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) view_pos: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) @interpolate(flat) chart: u32,
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, @builtin(instance_index) ii: u32) -> VsOut {
    let ch = charts[ii];
    let tess = draws[ii].tess;
    let quad = vi / 6u;
    let corner = vi % 6u;
    // Corners of the quad's two triangles: (0,0) (1,0) (1,1), (0,0) (1,1) (0,1).
    var offsets = array<vec2<f32>, 6>(
        vec2(0.0, 0.0), vec2(1.0, 0.0), vec2(1.0, 1.0),
        vec2(0.0, 0.0), vec2(1.0, 1.0), vec2(0.0, 1.0),
    );
    let cell = vec2<f32>(f32(quad % tess.x), f32(quad / tess.x));
    let uv = (cell + offsets[corner]) / vec2<f32>(tess);
    let pos = (params.view * vec4<f32>(chart_point(ch, uv), 1.0)).xyz;
    var out: VsOut;
    out.clip = params.proj * vec4<f32>(pos, 1.0);
    out.view_pos = pos;
    out.uv = uv;
    out.chart = ii;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let ch = charts[in.chart];
    let style = styles[min(ch.boundary, arrayLength(&styles) - 1u)];
    let uv = clamp(in.uv, vec2<f32>(0.0), vec2<f32>(1.0));
    var n = normalize((params.view * vec4<f32>(chart_normal(ch, uv), 0.0)).xyz);
    let view_dir = normalize(-in.view_pos);
    if (style.flags & STYLE_CUTAWAY) != 0u {
        // The wall's normal pointing out of the container: a wall whose outside faces the eye
        // is a near wall, cut away (the inside stays in view).
        let centre = (params.view * vec4<f32>(style.centre, 1.0)).xyz;
        let out_of_container = n * sign(dot(n, in.view_pos - centre));
        if dot(out_of_container, view_dir) > 0.0 {
            discard;
        }
    }
    if dot(n, view_dir) < 0.0 {
        // Seen from behind (an edge-on wall, a cup's inside): lit as its visible side.
        n = -n;
    }
    var fog = 0.0;
    var trail = 0.0;
    if (params.flags & RIGID_TEXELS) != 0u {
        let last = arrayLength(&film_mass) - 1u;
        let t = chart_texel(ch, uv);
        let m = film_mass[min(t, last)];
        let m_max = max_mass[min(t, arrayLength(&max_mass) - 1u)];
        fog = rigid_fog(m, m_max, rigid_texel_area(ch, t), params.reference_film);
        let contact = last_contact[min(t, arrayLength(&last_contact) - 1u)];
        trail = rigid_trail(params.time - contact, params.trail_time);
    }
    let rgb = rigid_shade(style.color, params.fog_color, n, view_dir, params.light, params.ambient, params.specular, params.roughness, params.trail_look, fog, trail);
    let px = vec2<u32>(in.clip.xy);
    if px.x < params.size.x && px.y < params.size.y {
        // Positive floats order as their bits: the largest inverted value is the nearest.
        atomicMax(&clip_depth[px.y * params.size.x + px.x], ~bitcast<u32>(-in.view_pos.z));
    }
    return vec4<f32>(rgb, 1.0);
}
