// Number density n_i = Σ_j v_j W_ij + Σ_b V_b W_ib (Eq. 3.10, boundary volumes after Akinci et
// al. 2012) and density ρ_i = ρ0 n_i, so the dynamic volume is V_i = w_i v / n_i (Eq. 3.11).
// Writes fields = (ρ, p = 0, ·, ·).
//!include common/kernels.wgsl
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> cells: array<u32>;
@group(0) @binding(2) var<storage, read> boundary_cells: array<u32>;
@group(0) @binding(3) var<storage, read> boundary: array<vec2<u32>>;
@group(0) @binding(4) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> velocity: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> fields: array<vec4<f32>>;
// Boundary volumes V_b (Akinci et al. 2012), beside the packed positions.
@group(0) @binding(7) var<storage, read> boundary_volume: array<f32>;
// The live particle count (first word of ParticleBuffers::live): the bound of this pass.
@group(0) @binding(8) var<storage, read> live: array<u32>;

//!include common/sph_grid.wgsl
//!include common/sph_boundary_grid.wgsl

@compute @workgroup_size(WG)
fn density(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = linear_id(gid, groups);
    if i >= live[0] {
        return;
    }
    let h = params.h;
    let xi = position[i].xyz;
    let c = cell_of(xi);
    var n = 0.0;
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            let r = fluid_row_near(xi, c, dy, dz);
            for (var j = r.x; j < r.y; j++) {
                let d = xi - position[j].xyz;
                n += position[j].w * params.rest_volume * w_poly6(dot(d, d), h);
            }
            let rb = boundary_row_near(xi, c, dy, dz);
            for (var b = rb.x; b < rb.y; b++) {
                let d = xi - boundary_position(b);
                n += boundary_volume[b] * w_poly6(dot(d, d), h);
            }
        }
    }
    let m = bitcast<u32>(velocity[i].w);
    fields[i] = vec4<f32>(params.materials[m].rest_density * n, 0.0, 0.0, 0.0);
}
