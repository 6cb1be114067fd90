// Particle adjustment, step 2 (design note §2.11): the pair (i, proposal[i]) is accepted iff i
// won the partner's slot, the partner proposed nobody (or proposed i and i is the smaller
// index: one of a mutual pair), and nobody but the partner proposed i. So every particle is
// in at most one operation, and the apply pass needs no atomics.
//!include common/phase_adjust.wgsl

@group(0) @binding(0) var<storage, read> live: array<u32>;
@group(0) @binding(1) var<storage, read> slot: array<u32>;
@group(0) @binding(2) var<storage, read> proposal: array<u32>;
// accepted[i]: the partner of i's accepted operation (ADJUST_NONE: none).
@group(0) @binding(3) var<storage, read_write> accepted: array<u32>;

@compute @workgroup_size(ADJUST_WG)
fn accept(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = adjust_thread(gid, groups);
    if i >= live[0] {
        return;
    }
    let j = proposal[i];
    var ok = j != ADJUST_NONE;
    if ok {
        let back = proposal[j];
        let si = slot[i];
        ok = slot[j] == i && (back == ADJUST_NONE || (back == i && i < j)) && (si == ADJUST_NONE || si == j);
    }
    accepted[i] = select(ADJUST_NONE, j, ok);
}
