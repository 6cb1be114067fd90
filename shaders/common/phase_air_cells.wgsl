// Particle evaporation's stencil (Sec. 4.4.3): a particle gives its vapour to, and reads p_c
// from, the air cells of its trilinear stencil only. A liquid cell's vapour is neither advected
// nor diffused (Alg. 4.1 l. 9-10 move air cells), so vapour put there would stay and saturate
// the drop's own cells: a drop on a hot plate stopped evaporating after 0.25 s. Inlet cells are
// rewritten every step, solid ones hold no air. Functions only; the including pass declares
// `air_kind: array<u32>` per cell. CPU twin: CellStencil::restricted in src/phase/exchange.rs.

// The sum of st's weights over its corners that are air cells (0: none).
fn phase_air_sum(g: AirGrid, st: PhaseStencil) -> f32 {
    var sum = 0.0;
    for (var n = 0u; n < 8u; n++) {
        let o = phase_corner(n);
        let w = phase_corner_weight(st, o);
        let c = phase_corner_cell(g, st, o);
        if w > 0.0 && c >= 0 && air_kind[c] == CELL_AIR {
            sum += w;
        }
    }
    return sum;
}

// st with its weights renormalised over its air cells (phase_weight_for then gives alpha_ic
// for an air cell; the caller skips the other kinds).
fn phase_air_stencil(g: AirGrid, x: vec3<f32>) -> PhaseStencil {
    var st = phase_stencil(g, x);
    st.sum = phase_air_sum(g, st);
    return st;
}
