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

// The march runs as one or more dispatches over depth ranges of each bundle's cells: llvmpipe
// ends every loop of an invocation, silently, once all its loops together have run 65 535
// iterations, and a dense bundle needs more. Each dispatch spends at most `march_params.budget` loop
// iterations per invocation (counted as upper bounds, uniform over the bundle) and leaves the
// bundle's place in its cell list and each ray's sums in these buffers for the next one
// (render::raycast::march; one dispatch where the budget is unbounded, as on real GPUs).
@group(0) @binding(14) var<uniform> march_params: MarchParams;
@group(0) @binding(15) var<storage, read_write> bundle_state: array<MarchBundle>;
@group(0) @binding(16) var<storage, read_write> ray_state: array<MarchRay>;
// A cell too dense for one dispatch is read in chunks: its samples' partial sums (qv, vw, φ
// per sample) wait here (allocated on demand, RC_MARCH_SPILL).
@group(0) @binding(17) var<storage, read_write> spill: array<f32>;

// Per bundle and cast; zero (cleared before the march) = not started.
struct MarchBundle {
    // The next position in the bundle's compact cell list.
    next: u32,
    // Inside a cell read in chunks: the group member and the pair index to resume at.
    part_cell: u32,
    part_chunk: u32,
    // The cell after the last sampled one (the surface search restarts after empty cells).
    next_cz: u32,
    // MB_* bits.
    flags: u32,
    // Dispatches that have run on this bundle.
    dispatches: u32,
    _pad0: u32,
    _pad1: u32,
}

// Per ray and cast: the composite so far and the surface search.
struct MarchRay {
    acc: vec4<f32>,
    prev_phi: f32,
    prev_depth: f32,
    searching: u32,
    _pad: u32,
}

const MB_STARTED: u32 = 1u;
const MB_DONE: u32 = 2u;
const MB_SEARCHING: u32 = 4u;
const MB_PARTIAL: u32 = 8u;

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

// The bundle's state of one cast, the same on every thread (a barrier).
var<workgroup> wg_bundle: MarchBundle;

fn load_bundle(slot: u32, t: u32) -> MarchBundle {
    if t == 0u {
        wg_bundle = bundle_state[slot];
    }
    return workgroupUniformLoad(&wg_bundle);
}

// Loop iterations, at most, of what a cell costs before its particles are read: this loop's
// iteration, the merge scan and the cost scan.
const CELL_SCAN: u32 = 2u * SAMPLES + 4u;

// What one dispatch of a cast did: whether it ran (the bundle was not finished before),
// whether the bundle is finished now, samples per ray and particles read.
struct CastOutcome {
    ran: bool,
    done: bool,
    stats: vec2<u32>,
}

// Casts the bundle's rays (all threads call it together: it holds barriers), from where the
// last dispatch left cast `cast` for at most `budget` loop iterations. `use_choices`: render
// the cells as the greedy chose, else at full rate. Returns (I.rgb, T) so far.
fn cast_bundle(wid: vec3<u32>, lid: vec3<u32>, t: u32, use_choices: bool, which: u32, budget: u32, outcome: ptr<function, CastOutcome>) -> vec4<f32> {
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
    let slot = which * params.bundles.x * params.bundles.y + wid.y * params.bundles.x + wid.x;
    let ray_slot = slot * THREADS + t;
    let spill_base = ray_slot * 3u * SAMPLES;
    var bs = load_bundle(slot, t);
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
    // The bundle's non-empty cells, front to back.
    let base = rc_cell_index(wid.xy, 0u, f.depth_cells);
    let first = compact[base];
    let last = compact[base + f.depth_cells];
    var idx = first;
    // A cell read in chunks over several dispatches: where to resume it.
    var resume = false;
    var part_cell = 0u;
    var part_chunk = 0u;
    if (bs.flags & MB_STARTED) != 0u {
        let r = ray_state[ray_slot];
        radiance = r.acc.rgb;
        transparency = r.acc.a;
        prev_phi = r.prev_phi;
        prev_depth = r.prev_depth;
        searching = r.searching != 0u;
        bundle_searching = (bs.flags & MB_SEARCHING) != 0u;
        next_cz = bs.next_cz;
        idx = bs.next;
        resume = (bs.flags & MB_PARTIAL) != 0u;
        part_cell = bs.part_cell;
        part_chunk = bs.part_chunk;
    }
    if (bs.flags & MB_DONE) != 0u {
        (*outcome).ran = false;
        (*outcome).done = true;
        return vec4<f32>(radiance, transparency);
    }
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
    let analysed = arrayLength(&cell_choice);
    // Real GPUs have no loop limit: one dispatch, no bookkeeping.
    let unbounded = budget == 0xffffffffu;
    // Loop iterations spent so far (uniform upper bounds), and whether this dispatch has
    // done any work on the bundle (the first piece of work always runs, so each dispatch
    // makes progress).
    var spent = 0u;
    var progressed = false;
    var done = false;
    // A cell alone over the budget without room to read it in chunks, or a chunk that
    // alone exceeds the budget.
    var need_spill = false;
    var over = false;
    // Loop bound: at most one cell per iteration (plus the loop's exit).
    while true {
        if idx >= last {
            done = true;
            break;
        }
        if !unbounded && progressed && spent + CELL_SCAN > budget {
            break;
        }
        spent += 1u;
        if clip_on && rc_sample_depth(f32((cell_list[idx] - base) * SAMPLES), f) >= bundle_clip {
            // Every ray of the bundle has ended at its tube.
            done = true;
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
            progressed = true;
            continue;
        }
        // Cell merging (Sec. 5.5.2): following cells at coarser levels join while their
        // samples fit the D_z slots, so the merged cell keeps D_z samples. Every cell keeps
        // its own sample positions, so merging changes no pixel, only the particle reads.
        // (Loop bound: D_z iterations, each cell adds a sample.)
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
        // The loop iterations the group costs (bound of each loop below, +1 for its exit):
        // set-up, particles (per particle its sample loop, at most `used`), and the tail
        // (surface search, normal from the first cell's particles, compositing).
        // (Loop bound: the group's cells, at most D_z.)
        let members = group_end - idx;
        var particle_cost = 0u;
        var setup_cost = 0u;
        var tail_cost = 0u;
        if !unbounded {
            for (var g = idx; g < group_end; g++) {
                let range = rc_cell_range(cell_list[g]);
                // (Saturating: the sum only meets the budget.)
                let n = min(range.y - range.x, budget);
                particle_cost = min(particle_cost + 2u + n / THREADS + 1u + n * (used + 2u), budget);
            }
            spent += 2u * members + 2u;
            setup_cost = 2u * members + used + 1u;
            tail_cost = used + 1u;
            if bundle_searching {
                let range = rc_cell_range(cell_list[idx]);
                let n = min(range.y - range.x, budget);
                tail_cost = min(tail_cost + used + 4u + n / THREADS + n, budget);
            }
        }
        var chunked = false;
        if !unbounded && !resume && spent + setup_cost + particle_cost + tail_cost > budget {
            if (march_params.flags & RC_MARCH_SPILL) == 0u {
                if !progressed {
                    // Too dense for one dispatch: the next frame gets room to read it in
                    // chunks.
                    need_spill = true;
                }
                // The next dispatch starts with this cell.
                break;
            }
            // Read in chunks while the budget lasts; the next dispatch reads the rest.
            chunked = true;
        }
        if resume {
            chunked = true;
        }
        if chunked {
            spent += setup_cost + tail_cost;
        } else {
            spent += setup_cost + particle_cost + tail_cost;
        }
        // Level l: every 2^l-th sample of the cell, each spanning 2^l sample lengths.
        // (Loop bounds: the group's cells, and D_z / 2^l samples each: `used` in all.)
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
        var g_start = idx;
        var chunk_start = 0u;
        if resume {
            // The sums of the chunks read by earlier dispatches.
            for (var i = 0u; i < used; i++) {
                qv[i] = spill[spill_base + i];
                vw[i] = spill[spill_base + SAMPLES + i];
                phi[i] = spill[spill_base + 2u * SAMPLES + i];
            }
            spent += used + 1u;
            g_start = part_cell;
            chunk_start = part_chunk;
        } else {
            let cz0 = cell_list[idx] - base;
            if cz0 != next_cz {
                // After empty cells the field is zero.
                prev_phi = 0.0;
                // (The last empty sample, as the CPU reference interpolates from it.)
                prev_depth = rc_sample_depth(max(f32(cz0 * SAMPLES) - 1.0, 0.0), f);
            }
            next_cz = cell_list[group_end - 1u] - base + 1u;
            visited += used;
        }
        // Particles count for samples within h (volume), or h_s (surface) while searching.
        var reach = params.h;
        if bundle_searching {
            reach = max(params.surface_h, select(0.0, params.h, volume_on));
        }
        let merged = group_end > idx + 1u;
        var stopped = false;
        // Loop bounds: the group's cells; their pairs in chunks of D_xy²; per particle the
        // samples up to its support's far end (`used`).
        for (var g = g_start; g < group_end; g++) {
            let range = rc_cell_range(cell_list[g]);
            // In a merged cell, a particle that the next cell holds too is read there.
            let skip_shared = merged && g + 1u < group_end;
            var chunk = range.x;
            if resume && g == g_start {
                chunk = chunk_start;
            }
            while chunk < range.y {
                let n = min(THREADS, range.y - chunk);
                if chunked {
                    let cost = 1u + n * (used + 2u);
                    if progressed && spent + cost > budget {
                        part_cell = g;
                        part_chunk = chunk;
                        stopped = true;
                        break;
                    }
                    over = over || spent + cost > budget;
                    spent += cost;
                    progressed = true;
                }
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
                chunk += THREADS;
            }
            if stopped {
                break;
            }
        }
        if stopped {
            // The next dispatch reads the rest of this cell.
            for (var i = 0u; i < used; i++) {
                spill[spill_base + i] = qv[i];
                spill[spill_base + SAMPLES + i] = vw[i];
                spill[spill_base + 2u * SAMPLES + i] = phi[i];
            }
            resume = true;
            break;
        }
        resume = false;
        progressed = true;
        // The surface crossing of this ray in this cell, if any.
        var hit = SAMPLES;
        var hit_depth = 0.0;
        var normal = -ray / sqrt(ray_len2);
        if bundle_searching {
            if searching {
                // (Loop bound: `used`.)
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
                // (Loop bounds: the first cell's pairs, in chunks.)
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
        // (Loop bound: `used`.)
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
                done = true;
                break;
            }
        }
    }
    bs.dispatches += 1u;
    if t == 0u {
        var flags = MB_STARTED;
        if done {
            flags |= MB_DONE;
        }
        if bundle_searching {
            flags |= MB_SEARCHING;
        }
        if resume {
            flags |= MB_PARTIAL;
        }
        bundle_state[slot] = MarchBundle(idx, part_cell, part_chunk, next_cz, flags, bs.dispatches, 0u, 0u);
        if !done && bs.dispatches >= march_params.dispatches {
            // Unfinished after the frame's last dispatch: the host records more and renders
            // the frame again; a guess of how many from the share of cells done.
            atomicAdd(&counters.march_unfinished, 1u);
            // The rest's cost at full rate, packed into dispatches at least half full.
            // (Loop bound: the bundle's cells, M_z; within the margin of the budget.)
            var rest = 0u;
            for (var c = idx; c < last; c++) {
                let range = rc_cell_range(cell_list[c]);
                let n = min(range.y - range.x, budget);
                rest = min(rest + CELL_SCAN + 3u * SAMPLES + 8u + 2u * (n / THREADS + 1u) + n * (SAMPLES + 3u), 0x3fffffffu);
            }
            let wanted = min(bs.dispatches + 1u + 2u * rest / max(budget, 1u), RC_MARCH_MAX_DISPATCHES);
            atomicMax(&counters.march_dispatches, wanted);
        }
        if need_spill {
            atomicOr(&counters.march_unfinished, RC_MARCH_NEED_SPILL);
        }
        if over {
            atomicOr(&counters.march_unfinished, RC_MARCH_OVER_BUDGET);
        }
    }
    // The next dispatch (or the diagnostic's second cast) reads this ray's state.
    if !done || (params.flags & RC_DIAGNOSTIC_ERROR) != 0u {
        ray_state[ray_slot] = MarchRay(vec4<f32>(radiance, transparency), prev_phi, prev_depth, u32(searching), 0u);
    }
    (*outcome).ran = true;
    (*outcome).done = done;
    (*outcome).stats = vec2<u32>(visited, reads);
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
    let heat_map = adaptive && (params.flags & RC_DIAGNOSTIC_ERROR) != 0u;
    // The heat map casts twice in one invocation: each cast gets half the budget.
    var budget = march_params.budget;
    if heat_map {
        budget = budget / 2u;
    }
    var adaptive_cast = CastOutcome(false, false, vec2<u32>(0u));
    var result = cast_bundle(wid, lid, t, adaptive, 0u, budget, &adaptive_cast);
    var ran = adaptive_cast.ran;
    if heat_map {
        // The error heat map against the full-rate image of the same frame, both over the
        // background; drawn opaque once both casts are complete.
        var full_cast = CastOutcome(false, false, vec2<u32>(0u));
        let full = cast_bundle(wid, lid, t, false, 1u, budget, &full_cast);
        ran = ran || full_cast.ran;
        if adaptive_cast.done && full_cast.done {
            let bg = params.background;
            let e = abs(result.rgb + result.a * bg - (full.rgb + full.a * bg));
            result = vec4<f32>(error_heat(max(e.x, max(e.y, e.z)) / params.error_tolerance), 0.0);
        }
    }
    // Samples per ray are the same on every thread; each thread counts the particles it read.
    if t == 0u && adaptive_cast.stats.x > 0u {
        atomicAdd(&counters.bundle_samples, adaptive_cast.stats.x);
    }
    if adaptive_cast.stats.y > 0u {
        atomicAdd(&counters.particle_reads, adaptive_cast.stats.y);
    }
    if inside && ran {
        image[pixel.y * params.size.x + pixel.x] = result;
    }
}
