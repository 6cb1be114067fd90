// Volume ray casting, step 1 (Sec. 5.5.1): clear the grid counts and frame counters, then move
// every particle to view space with its normalised quantity and volume, and fit the depth
// range [near, far] to the particles' supports (atomic min / max).
//!include common/raycast.wgsl

@group(0) @binding(0) var<uniform> params: RaycastParams;
@group(0) @binding(1) var<storage, read_write> counters: FrameCounters;
@group(0) @binding(2) var<storage, read_write> cells: array<u32>;
@group(0) @binding(3) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> velocities: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> concentration: array<f32>;
@group(0) @binding(6) var<storage, read> temperature: array<f32>;
// xyz: view-space x, y and depth; w: the quantity mapped to [0, 1].
@group(0) @binding(7) var<storage, read_write> view_particles: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> view_volume: array<f32>;
// The solver's fields (ρ, p, q, A): the density quantity.
@group(0) @binding(9) var<storage, read> fields: array<vec4<f32>>;
// The live particle count in the first word (ParticleBuffers::live): a GPU pass may change it.
@group(0) @binding(10) var<storage, read> live: array<u32>;

@compute @workgroup_size(RC_WG)
fn clear(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * RC_WG;
    let n = params.bundles.x * params.bundles.y * params.max_depth_cells + 1u;
    if i < n {
        cells[i] = 0u;
    }
    if i == 0u {
        atomicStore(&counters.depth_min, 0x7f7fffffu);
        atomicStore(&counters.depth_max, 0u);
        atomicStore(&counters.pairs, 0u);
        atomicStore(&counters.bundle_samples, 0u);
        atomicStore(&counters.particle_reads, 0u);
        atomicStore(&counters.march_unfinished, 0u);
        atomicStore(&counters.march_dispatches, 0u);
    }
}

fn quantity(i: u32) -> f32 {
    switch params.quantity {
        case 0u: { return concentration[i]; }
        case 1u: { return temperature[i]; }
        case 2u: { return length(velocities[i].xyz); }
        case 3u: { return f32(bitcast<u32>(velocities[i].w)); }
        // Without a solver the fields buffer holds one entry (1000 kg/m³).
        default: { return fields[min(i, arrayLength(&fields) - 1u)].x; }
    }
}

@compute @workgroup_size(RC_WG)
fn prepare(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * RC_WG;
    if i >= live[0] {
        return;
    }
    let p = positions[i];
    let v = params.view * vec4<f32>(p.xyz, 1.0);
    let depth = -v.z;
    let q = clamp((quantity(i) - params.range_min) * params.range_scale, 0.0, 1.0);
    view_particles[i] = vec4<f32>(v.x, v.y, depth, q);
    // Relative volumes suffice: Eq. 3.12 divides by Σ V_j W. A particle's volume scales with its
    // mass weight.
    view_volume[i] = p.w;
    let h = params.grid_h;
    if depth + h > params.near_clip {
        atomicMin(&counters.depth_min, bitcast<u32>(max(depth - h, params.near_clip)));
        atomicMax(&counters.depth_max, bitcast<u32>(depth + h));
    }
}
