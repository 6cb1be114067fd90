// Per-particle helpers of the passes that run after sph_density.wgsl. A pass that includes this
// declares `params`, `position` and `velocity` (cell-ordered state, material in velocity.w) and
// `fields` (density in x).

fn material_of(j: u32) -> u32 {
    return bitcast<u32>(velocity[j].w);
}

// Dynamic volume V_j = w_j v ρ0_j / ρ_j = w_j v / n_j (Eq. 3.11).
fn volume(j: u32) -> f32 {
    let m = material_of(j);
    return position[j].w * params.rest_volume * params.materials[m].rest_density / fields[j].x;
}
