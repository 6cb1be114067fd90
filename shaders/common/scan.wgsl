// Exclusive prefix sum of a u32 array, in place, in blocks of 512 (256 threads × 2):
// `block_totals` sums each block, `scan_totals` (one workgroup) turns the totals into block
// offsets, `scan_blocks` scans each block and adds its offset. Integer sums, so the result
// does not depend on the order in which threads run. A pass that includes this declares
// `data` and `block_sums` (read_write u32 arrays) and `scan_len()` and `scan_block_count()`.

// SCAN_BLOCK and SCAN_THREADS = SCAN_BLOCK / 2 come from the prelude.
var<workgroup> sh: array<u32, SCAN_THREADS>;

// Inclusive Hillis–Steele scan of sh[0..256); returns thread t's inclusive prefix.
fn scan_shared(t: u32, value: u32) -> u32 {
    sh[t] = value;
    workgroupBarrier();
    for (var o = 1u; o < SCAN_THREADS; o = o * 2u) {
        var v = 0u;
        if t >= o {
            v = sh[t - o];
        }
        workgroupBarrier();
        sh[t] = sh[t] + v;
        workgroupBarrier();
    }
    return sh[t];
}

fn load(i: u32) -> u32 {
    if i < scan_len() {
        return data[i];
    }
    return 0u;
}

@compute @workgroup_size(256)
fn block_totals(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) t: u32) {
    let base = wid.x * SCAN_BLOCK + 2u * t;
    let total = scan_shared(t, load(base) + load(base + 1u));
    if t == SCAN_THREADS - 1u {
        block_sums[wid.x] = total;
    }
}

@compute @workgroup_size(256)
fn scan_totals(@builtin(local_invocation_index) t: u32) {
    var carry = 0u;
    let chunks = (scan_block_count() + SCAN_THREADS - 1u) / SCAN_THREADS;
    for (var k = 0u; k < chunks; k = k + 1u) {
        let i = k * SCAN_THREADS + t;
        var v = 0u;
        if i < scan_block_count() {
            v = block_sums[i];
        }
        let inclusive = scan_shared(t, v);
        let chunk_total = sh[SCAN_THREADS - 1u];
        if i < scan_block_count() {
            block_sums[i] = carry + inclusive - v;
        }
        carry = carry + chunk_total;
        workgroupBarrier();
    }
}

@compute @workgroup_size(256)
fn scan_blocks(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) t: u32) {
    let base = wid.x * SCAN_BLOCK + 2u * t;
    let a = load(base);
    let b = load(base + 1u);
    let inclusive = scan_shared(t, a + b);
    let offset = block_sums[wid.x] + inclusive - a - b;
    if base < scan_len() {
        data[base] = offset;
    }
    if base + 1u < scan_len() {
        data[base + 1u] = offset + a;
    }
}
