// Volume ray casting, step 7 (Alg. 5.2 at full rate): one workgroup per ray bundle of
// D_xy × D_xy pixels, one thread per ray. The bundle walks its cells front to back; in a
// non-empty cell the cell's particles are read once into workgroup memory and each thread
// scatters them to its D_z samples (corrected SPH, Eq. 3.12), then composites the samples
// front to back (Eq. 5.1): a sample of path length Δs adds colour · (1 − e^(−κ Δs)) and
// transmits e^(−κ Δs). With RC_SURFACE the same samples also sum the surface field
// φ = Σ V W(h_s) (Sec. 5.6: a larger support radius for a smooth surface) until every ray of
// the bundle has crossed φ = iso; those cells are sampled at full rate. The crossing is placed
// between samples by linear interpolation, its normal is −∇φ from a second pass over the
// cell's particles, and it is lit and composited (opaque, or translucent over the volume).
// Writes (I.rgb, T) per pixel.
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
// RC_CLIP: per pixel the view depth of the nearest stream feather as inverted f32 bits (0 =
// none, feathers_draw.wgsl); rays stop there, so a tube inside the fluid is seen through the
// fluid in front of it.
@group(0) @binding(13) var<storage, read> tube_depth: array<u32>;

//!include common/raycast_cells.wgsl

// BUNDLE = D_xy, SAMPLES = D_z and TF_SIZE come from the prelude (per pipeline variant).
const THREADS: u32 = BUNDLE * BUNDLE;
const LEVELS: u32 = firstTrailingBit(SAMPLES) + 1u;

var<workgroup> cache_particle: array<vec4<f32>, THREADS>;
var<workgroup> cache_volume: array<f32, THREADS>;
// Bundle-wide "any thread" votes (surface crossings) and their uniform result.
var<workgroup> vote: atomic<u32>;
var<workgroup> vote_result: u32;
// The farthest clip depth of the bundle's rays (RC_CLIP), as bits and as the uniform result.
var<workgroup> clip_vote: atomic<u32>;
var<workgroup> clip_far: f32;

// Transfer function at Q: colour and absorption per metre (linear interpolation of the table).
fn transfer_at(q: f32) -> vec4<f32> {
    let x = clamp(q, 0.0, 1.0) * f32(TF_SIZE - 1u);
    let i = min(u32(floor(x)), TF_SIZE - 2u);
    let f = x - f32(i);
    let v = mix(transfer[i], transfer[i + 1u], f);
    return vec4<f32>(v.rgb, v.a * params.absorption);
}

// True on every thread when `mine` is true on some thread of the bundle (a barrier).
fn any_thread(mine: bool, t: u32) -> bool {
    if mine {
        atomicOr(&vote, 1u);
    }
    workgroupBarrier();
    if t == 0u {
        vote_result = atomicExchange(&vote, 0u);
    }
    return workgroupUniformLoad(&vote_result) != 0u;
}

// Unnormalised poly6 of the surface field's support h_s.
fn surface_kernel(r2: f32) -> f32 {
    let q = 1.0 - r2 * params.surface_inv_h2;
    if q <= 0.0 {
        return 0.0;
    }
    return q * q * q;
}

// Blinn-Phong under the scene's light, seen along `view` (towards the eye).
fn shade(n: vec3<f32>, view: vec3<f32>) -> vec3<f32> {
    let l = normalize(params.light);
    let diffuse = max(dot(n, l), 0.0);
    let half_vector = normalize(l + view);
    let spec = params.specular * pow(max(dot(n, half_vector), 0.0), 40.0);
    return params.surface_color * (params.ambient + (1.0 - params.ambient) * diffuse) + vec3<f32>(spec);
}

// Casts the bundle's rays (all threads call it together: it holds barriers). `use_choices`:
// render the cells as the greedy chose, else at full rate. Returns (I.rgb, T); `stats` gets
// the samples per ray and particles read.
fn cast_bundle(wid: vec3<u32>, lid: vec3<u32>, t: u32, use_choices: bool, stats: ptr<function, vec2<u32>>) -> vec4<f32> {
    let pixel = wid.xy * BUNDLE + lid.xy;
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
    // The samples of the current (possibly merged) cell: depth, path length, sums.
    var qv: array<f32, SAMPLES>;
    var vw: array<f32, SAMPLES>;
    var phi: array<f32, SAMPLES>;
    var depth: array<f32, SAMPLES>;
    var path: array<f32, SAMPLES>;
    var visited = 0u;
    var reads = 0u;
    let adaptive = use_choices;
    let merge = adaptive && (params.flags & RC_MERGE_CELLS) != 0u;
    let show_classes = (params.flags & RC_DIAGNOSTIC_CELLS) != 0u;
    let volume_on = (params.flags & RC_VOLUME) != 0u;
    let surface_on = (params.flags & RC_SURFACE) != 0u;
    // Surface search: this ray, and the bundle (uniform), not yet across the surface.
    // Rays of an edge bundle outside the image draw nothing: they must not hold up the search.
    let inside = pixel.x < params.size.x && pixel.y < params.size.y;
    var searching = surface_on && inside;
    var bundle_searching = surface_on;
    var prev_phi = 0.0;
    var prev_depth = 0.0;
    var next_cz = 0xffffffffu;
    // RC_CLIP: this ray ends at `clip`, the bundle at `bundle_clip` (its farthest ray).
    let clip_on = (params.flags & RC_CLIP) != 0u;
    var clip = 3.0e38;
    var bundle_clip = 3.0e38;
    if clip_on {
        clip = 0.0;
        if inside {
            let bits = tube_depth[pixel.y * params.size.x + pixel.x];
            clip = select(3.0e38, bitcast<f32>(~bits), bits != 0u);
        }
        // Non-negative floats order as their bits.
        atomicMax(&clip_vote, bitcast<u32>(clip));
        workgroupBarrier();
        if t == 0u {
            clip_far = bitcast<f32>(atomicExchange(&clip_vote, 0u));
        }
        bundle_clip = workgroupUniformLoad(&clip_far);
    }
    // The bundle's non-empty cells, front to back.
    let base = rc_cell_index(wid.xy, 0u, f.depth_cells);
    let first = compact[base];
    let last = compact[base + f.depth_cells];
    let analysed = arrayLength(&cell_choice);
    var idx = first;
    while idx < last {
        if clip_on && rc_sample_depth(f32((cell_list[idx] - base) * SAMPLES), f) >= bundle_clip {
            // Every ray of the bundle has ended at its tube.
            break;
        }
        var choice = 0u;
        if adaptive && idx < analysed && !bundle_searching {
            choice = cell_choice[idx];
        }
        if choice == RC_SUPER_PIXEL {
            // Sec. 5.4.2: the mean of the cell's level-0 bounds, no sampling.
            let mid = 0.5 * (cell_bounds[2u * idx * LEVELS] + cell_bounds[2u * idx * LEVELS + 1u]);
            var rgb = mid.rgb;
            var cell_t = mid.a;
            if show_classes {
                rgb = vec3<f32>(1.0, 0.85, 0.0) * (1.0 - mid.a);
            }
            if clip_on {
                // The part of the cell in front of the tube, as for a homogeneous cell:
                // T^f, and the colour in proportion to the opacity.
                let cz = cell_list[idx] - base;
                let d0 = rc_sample_depth(f32(cz * SAMPLES), f);
                let d1 = rc_sample_depth(f32((cz + 1u) * SAMPLES), f);
                let keep = clamp((clip - d0) / max(d1 - d0, 1e-20), 0.0, 1.0);
                if keep < 1.0 {
                    cell_t = select(pow(max(mid.a, 1e-30), keep), 1.0, keep <= 0.0);
                    rgb *= (1.0 - cell_t) / max(1.0 - mid.a, 1e-6);
                }
            }
            radiance += transparency * rgb;
            transparency *= cell_t;
            idx++;
            continue;
        }
        // Cell merging (Sec. 5.5.2): following cells at coarser levels join while their
        // samples fit the D_z slots, so the merged cell keeps D_z samples. Every cell keeps
        // its own sample positions, so merging changes no pixel, only the particle reads.
        var used = SAMPLES >> choice;
        var group_end = idx + 1u;
        if merge && choice > 0u {
            while group_end < last && group_end < analysed {
                let next = cell_choice[group_end];
                if next == 0u || next == RC_SUPER_PIXEL || used + (SAMPLES >> next) > SAMPLES {
                    break;
                }
                used += SAMPLES >> next;
                group_end++;
            }
        }
        // Level l: every 2^l-th sample of the cell, each spanning 2^l sample lengths.
        var k = 0u;
        for (var g = idx; g < group_end; g++) {
            var span = 1u;
            if g != idx || choice > 0u {
                span = 1u << cell_choice[g];
            }
            let cz = cell_list[g] - base;
            for (var m = 0u; m < SAMPLES; m += span) {
                let s0 = rc_sample_depth(f32(cz * SAMPLES + m), f);
                let s1 = rc_sample_depth(f32(cz * SAMPLES + m + span), f);
                depth[k] = s0;
                // (Nothing behind this ray's tube.)
                path[k] = max(min(s1, clip) - s0, 0.0) * dir_len;
                qv[k] = 0.0;
                vw[k] = 0.0;
                phi[k] = 0.0;
                k++;
            }
        }
        let cz0 = cell_list[idx] - base;
        if cz0 != next_cz {
            // After empty cells the field is zero.
            prev_phi = 0.0;
            // (The last empty sample, as the CPU reference interpolates from it.)
            prev_depth = rc_sample_depth(max(f32(cz0 * SAMPLES) - 1.0, 0.0), f);
        }
        next_cz = cell_list[group_end - 1u] - base + 1u;
        // Particles count for samples within h (volume), or h_s (surface) while searching.
        var reach = params.h;
        if bundle_searching {
            reach = max(params.surface_h, select(0.0, params.h, volume_on));
        }
        visited += used;
        let merged = group_end > idx + 1u;
        for (var g = idx; g < group_end; g++) {
            let range = rc_cell_range(cell_list[g]);
            // In a merged cell, a particle that the next cell holds too is read there.
            let skip_shared = merged && g + 1u < group_end;
            for (var chunk = range.x; chunk < range.y; chunk += THREADS) {
                let n = min(THREADS, range.y - chunk);
                if t < n {
                    let e = pairs[chunk + t];
                    if skip_shared && (e & RC_PAIR_NEXT) != 0u {
                        // Redundant here: a stand-in behind the camera that no sample reaches
                        // (cheaper on llvmpipe than compacting the chunk with atomics and a
                        // third barrier).
                        cache_particle[t] = vec4<f32>(0.0, 0.0, -1e6, 0.0);
                        cache_volume[t] = 0.0;
                    } else {
                        let j = e & RC_PAIR_INDEX;
                        cache_particle[t] = view_particles[j];
                        cache_volume[t] = view_volume[j];
                        reads += 1u;
                    }
                }
                workgroupBarrier();
                for (var m = 0u; m < n; m++) {
                    let p = cache_particle[m];
                    // The ray (dir.xy s, s) meets the support where |D s − p|² < r²,
                    // D = (dir.xy, 1): a quadratic in s. Samples outside [s_in, s_out] (all of
                    // them for rays that miss) get nothing from the particle.
                    let dp = dot(ray, p.xyz);
                    let disc = dp * dp - ray_len2 * (dot(p.xyz, p.xyz) - reach * reach);
                    if disc <= 0.0 {
                        continue;
                    }
                    let root = sqrt(disc);
                    let s_in = (dp - root) / ray_len2;
                    let s_out = (dp + root) / ray_len2;
                    let vol = cache_volume[m];
                    for (var i = 0u; i < used; i++) {
                        let s = depth[i];
                        if s >= s_out {
                            break;
                        }
                        if s <= s_in {
                            continue;
                        }
                        let d = vec3<f32>(dir.xy * s - p.xy, s - p.z);
                        let r2 = dot(d, d);
                        if volume_on {
                            let w = vol * rc_kernel(r2);
                            qv[i] += w * p.w;
                            vw[i] += w;
                        }
                        if bundle_searching {
                            phi[i] += vol * surface_kernel(r2);
                        }
                    }
                }
                workgroupBarrier();
            }
        }
        // The surface crossing of this ray in this cell, if any.
        var hit = SAMPLES;
        var hit_depth = 0.0;
        var normal = -ray / sqrt(ray_len2);
        if bundle_searching {
            if searching {
                for (var i = 0u; i < used; i++) {
                    if depth[i] >= clip {
                        // The tube hides everything behind it.
                        searching = false;
                        break;
                    }
                    if phi[i] >= params.surface_iso {
                        let t_cross = (params.surface_iso - prev_phi) / max(phi[i] - prev_phi, 1e-20);
                        hit_depth = mix(prev_depth, depth[i], clamp(t_cross, 0.0, 1.0));
                        hit = i;
                        break;
                    }
                    prev_phi = phi[i];
                    prev_depth = depth[i];
                }
            }
            if any_thread(hit < SAMPLES, t) {
                // −∇φ at the crossing: Σ V (1 − r²/h_s²)² (x − x_j), up to a positive factor.
                let x = vec3<f32>(dir.xy * hit_depth, hit_depth);
                var grad = vec3<f32>(0.0);
                let range = rc_cell_range(cell_list[idx]);
                for (var chunk = range.x; chunk < range.y; chunk += THREADS) {
                    let n = min(THREADS, range.y - chunk);
                    if t < n {
                        let j = pairs[chunk + t] & RC_PAIR_INDEX;
                        cache_particle[t] = view_particles[j];
                        cache_volume[t] = view_volume[j];
                    }
                    workgroupBarrier();
                    if hit < SAMPLES {
                        for (var m = 0u; m < n; m++) {
                            let d = x - cache_particle[m].xyz;
                            let q = 1.0 - dot(d, d) * params.surface_inv_h2;
                            if q > 0.0 {
                                grad += cache_volume[m] * q * q * d;
                            }
                        }
                    }
                    workgroupBarrier();
                }
                if dot(grad, grad) > 0.0 {
                    normal = normalize(grad);
                }
            }
        }
        var class_colour = vec3<f32>(0.5);
        if choice > 0u {
            class_colour = vec3<f32>(0.1, 0.8, 0.1);
        }
        for (var i = 0u; i < used; i++) {
            if i == hit {
                // The surface lies between sample i − 1 and i.
                let a = params.surface_opacity;
                radiance += transparency * a * shade(normal, -ray / sqrt(ray_len2));
                transparency *= 1.0 - a;
                searching = false;
            }
            if volume_on && vw[i] > RC_MIN_COVERAGE {
                let q = qv[i] / vw[i];
                let tf = transfer_at(q);
                // Exact for a constant Q over the sample: c (1 − e^(−κ Δs)).
                let alpha = 1.0 - exp(-tf.a * path[i]);
                var rgb = tf.rgb;
                if show_classes {
                    rgb = class_colour;
                }
                radiance += transparency * rgb * alpha;
                transparency *= 1.0 - alpha;
            }
        }
        idx = group_end;
        if bundle_searching {
            bundle_searching = any_thread(searching, t);
            if !bundle_searching && !volume_on {
                // Every ray has met the opaque surface.
                break;
            }
        }
    }
    *stats = vec2<u32>(visited, reads);
    return vec4<f32>(radiance, transparency);
}

// The diagnostic heat map of an error e / E_I: black → red → yellow → white at 1, magenta
// above (the CPU twin is `error_heat` in src/render/raycast/march.rs).
fn error_heat(x: f32) -> vec3<f32> {
    if x > 1.0 {
        return vec3<f32>(1.0, 0.0, 1.0);
    }
    return clamp(vec3<f32>(3.0 * x, 3.0 * x - 1.0, 3.0 * x - 2.0), vec3<f32>(0.0), vec3<f32>(1.0));
}

@compute @workgroup_size(BUNDLE, BUNDLE)
fn march(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let pixel = wid.xy * BUNDLE + lid.xy;
    let inside = pixel.x < params.size.x && pixel.y < params.size.y;
    let adaptive = params.error_tolerance > 0.0;
    var stats = vec2<u32>(0u);
    var result = cast_bundle(wid, lid, t, adaptive, &stats);
    if adaptive && (params.flags & RC_DIAGNOSTIC_ERROR) != 0u {
        // The error heat map against the full-rate image of the same frame, both over the
        // background; drawn opaque.
        var full_stats = vec2<u32>(0u);
        let full = cast_bundle(wid, lid, t, false, &full_stats);
        let bg = params.background;
        let e = abs(result.rgb + result.a * bg - (full.rgb + full.a * bg));
        result = vec4<f32>(error_heat(max(e.x, max(e.y, e.z)) / params.error_tolerance), 0.0);
    }
    // Samples per ray are the same on every thread; each thread counts the particles it read.
    if t == 0u {
        atomicAdd(&counters.bundle_samples, stats.x);
    }
    if stats.y > 0u {
        atomicAdd(&counters.particle_reads, stats.y);
    }
    if inside {
        image[pixel.y * params.size.x + pixel.x] = result;
    }
}
