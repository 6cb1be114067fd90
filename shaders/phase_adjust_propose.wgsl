// Particle adjustment, step 1 (design note §2.11, A17): `plan` (one thread) writes the
// dispatch arguments, one thread per live particle, none when the SPH step was skipped or the
// adjustment is off, so a skipped step merges nothing; `clear` empties the slots; `propose`:
// each particle with w_i < 1 − 1e-6 picks one neighbour j (same material, alive, within the
// radius): the smallest w_j with w_i + w_j ≤ 1 (merge), else the largest w_j with
// |w_i − w_j| > threshold (redistribute); ties by the smaller index. It claims j with
// atomicMin(slot[j], i): the u32 minimum does not depend on the order, so runs agree.
//!include common/phase_adjust.wgsl

@group(0) @binding(0) var<uniform> adjust: AdjustParams;
// The SPH solver's StepState as words (STEP_STEPPING_WORD: 0 when the step was skipped).
@group(0) @binding(1) var<storage, read> step_state: array<u32>;
// The live particle count in the first word.
@group(0) @binding(2) var<storage, read> live: array<u32>;
@group(0) @binding(3) var<storage, read_write> args: array<u32>;
// cells[c] = end of cell c in the particles' order (the SPH step's grid).
@group(0) @binding(4) var<storage, read> cells: array<u32>;
@group(0) @binding(5) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> velocity: array<vec4<f32>>;
// slot[j]: the smallest proposer of j (ADJUST_NONE: none).
@group(0) @binding(7) var<storage, read_write> slot: array<atomic<u32>>;
// proposal[i]: the particle i proposed to (ADJUST_NONE: none).
@group(0) @binding(8) var<storage, read_write> proposal: array<u32>;

@compute @workgroup_size(1)
fn plan() {
    var n = live[0];
    if step_state[STEP_STEPPING_WORD] == 0u || adjust.enabled == 0u {
        n = 0u;
    }
    let groups = (n + ADJUST_WG - 1u) / ADJUST_WG;
    let x = min(groups, ADJUST_MAX_GROUPS);
    var y = 0u;
    if x > 0u {
        y = (groups + x - 1u) / x;
    }
    args[0] = x;
    args[1] = y;
    args[2] = select(0u, 1u, x > 0u);
}

@compute @workgroup_size(ADJUST_WG)
fn clear(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = adjust_thread(gid, groups);
    if i >= live[0] {
        return;
    }
    atomicStore(&slot[i], ADJUST_NONE);
    proposal[i] = ADJUST_NONE;
}

@compute @workgroup_size(ADJUST_WG)
fn propose(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = adjust_thread(gid, groups);
    if i >= live[0] {
        return;
    }
    let pi = position[i];
    let wi = pi.w;
    if wi <= 0.0 || wi >= ADJUST_FULL_WEIGHT {
        return;
    }
    let mi = adjust_material(velocity[i]);
    let dims = vec3<i32>(adjust.grid_dims);
    let c = clamp(vec3<i32>(floor((pi.xyz - adjust.grid_origin) / adjust.h)), vec3<i32>(0), dims - vec3<i32>(1));
    let r2 = adjust.radius * adjust.radius;
    // (w, index) of the best merge and redistribution partners so far.
    var merge_w = 3.0e38;
    var merge_j = ADJUST_NONE;
    var spread_w = -3.0e38;
    var spread_j = ADJUST_NONE;
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            for (var dx = -1; dx <= 1; dx++) {
                let q = c + vec3<i32>(dx, dy, dz);
                if any(q < vec3<i32>(0)) || any(q >= dims) {
                    continue;
                }
                let cell = u32(q.x) + adjust.grid_dims.x * (u32(q.y) + adjust.grid_dims.y * u32(q.z));
                var begin = 0u;
                if cell > 0u {
                    begin = cells[cell - 1u];
                }
                let end = cells[cell];
                for (var j = begin; j < end; j++) {
                    let pj = position[j];
                    let wj = pj.w;
                    if j == i || wj <= 0.0 || adjust_material(velocity[j]) != mi {
                        continue;
                    }
                    let d = pi.xyz - pj.xyz;
                    if dot(d, d) >= r2 {
                        continue;
                    }
                    if wi + wj <= 1.0 {
                        if wj < merge_w || (wj == merge_w && j < merge_j) {
                            merge_w = wj;
                            merge_j = j;
                        }
                    } else if abs(wi - wj) > adjust.threshold && (wj > spread_w || (wj == spread_w && j < spread_j)) {
                        spread_w = wj;
                        spread_j = j;
                    }
                }
            }
        }
    }
    var t = spread_j;
    if merge_j != ADJUST_NONE {
        t = merge_j;
    }
    if t != ADJUST_NONE {
        atomicMin(&slot[t], i);
    }
    proposal[i] = t;
}
