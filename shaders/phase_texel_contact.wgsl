// Wetting history (Sec. 4.2.3, 4.4.3; design note §2.10, A15): per texel, whether a live liquid
// particle lies within the contact radius (one particle spacing) of x_t. A touched texel's
// last contact time becomes the step's time; wetted[t] = 1 while the last contact is younger
// than the wetting time: Alg. 4.2 gives such texels no condensate (C_t = 0) and their seeds
// emit nothing (phase_emit_select reads texel_contact). The particles are this step's sorted
// positions, the order cells[] indexes. A gather per texel: deterministic; a skipped SPH step
// (StepState.stepping = 0) changes nothing. Twin: crate::phase::contact.
//!include common/sph.wgsl

// Kept in sync with ContactParamsGpu in src/phase/gpu/contact.rs.
struct ContactParams {
    texel_count: u32,
    // A liquid particle closer than this touches the texel [m].
    radius: f32,
    // Seconds a touched texel stays wetted.
    wetting_time: f32,
    _pad0: u32,
}

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<uniform> contact: ContactParams;
@group(0) @binding(2) var<storage, read> state: StepState;
// (x, y, z, A_t) per texel.
@group(0) @binding(3) var<storage, read> texel_position: array<vec4<f32>>;
// The SPH neighbour grid of this step: cells[c] = end of cell c in the sorted order.
@group(0) @binding(4) var<storage, read> cells: array<u32>;
@group(0) @binding(5) var<storage, read> sorted_position: array<vec4<f32>>;
// Time of the last liquid contact per texel [s] (-1e30: never).
@group(0) @binding(6) var<storage, read_write> texel_contact: array<f32>;
// 1 while the texel is wetted.
@group(0) @binding(7) var<storage, read_write> texel_wetted: array<u32>;

//!include common/sph_grid.wgsl
//!include common/phase_liquid_near.wgsl

@compute @workgroup_size(WG)
fn texel_contact_main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let t = linear_id(gid, groups);
    if t >= contact.texel_count || state.stepping == 0u {
        return;
    }
    let now = state.time;
    var last = texel_contact[t];
    if phase_liquid_near(texel_position[t].xyz, contact.radius) {
        last = now;
        texel_contact[t] = now;
    }
    texel_wetted[t] = select(0u, 1u, now - last < contact.wetting_time);
}
