// Particle condensation, step 1 of 4 (Sec. 4.4.3, design note §2.9, A14, A15): per Poisson
// seed, the mass M of its footprint (the texels whose nearest seed it is), whether any of them
// was touched by liquid within the wetting time, and whether a liquid particle lies within
// the contact radius of the seed. A seed emits when M >= emit_weight m0 and neither holds;
// the particle gets w = min(M / m0, 1) and the footprint's mass-weighted temperature. Writes
// the decision per seed and a 0/1 flag the scan turns into slots. A skipped SPH step
// (StepState.stepping = 0) emits nothing.
//!include common/sph.wgsl
//!include common/phase_emit.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<uniform> emit: EmitParams;
@group(0) @binding(2) var<storage, read> state: StepState;
// Seed positions (xyz: one particle radius off the wall; w unused).
@group(0) @binding(3) var<storage, read> seeds: array<vec4<f32>>;
// Footprints: seed_texels[seed_start[s] .. seed_start[s + 1]].
@group(0) @binding(4) var<storage, read> seed_start: array<u32>;
@group(0) @binding(5) var<storage, read> seed_texels: array<u32>;
@group(0) @binding(6) var<storage, read> texel_mass: array<f32>;
@group(0) @binding(7) var<storage, read> texel_temperature: array<f32>;
// Time of the last liquid contact per texel [s] (very negative: never).
@group(0) @binding(8) var<storage, read> texel_contact: array<f32>;
// The SPH neighbour grid of this step: cells[c] = end of cell c in the sorted order.
@group(0) @binding(9) var<storage, read> cells: array<u32>;
@group(0) @binding(10) var<storage, read> sorted_position: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read_write> decision: array<vec4<f32>>;
// 0/1 per seed, scanned in place into slots by phase_emit_scan.
@group(0) @binding(12) var<storage, read_write> slots: array<u32>;

//!include common/sph_grid.wgsl
//!include common/phase_liquid_near.wgsl

@compute @workgroup_size(WG)
fn select_seeds(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let s = linear_id(gid, groups);
    if s >= emit.seed_count {
        return;
    }
    var d = vec4<f32>(0.0, 1.0, 0.0, 0.0);
    let now = state.time;
    var mass = 0.0;
    var heat = 0.0;
    var touched = false;
    for (var k = seed_start[s]; k < seed_start[s + 1u]; k++) {
        let t = seed_texels[k];
        mass += texel_mass[t];
        heat += texel_mass[t] * texel_temperature[t];
        touched = touched || (now - texel_contact[t] < emit.wetting_time);
    }
    let wants = state.stepping != 0u && mass > 0.0 && mass >= emit.emit_weight * emit.particle_mass
        && !touched && !phase_liquid_near(seeds[s].xyz, emit.contact_radius);
    if wants {
        // Below a full particle the footprint gives all it holds (keep = 0 exactly).
        if mass >= emit.particle_mass {
            d = vec4<f32>(1.0, 1.0 - emit.particle_mass / mass, heat / mass, 1.0);
        } else {
            d = vec4<f32>(mass / emit.particle_mass, 0.0, heat / mass, 1.0);
        }
    }
    decision[s] = d;
    slots[s] = select(0u, 1u, wants);
}
