// Volume ray casting, step 7 (Alg. 5.2 at full rate): one workgroup per ray bundle of
// D_xy × D_xy pixels, one thread per ray. The bundle walks its cells front to back; in a
// non-empty cell the cell's particles are read once into workgroup memory and each thread
// scatters them to its D_z samples (corrected SPH, Eq. 3.12), then composites the samples
// front to back (Eq. 5.1): a sample of path length Δs adds colour · (1 − e^(−κ Δs)) and
// transmits e^(−κ Δs). Writes (I.rgb, T) per pixel.
//!include common/raycast.wgsl

@group(0) @binding(0) var<uniform> params: RaycastParams;
@group(0) @binding(1) var<storage, read> frame: FrameInfo;
@group(0) @binding(2) var<storage, read> cells: array<u32>;
@group(0) @binding(3) var<storage, read> pairs: array<u32>;
@group(0) @binding(4) var<storage, read> view_particles: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> view_volume: array<f32>;
// Transfer function, TF_SIZE entries over Q in [0, 1]: rgb colour (linear), a opacity.
@group(0) @binding(6) var<storage, read> transfer: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> image: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> counters: FrameCounters;
// Compact indices of the non-empty cells and their dense indices (raycast_compact.wgsl).
@group(0) @binding(9) var<storage, read> compact: array<u32>;
@group(0) @binding(10) var<storage, read> cell_list: array<u32>;
// Adaptive sampling (error_tolerance > 0): the greedy pass's choice per analysed cell and the
// cell bounds (for super-pixels).
@group(0) @binding(11) var<storage, read> cell_choice: array<u32>;
@group(0) @binding(12) var<storage, read> cell_bounds: array<vec4<f32>>;

//!include common/raycast_cells.wgsl

// D_xy and D_z (set when the pipeline is built).
const BUNDLE: u32 = 8u;
const SAMPLES: u32 = 16u;
const THREADS: u32 = BUNDLE * BUNDLE;
const TF_SIZE: u32 = 256u;
const LEVELS: u32 = firstTrailingBit(SAMPLES) + 1u;

var<workgroup> cache_particle: array<vec4<f32>, THREADS>;
var<workgroup> cache_volume: array<f32, THREADS>;

// Transfer function at Q: colour and absorption per metre (linear interpolation of the table).
fn transfer_at(q: f32) -> vec4<f32> {
    let x = clamp(q, 0.0, 1.0) * f32(TF_SIZE - 1u);
    let i = min(u32(floor(x)), TF_SIZE - 2u);
    let f = x - f32(i);
    let v = mix(transfer[i], transfer[i + 1u], f);
    return vec4<f32>(v.rgb, v.a * params.absorption);
}

@compute @workgroup_size(BUNDLE, BUNDLE)
fn march(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let pixel = wid.xy * BUNDLE + lid.xy;
    let inside = pixel.x < params.size.x && pixel.y < params.size.y;
    let size = vec2<f32>(params.size);
    // View-space ray direction at depth 1.
    let ndc = (vec2<f32>(pixel) + vec2<f32>(0.5)) / size * 2.0 - vec2<f32>(1.0);
    let dir = vec3<f32>(ndc.x * params.tan_half.x, -ndc.y * params.tan_half.y, -1.0);
    let dir_len = length(dir);
    // The ray in (x, y, depth) coordinates, where the particles are stored.
    let ray = vec3<f32>(dir.xy, 1.0);
    let ray_len2 = dot(ray, ray);
    let f = frame;
    var radiance = vec3<f32>(0.0);
    var transparency = 1.0;
    var qv: array<f32, SAMPLES>;
    var vw: array<f32, SAMPLES>;
    var depth: array<f32, SAMPLES>;
    var visited = 0u;
    var reads = 0u;
    // The bundle's non-empty cells, front to back.
    let base = rc_cell_index(wid.xy, 0u, f.depth_cells);
    let first = compact[base];
    let last = compact[base + f.depth_cells];
    for (var idx = first; idx < last; idx++) {
        let c = cell_list[idx];
        let cz = c - base;
        let range = rc_cell_range(c);
        let begin = range.x;
        let end = range.y;
        var choice = 0u;
        if params.error_tolerance > 0.0 && idx < arrayLength(&cell_choice) {
            choice = cell_choice[idx];
        }
        let show_classes = (params.flags & RC_DIAGNOSTIC_CELLS) != 0u;
        if choice == RC_SUPER_PIXEL {
            // Sec. 5.4.2: the mean of the cell's level-0 bounds, no sampling.
            let mid = 0.5 * (cell_bounds[2u * idx * LEVELS] + cell_bounds[2u * idx * LEVELS + 1u]);
            var rgb = mid.rgb;
            if show_classes {
                rgb = vec3<f32>(1.0, 0.85, 0.0) * (1.0 - mid.a);
            }
            radiance += transparency * rgb;
            transparency *= mid.a;
            continue;
        }
        var class_colour = vec3<f32>(0.5);
        if choice > 0u {
            class_colour = vec3<f32>(0.1, 0.8, 0.1);
        }
        // Level l: every 2^l-th sample, each spanning 2^l sample lengths.
        let span = 1u << choice;
        visited += SAMPLES / span;
        reads += end - begin;
        for (var k = 0u; k < SAMPLES; k++) {
            qv[k] = 0.0;
            vw[k] = 0.0;
            depth[k] = rc_sample_depth(f32(cz * SAMPLES + k), f);
        }
        for (var chunk = begin; chunk < end; chunk += THREADS) {
            let n = min(THREADS, end - chunk);
            if t < n {
                let j = pairs[chunk + t];
                cache_particle[t] = view_particles[j];
                cache_volume[t] = view_volume[j];
            }
            workgroupBarrier();
            for (var m = 0u; m < n; m++) {
                let p = cache_particle[m];
                // The ray (dir.xy s, s) meets the support where |D s − p|² < h², D = (dir.xy, 1):
                // a quadratic in s. Rays that miss skip the particle (the kernel is zero on
                // all their samples).
                let dp = dot(ray, p.xyz);
                let disc = dp * dp - ray_len2 * (dot(p.xyz, p.xyz) - params.h * params.h);
                if disc <= 0.0 {
                    continue;
                }
                let vol = cache_volume[m];
                for (var k = 0u; k < SAMPLES; k += span) {
                    let s = depth[k];
                    let d = vec3<f32>(dir.xy * s - p.xy, s - p.z);
                    let w = vol * rc_kernel(dot(d, d));
                    qv[k] += w * p.w;
                    vw[k] += w;
                }
            }
            workgroupBarrier();
        }
        for (var k = 0u; k < SAMPLES; k += span) {
            if vw[k] > RC_MIN_COVERAGE {
                let q = qv[k] / vw[k];
                let tf = transfer_at(q);
                let next = rc_sample_depth(f32(cz * SAMPLES + k + span), f);
                let ds = (next - depth[k]) * dir_len;
                // Exact for a constant Q over the sample: c (1 − e^(−κ Δs)).
                let alpha = 1.0 - exp(-tf.a * ds);
                var rgb = tf.rgb;
                if show_classes {
                    rgb = class_colour;
                }
                radiance += transparency * rgb * alpha;
                transparency *= 1.0 - alpha;
            }
        }
    }
    if t == 0u {
        atomicAdd(&counters.bundle_samples, visited);
        atomicAdd(&counters.particle_reads, reads);
    }
    if inside {
        image[pixel.y * params.size.x + pixel.x] = vec4<f32>(radiance, transparency);
    }
}
