// Stream feathers through the air (feathers.flux = "air"): every seed of the planar grid
// traced by classic RK4 through the air grid's face velocities, trilinear per component
// (common/air_sample.wgsl), into the line buffers of feathers_trace.wgsl, whose `finish`
// appends the draw lists. The air carries no concentration: c = 1, j = u. A line ends where
// it leaves the grid box or enters a solid cell, or where it stagnates. CPU reference:
// feathers::flux::trace_air.
//!include common/feathers.wgsl
//!include common/air_sample.wgsl

// Kept in sync with TraceParams in src/feathers/gpu_types.rs (feathers_trace.wgsl's).
struct TraceParams {
    seed_center: vec3<f32>,
    seed_count: u32,
    seed_u: vec3<f32>,
    resolution_x: u32,
    seed_v: vec3<f32>,
    resolution_y: u32,
    step: f32,
    steps: u32,
    kind: u32,
    max_diffusive_speed: f32,
    stagnation_speed: f32,
    min_coverage: f32,
    _pad0: f32,
    _pad1: f32,
}

@group(0) @binding(0) var<uniform> feather: TraceParams;
@group(0) @binding(1) var<uniform> air_grid: AirGrid;
@group(0) @binding(2) var<storage, read> air_kind: array<u32>;
@group(0) @binding(3) var<storage, read> air_velocity_x: array<f32>;
@group(0) @binding(4) var<storage, read> air_velocity_y: array<f32>;
@group(0) @binding(5) var<storage, read> air_velocity_z: array<f32>;
@group(0) @binding(6) var<storage, read_write> points: array<StreamVertex>;
@group(0) @binding(7) var<storage, read_write> lengths: array<u32>;
// Declared for common/air_sample.wgsl's cell sampling, which these entry points never call.
@group(0) @binding(8) var<storage, read> air_temperature: array<f32>;
@group(0) @binding(9) var<storage, read> air_vapour: array<f32>;

// RK4 steps per `advance` dispatch (feathers::gpu::STEPS_PER_DISPATCH; llvmpipe's loop limit).
const AIR_RS_STEPS_PER_DISPATCH: u32 = 4u;
// lengths[s] holds the points written, with this bit while the line still runs (as in
// feathers_trace.wgsl, whose `finish` clears it).
const AIR_RS_RUNNING: u32 = 0x80000000u;

fn seed_position(s: u32) -> vec3<f32> {
    let i = s % feather.resolution_x;
    let j = s / feather.resolution_x;
    let a = (f32(i) + 0.5) / f32(feather.resolution_x) - 0.5;
    let b = (f32(j) + 0.5) / f32(feather.resolution_y) - 0.5;
    return feather.seed_center + a * feather.seed_u + b * feather.seed_v;
}

fn store(slot: u32, x: vec3<f32>, u: vec3<f32>, time: f32) {
    var p: StreamVertex;
    p.position = x;
    p.concentration = 1.0;
    p.velocity = u;
    p.time = time;
    p.advective = u;
    p._pad0 = 0.0;
    p.diffusive = vec3<f32>(0.0);
    p._pad1 = 0.0;
    points[slot] = p;
}

// The first point of every line (the seed, if the air holds it).
@compute @workgroup_size(AIR_WG)
fn seed(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = gid.x;
    if s >= feather.seed_count {
        return;
    }
    let x = seed_position(s);
    var count = 0u;
    if air_holds(x) {
        let u = air_velocity_at(x);
        store(s * (feather.steps + 1u), x, u, 0.0);
        count = 1u;
        if length(u) >= feather.stagnation_speed && feather.steps > 0u {
            count |= AIR_RS_RUNNING;
        }
    }
    lengths[s] = count;
}

// Up to AIR_RS_STEPS_PER_DISPATCH RK4 steps of every running line (feathers_trace.wgsl's
// `advance` with the air's velocity).
@compute @workgroup_size(AIR_WG)
fn advance(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = gid.x;
    if s >= feather.seed_count {
        return;
    }
    let state = lengths[s];
    if (state & AIR_RS_RUNNING) == 0u {
        return;
    }
    let base = s * (feather.steps + 1u);
    let dt = feather.step;
    var count = state & ~AIR_RS_RUNNING;
    var running = true;
    for (var n = 0u; n < AIR_RS_STEPS_PER_DISPATCH; n++) {
        if running {
            let last = points[base + count - 1u];
            let x = last.position;
            let k1 = last.velocity;
            let x2 = x + 0.5 * dt * k1;
            var ok = air_holds(x2);
            var next_u = vec3<f32>(0.0);
            if ok {
                let k2 = air_velocity_at(x2);
                let x3 = x + 0.5 * dt * k2;
                ok = air_holds(x3);
                if ok {
                    let k3 = air_velocity_at(x3);
                    let x4 = x + dt * k3;
                    ok = air_holds(x4);
                    if ok {
                        let k4 = air_velocity_at(x4);
                        let next = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                        ok = air_holds(next);
                        if ok {
                            next_u = air_velocity_at(next);
                            store(base + count, next, next_u, f32(count) * dt);
                            count++;
                        }
                    }
                }
            }
            running = ok && count < feather.steps + 1u && length(next_u) >= feather.stagnation_speed;
        }
    }
    lengths[s] = select(count, count | AIR_RS_RUNNING, running);
}
