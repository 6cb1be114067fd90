// The streamline march both feather traces share (dissertation Sec. 6.3–6.5): the planar seed
// grid, the RUNNING bit and classic RK4 with a fixed step, split over several dispatches
// (llvmpipe (gallivm) stops every loop of one invocation after 65 535 iterations in total,
// which one line through dense fluid exceeds). The particles' fluxes (feathers_trace.wgsl) and
// the air's velocity (air_render_feathers.wgsl) differ only in what they sample, so each
// including pass declares `feather: TraceParams`, `points: array<StreamVertex>` and
// `lengths: array<u32>`, and defines
//   fn line_velocity(x: vec3<f32>) -> vec4<f32>
//       the transport velocity at x (xyz); w = 1 inside what is traced, 0 outside;
//   fn line_store(slot: u32, x: vec3<f32>, time: f32) -> vec4<f32>
//       the same, and, when inside, writes point `slot` (position, fluxes, time).
// STEPS_PER_DISPATCH comes from the prelude (feathers::gpu::STEPS_PER_DISPATCH). CPU twin:
// feathers::trace::trace_field (and trace_air).
//!include common/feathers.wgsl

// Kept in sync with TraceParams in src/feathers/gpu_types.rs.
struct TraceParams {
    // Seed grid: centre, the full width and height axes (u · width, v · height), resolution.
    seed_center: vec3<f32>,
    seed_count: u32,
    seed_u: vec3<f32>,
    resolution_x: u32,
    seed_v: vec3<f32>,
    resolution_y: u32,
    // RK4 step (s) and number of steps; a line holds at most steps + 1 points.
    step: f32,
    steps: u32,
    // FLUX_* of common/feathers.wgsl.
    kind: u32,
    // v_d^max (m/s).
    max_diffusive_speed: f32,
    // Speeds below this end a line (m/s).
    stagnation_speed: f32,
    // Σ V W below this counts as outside the fluid.
    min_coverage: f32,
    _pad0: f32,
    _pad1: f32,
}

// lengths[s] holds the points written, with this bit while the line still runs (cleared by
// feathers_trace.wgsl's `finish`).
const RUNNING: u32 = 0x80000000u;

fn seed_position(s: u32) -> vec3<f32> {
    let i = s % feather.resolution_x;
    let j = s / feather.resolution_x;
    let a = (f32(i) + 0.5) / f32(feather.resolution_x) - 0.5;
    let b = (f32(j) + 0.5) / f32(feather.resolution_y) - 0.5;
    return feather.seed_center + a * feather.seed_u + b * feather.seed_v;
}

// The first point of line `s` (its seed, if inside).
fn seed_line(s: u32) {
    if s >= feather.seed_count {
        return;
    }
    let here = line_store(s * (feather.steps + 1u), seed_position(s), 0.0);
    var count = 0u;
    if here.w != 0.0 {
        count = 1u;
        if length(here.xyz) >= feather.stagnation_speed && feather.steps > 0u {
            count |= RUNNING;
        }
    }
    lengths[s] = count;
}

// Up to STEPS_PER_DISPATCH RK4 steps of line `s` from its last point. A stage outside ends the
// line; a point slower than the stagnation speed ends it after that point; the last point of
// the duration ends it.
fn advance_line(s: u32) {
    if s >= feather.seed_count {
        return;
    }
    let state = lengths[s];
    if (state & RUNNING) == 0u {
        return;
    }
    let base = s * (feather.steps + 1u);
    let dt = feather.step;
    var count = state & ~RUNNING;
    var running = true;
    for (var n = 0u; n < STEPS_PER_DISPATCH; n++) {
        if running {
            let last = points[base + count - 1u];
            let x = last.position;
            let k1 = last.velocity;
            let s2 = line_velocity(x + 0.5 * dt * k1);
            var ok = s2.w != 0.0;
            var k3 = vec3<f32>(0.0);
            var k4 = vec3<f32>(0.0);
            if ok {
                let s3 = line_velocity(x + 0.5 * dt * s2.xyz);
                ok = s3.w != 0.0;
                k3 = s3.xyz;
                if ok {
                    let s4 = line_velocity(x + dt * k3);
                    ok = s4.w != 0.0;
                    k4 = s4.xyz;
                }
            }
            var next_u = vec3<f32>(0.0);
            if ok {
                let next = x + dt / 6.0 * (k1 + 2.0 * s2.xyz + 2.0 * k3 + k4);
                let stored = line_store(base + count, next, f32(count) * dt);
                ok = stored.w != 0.0;
                if ok {
                    next_u = stored.xyz;
                    count++;
                }
            }
            running = ok && count < feather.steps + 1u && length(next_u) >= feather.stagnation_speed;
        }
    }
    lengths[s] = select(count, count | RUNNING, running);
}
