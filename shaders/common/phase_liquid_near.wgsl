// Whether a live liquid particle lies within radius r (< h) of x, over the 27 SPH cells around
// it: the wetting history's contact (phase_texel_contact) and emission's "no liquid near the
// seed" (phase_emit_select). Functions only; the including pass declares `params: SimParams`,
// `cells` (common/sph_grid.wgsl) and `sorted_position: array<vec4<f32>>` (this step's sorted
// positions, w the mass weight: w <= 0 is dead).
fn phase_liquid_near(x: vec3<f32>, r: f32) -> bool {
    let c = cell_of(x);
    let r2 = r * r;
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            let row = fluid_row(c, dy, dz);
            for (var j = row.x; j < row.y; j++) {
                let p = sorted_position[j];
                let d = x - p.xyz;
                if p.w > 0.0 && dot(d, d) < r2 {
                    return true;
                }
            }
        }
    }
    return false;
}
