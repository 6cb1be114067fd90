// Types and indexing of the pressure solve (src/air/pressure/gpu.rs): preconditioned CG with a
// GPU-side stop and a multigrid V-cycle as preconditioner (src/air/pressure/multigrid.rs).

// The solve's bookkeeping, kept in sync with CgStateGpu in src/air/pressure/gpu.rs. Cleared
// to zero before every solve; the lead reads it back once per frame for the report.
struct AirCgState {
    // CG iterations run.
    iteration: u32,
    // 1 once the solve stopped (converged, out of iterations, or nothing to solve): the
    // control passes then zero the remaining indirect dispatches.
    done: u32,
    // 1 when it stopped at ||r|| <= tol ||b||.
    converged: u32,
    // 1 when no air cell touches an open face (A singular: mean removal).
    singular: u32,
    // Air cells with a free face (f32: exact below 2^24 cells).
    solvable: f32,
    rhs_mean: f32,
    phi_mean: f32,
    // b.b, r.r, r.z and the CG scalars.
    bb: f32,
    rr: f32,
    rz: f32,
    alpha: f32,
    beta: f32,
    relative_residual: f32,
    // The iterations recorded into this solve's command buffer (a copy of the config's).
    recorded: u32,
    _pad0: u32,
    _pad1: u32,
}

// Kept in sync with CgConfigGpu in src/air/pressure/gpu.rs.
struct AirCgConfig {
    // Iterations recorded per solve (the CPU's policy; at most params.pressure_max_iterations
    // of them run).
    recorded: u32,
    // Workgroups of a finest-level dispatch, one partial sum each.
    partial_count: u32,
    // Multigrid levels (indirect argument blocks to zero on stop).
    level_count: u32,
    _pad0: u32,
}

// One multigrid level, kept in sync with MgLevelGpu in src/air/pressure/gpu.rs. For the
// transfer passes `fine_*` describe the next finer level; on the finest level they repeat
// `dims`.
struct AirMgLevel {
    dims: vec3<u32>,
    cell_count: u32,
    fine_dims: vec3<u32>,
    fine_count: u32,
}

// The cell (or face) a thread handles: dispatches are split into rows of at most 65535
// workgroups (src/air/pressure/gpu.rs, groups()).
fn air_cg_group(wg: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return wg.x + wg.y * nwg.x;
}

fn air_cg_thread(wg: vec3<u32>, nwg: vec3<u32>, t: u32) -> u32 {
    return air_cg_group(wg, nwg) * AIR_WG + t;
}

fn air_mg_index(d: vec3<u32>, c: vec3<u32>) -> u32 {
    return c.x + d.x * (c.y + d.y * c.z);
}

fn air_mg_coords(d: vec3<u32>, i: u32) -> vec3<u32> {
    return vec3<u32>(i % d.x, (i / d.x) % d.y, i / (d.x * d.y));
}

// Red (0) or black (1) of a cell of the Gauss-Seidel smoother.
fn air_mg_colour(c: vec3<u32>) -> u32 {
    return (c.x + c.y + c.z) % 2u;
}
