// Particle condensation, films -> particles (Sec. 4.4.3; src/phase/emit.rs is the f64 twin):
// the types the phase_emit_* passes share. Types only.

// Kept in sync with EmitParamsGpu in src/phase/gpu/emit.rs.
struct EmitParams {
    // m0 = rho0 v of a full particle [kg].
    particle_mass: f32,
    // A footprint emits once it holds emit_weight * m0.
    emit_weight: f32,
    // Seconds a touched texel blocks its seed.
    wetting_time: f32,
    // No emission with a liquid particle closer than this to the seed [m].
    contact_radius: f32,
    seed_count: u32,
    texel_count: u32,
    // Material index of the emitted particles.
    material: u32,
    // Blocks of the scan over the seeds (SCAN_BLOCK each).
    scan_blocks: u32,
}

// Per seed, what select decided: x weight w, y the share of its texels' mass they keep,
// z temperature, w 1 when the seed wants to emit (before the room check).
// (A plain vec4<f32> array: no struct needed.)
