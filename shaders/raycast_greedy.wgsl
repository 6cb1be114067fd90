// Volume ray casting, adaptive step 2 (Alg. 5.1 lines 14–16, Sec. 5.3.4, 5.4.3): one thread per
// ray bundle chooses, back to front, the fastest rendering of each cell (a level up to l_max,
// or a super-pixel) that keeps the bundle's error bound below E_I. A changed cell c changes a
// pixel by at most T⊤(front) · (w(I_c) + w(T_c) · I⊤(behind)), with T⊤ of the cells in front at
// level 0 (front cells are checked again when their turn comes, with what is behind them) and
// I⊤ behind at the chosen levels, background included; the relaxed estimate leaves out E_relax
// of the level-0 width. Without greedy, every cell takes its l_max. CPU twin: `choose_levels`
// in src/render/raycast/greedy.rs.
//!include common/raycast.wgsl

@group(0) @binding(0) var<uniform> params: RaycastParams;
@group(0) @binding(1) var<storage, read> frame: FrameInfo;
@group(0) @binding(2) var<storage, read> compact: array<u32>;
@group(0) @binding(3) var<storage, read> cell_bounds: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> cell_info: array<u32>;
// The choice per analysed cell (a level, or RC_SUPER_PIXEL); during the pass it first holds
// the upper transparency in front of each cell (as f32 bits).
@group(0) @binding(5) var<storage, read_write> cell_choice: array<u32>;

// SAMPLES = D_z comes from the prelude.
const LEVELS: u32 = firstTrailingBit(SAMPLES) + 1u;

fn lo_of(idx: u32, l: u32) -> vec4<f32> {
    return cell_bounds[2u * (idx * LEVELS + l)];
}

fn hi_of(idx: u32, l: u32) -> vec4<f32> {
    return cell_bounds[2u * (idx * LEVELS + l) + 1u];
}

@compute @workgroup_size(RC_WG)
fn greedy(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let b = gid.x + gid.y * groups.x * RC_WG;
    if b >= params.bundles.x * params.bundles.y {
        return;
    }
    let f = frame;
    let capacity = arrayLength(&cell_info);
    let first = compact[b * f.depth_cells];
    // Cells past the capacity of the analysis buffers are rendered at full rate; the bundle's
    // choices stop before them.
    let last = min(compact[(b + 1u) * f.depth_cells], capacity);
    if first >= last {
        return;
    }
    let full_rate_tail = compact[(b + 1u) * f.depth_cells] > capacity;
    var t_front = 1.0;
    // Loop bound (one thread per bundle): its cells M_z here, and M_z × (log2 D_z + 3) below,
    // at most 4096 × 9 = 36 864 with render.volume.max_depth_cells ≤ 4096 and D_z ≤ 32: within
    // llvmpipe's 65 535 iterations per invocation.
    for (var idx = first; idx < last; idx++) {
        cell_choice[idx] = bitcast<u32>(t_front);
        t_front *= hi_of(idx, 0u).a;
    }
    let bg = params.background;
    let relax = params.relax;
    let greedy_on = (params.flags & RC_GREEDY) != 0u;
    let sp_on = (params.flags & RC_SUPER_PIXELS) != 0u;
    var back_hi = bg;
    var back_error = vec3<f32>(0.0);
    if full_rate_tail {
        // Unknown cells behind: assume full radiance behind and stop adapting this bundle.
        back_hi = vec3<f32>(1e30);
    }
    for (var i = last; i > first; i--) {
        let idx = i - 1u;
        let front = bitcast<f32>(cell_choice[idx]);
        let l_max = cell_info[idx] & 0xffu;
        let lo0 = lo_of(idx, 0u);
        let hi0 = hi_of(idx, 0u);
        var pick = 0u;
        var pick_error = vec3<f32>(0.0);
        var pick_hi = hi0;
        // Levels 1 … l_max with the relaxed estimate, then the super-pixel (strict level-0
        // width, halved: the mean is within half of it of every ray).
        var count = l_max;
        if sp_on {
            count += 1u;
        }
        for (var n = 1u; n <= count; n++) {
            var lo: vec4<f32>;
            var hi: vec4<f32>;
            var scale = 1.0;
            var relaxed = true;
            var choice = n;
            if n > l_max {
                lo = lo0;
                hi = hi0;
                scale = 0.5;
                relaxed = false;
                choice = RC_SUPER_PIXEL;
            } else {
                lo = lo_of(idx, n);
                hi = hi_of(idx, n);
            }
            var wi = hi.rgb - lo.rgb;
            var wt = hi.a - lo.a;
            if relaxed {
                wi = max(wi - relax * (hi0.rgb - lo0.rgb), vec3<f32>(0.0));
                wt = max(wt - relax * (hi0.a - lo0.a), 0.0);
            }
            let own = scale * (wi + wt * back_hi);
            let total = front * (own + hi.a * back_error);
            let ok = max(total.x, max(total.y, total.z)) < params.error_tolerance;
            if (greedy_on && ok) || (!greedy_on && n == l_max) {
                pick = choice;
                pick_error = own;
                pick_hi = hi;
            }
        }
        cell_choice[idx] = pick;
        back_error = pick_error + pick_hi.a * back_error;
        back_hi = pick_hi.rgb + pick_hi.a * back_hi;
    }
}
