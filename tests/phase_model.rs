//! The evaporation / condensation model (ch. 4 Sec. 4.1.2, 4.4.1; design note §3.1 F1–F3):
//! Eq. 4.4/4.5 against the design note's table and steam tables, the WGSL twin
//! (`shaders/common/phase.wgsl`) through a tiny compute kernel against the f64 code, and the
//! split of Eq. 4.6 into Eq. 4.10/4.11.

use sphlux::air::humidity::{saturation_density, saturation_pressure, vapour_pressure, KELVIN};
use sphlux::gpu::pass::{storage_read, storage_rw};
use sphlux::gpu::{read_buffer, GpuContext, Shader};
use sphlux::phase::model::{condensation_rate, evaporation_rate, surface_rate};
use sphlux::phase::PhaseParams;
use wgpu::util::DeviceExt;

#[test]
fn f1_magnus_matches_the_design_notes_values() {
    // Design note §1.2 (computed there, not by this code).
    for (t, want) in [(0.0, 611.2), (20.0, 2332.6), (100.0, 103845.0)] {
        let got = saturation_pressure(t);
        assert!(
            (got / want - 1.0).abs() < 1e-4,
            "p_sat({t} °C) = {got} Pa, note {want}"
        );
    }
    // At 0 °C the formula is its constant, exactly.
    assert!((saturation_pressure(0.0) / 611.2 - 1.0).abs() < 1e-12);
}

#[test]
fn f2_ideal_gas_saturation_density() {
    // 17.24 g/m³ (design note) vs the steam tables' 17.3 g/m³ at 20 °C: within 0.5 %.
    let rho = saturation_density(20.0) * 1e3;
    assert!(
        (rho / 17.24 - 1.0).abs() < 1e-3,
        "ρ_sat(20 °C) = {rho} g/m³"
    );
    assert!(
        (rho / 17.3 - 1.0).abs() < 5e-3,
        "ρ_sat(20 °C) = {rho} g/m³ vs 17.3"
    );
    // p ∝ T_K at fixed ρ (Eq. 4.4 with kelvin, A1).
    let (p1, p2) = (vapour_pressure(0.01, 20.0), vapour_pressure(0.01, 80.0));
    assert!((p2 / p1 - (80.0 + KELVIN) / (20.0 + KELVIN)).abs() < 1e-12);
}

#[test]
fn f3_the_split_is_exclusive_and_b_free_on_condensation() {
    let p = PhaseParams {
        exaggeration: 1e3,
        ..Default::default()
    };
    let mut checked = 0;
    for &t in &[-10.0, 4.0, 20.0, 60.0, 100.0] {
        let ps = saturation_pressure(t);
        for &frac in &[0.0, 0.3, 0.99, 1.0, 1.01, 1.5] {
            let pc = frac * ps;
            for &speed in &[0.0, 0.5, 3.0] {
                for &area in &[1e-4, 4e-4] {
                    let e = evaporation_rate(&p, area, speed, t, pc);
                    let c = condensation_rate(&p, area, t, pc);
                    assert!(e >= 0.0 && c >= 0.0);
                    assert_eq!(e * c, 0.0, "eva·cond at {t} °C, p_c/p_sat {frac}");
                    if frac == 1.0 {
                        assert_eq!((e, c), (0.0, 0.0));
                    }
                    // Condensation does not depend on the speed (b = 0, Eq. 4.11).
                    if frac > 1.0 {
                        let want = area * p.a_eff() * (pc - ps);
                        assert!((c / want - 1.0).abs() < 1e-12);
                    }
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 180);
    // Evaporation linear in A and in the speed: r(A, v) = A (a + b v) Δp.
    let (t, pc) = (30.0, 1000.0);
    let dp = saturation_pressure(t) - pc;
    let r = |a: f64, v: f64| evaporation_rate(&p, a, v, t, pc);
    assert!((r(2e-4, 0.0) / r(1e-4, 0.0) - 2.0).abs() < 1e-12);
    let slope = (r(1e-4, 2.0) - r(1e-4, 1.0)) / 1e-4;
    assert!((slope / (p.b_eff() * dp) - 1.0).abs() < 1e-9);
    assert!((r(1e-4, 3.0) - r(1e-4, 0.0) - 3.0 * (r(1e-4, 1.0) - r(1e-4, 0.0))).abs() < 1e-20);
    assert!((surface_rate(&p, 1e-4, 0.0, t, pc) / (1e-4 * p.a_eff() * dp) - 1.0).abs() < 1e-12);
}

/// The WGSL twins through one tiny kernel: per input (T, ρ, p_c, speed) the outputs
/// (p_sat(T), p(ρ, T), eva, cond).
const PROBE: &str = r#"
//!include common/phase.wgsl
@group(0) @binding(0) var<storage, read> inputs: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> outputs: array<vec4<f32>>;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&inputs) {
        return;
    }
    let q = inputs[i];
    outputs[i] = vec4<f32>(
        phase_saturation_pressure(q.x),
        phase_vapour_pressure(q.y, q.x),
        phase_evaporation_rate(A, B, AREA, q.w, q.x, q.z),
        phase_condensation_rate(A, AREA, q.x, q.z),
    );
}
"#;

const A: f64 = 2.7e-5;
const B: f64 = 2.4e-5;
const AREA: f64 = 1e-4;

#[test]
fn f1_wgsl_twin_matches_f64_over_minus_20_to_150_celsius() {
    let ctx = GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let prelude =
        format!("const A: f32 = {A:e};\nconst B: f32 = {B:e};\nconst AREA: f32 = {AREA:e};\n");
    let src = sphlux::gpu::shaders::compose_with(
        "phase_probe.wgsl",
        &format!("{prelude}{PROBE}"),
        &[],
        &|p: &str| std::fs::read_to_string(root.join(p)).ok(),
    )
    .unwrap();
    let shader = Shader::from_source(&ctx, "phase_probe.wgsl", src).unwrap();
    // T from -20 to 150 °C in 0.5 K; ρ from T; p_c 0.5 p_sat or 1.5 p_sat; speed 0 or 1.
    let inputs: Vec<[f32; 4]> = (0..=340)
        .map(|k| {
            let t = -20.0 + 0.5 * k as f64;
            let frac = if k % 2 == 0 { 0.5 } else { 1.5 };
            [
                t as f32,
                (saturation_density(t) * 0.7) as f32,
                (frac * saturation_pressure(t)) as f32,
                (k % 3) as f32,
            ]
        })
        .collect();
    let n = inputs.len();
    let input = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("probe in"),
            contents: bytemuck::cast_slice(&inputs),
            usage: wgpu::BufferUsages::STORAGE,
        });
    let output = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("probe out"),
        size: (n * 16) as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let kernel = shader
        .compute(
            &ctx,
            "main",
            &[storage_read("inputs"), storage_rw("outputs")],
        )
        .unwrap()
        .bind(&ctx, &[("inputs", &input), ("outputs", &output)])
        .unwrap();
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    {
        let mut c = enc.begin_compute_pass(&Default::default());
        kernel.dispatch(&mut c, (n as u32).div_ceil(64), 1, 1);
    }
    ctx.queue.submit([enc.finish()]);
    let out: Vec<[f32; 4]> =
        bytemuck::pod_collect_to_vec(&read_buffer(&ctx, &output, (n * 16) as u64).unwrap());
    let p = PhaseParams {
        a: A,
        b: B,
        ..Default::default()
    };
    let mut worst = [0.0f64; 4];
    for (q, o) in inputs.iter().zip(&out) {
        let [t, rho, pc, speed] = q.map(|v| v as f64);
        let want = [
            saturation_pressure(t),
            vapour_pressure(rho, t),
            evaporation_rate(&p, AREA, speed, t, pc),
            condensation_rate(&p, AREA, t, pc),
        ];
        for k in 0..4 {
            let got = o[k] as f64;
            if want[k] == 0.0 {
                assert_eq!(got, 0.0, "output {k} at {t} °C");
                continue;
            }
            worst[k] = worst[k].max((got / want[k] - 1.0).abs());
        }
    }
    eprintln!("F1 WGSL vs f64, worst relative error (p_sat, p_c, eva, cond): {worst:?}");
    for (k, w) in worst.iter().enumerate() {
        assert!(*w < 1e-5, "output {k}: {w}");
    }
}
