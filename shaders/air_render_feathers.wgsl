// Stream feathers through the air (feathers.flux = "air"): every seed of the planar grid
// traced by classic RK4 through the air grid's face velocities, trilinear per component
// (common/air_sample.wgsl), into the line buffers of feathers_trace.wgsl, whose `finish`
// appends the draw lists. The air carries no concentration: c = 1, j = u. A line ends where
// it leaves the grid box or enters a solid cell, or where it stagnates. CPU reference:
// feathers::flux::trace_air.
//!include common/feathers_line.wgsl
//!include common/air_sample.wgsl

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

// common/feathers_line.wgsl's hooks: the air's velocity where the air is.
fn line_velocity(x: vec3<f32>) -> vec4<f32> {
    if !air_holds(x) {
        return vec4<f32>(0.0);
    }
    return vec4<f32>(air_velocity_at(x), 1.0);
}

fn line_store(slot: u32, x: vec3<f32>, time: f32) -> vec4<f32> {
    let u = line_velocity(x);
    if u.w != 0.0 {
        store(slot, x, u.xyz, time);
    }
    return u;
}

// The first point of every line (the seed, if the air holds it).
@compute @workgroup_size(AIR_WG)
fn seed(@builtin(global_invocation_id) gid: vec3<u32>) {
    seed_line(gid.x);
}

// Up to STEPS_PER_DISPATCH RK4 steps of every running line.
@compute @workgroup_size(AIR_WG)
fn advance(@builtin(global_invocation_id) gid: vec3<u32>) {
    advance_line(gid.x);
}
