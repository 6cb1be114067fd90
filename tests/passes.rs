//! Passes bind by name and are checked against the shader's reflected globals: a missing,
//! extra or swapped binding is an error naming the shader and the binding.

use sphlux::gpu::pass::{storage_read, storage_rw, uniform};
use sphlux::gpu::{GpuContext, Shader, ShaderError};

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (install mesa-vulkan-drivers for the software one)")
}

const SOURCE: &str = "
struct Params { n: u32 }
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> input: array<f32>;
@group(0) @binding(2) var<storage, read_write> output: array<f32>;
@group(1) @binding(0) var<storage, read_write> counter: atomic<u32>;

@compute @workgroup_size(64)
fn double(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < params.n {
        output[gid.x] = 2.0 * input[gid.x];
    }
}

@compute @workgroup_size(1)
fn count() {
    atomicAdd(&counter, 1u);
}
";

fn message(result: Result<impl Sized, ShaderError>) -> String {
    match result {
        Ok(_) => panic!("expected a binding error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bindings_are_checked_by_name_against_the_shader() {
    let ctx = gpu();
    let shader = Shader::from_source(&ctx, "test_double.wgsl", SOURCE.to_string()).unwrap();
    let good = [
        uniform("params"),
        storage_read("input"),
        storage_rw("output"),
    ];
    let kernel = shader.compute(&ctx, "double", &good).unwrap();
    // Only what the entry point uses: `count` needs the counter alone.
    shader
        .compute(&ctx, "count", &[storage_rw("counter")])
        .unwrap();

    // Missing: the shader uses `output` but the pass does not declare it.
    let m = message(shader.compute(&ctx, "double", &good[..2]));
    assert!(
        m.contains("test_double.wgsl") && m.contains("`output`"),
        "{m}"
    );
    assert!(m.contains("does not declare"), "{m}");
    // Extra: a binding the entry point does not use.
    let m = message(shader.compute(&ctx, "count", &[storage_rw("counter"), uniform("params")]));
    assert!(m.contains("`params`") && m.contains("does not use"), "{m}");
    // Swapped kinds: read-only declared read-write and the other way round.
    let swapped = [
        uniform("params"),
        storage_rw("input"),
        storage_read("output"),
    ];
    let m = message(shader.compute(&ctx, "double", &swapped));
    assert!(m.contains("`input`") && m.contains("StorageRead"), "{m}");
    // A uniform given as storage.
    let m = message(shader.compute(
        &ctx,
        "double",
        &[
            storage_read("params"),
            storage_read("input"),
            storage_rw("output"),
        ],
    ));
    assert!(m.contains("`params`") && m.contains("Uniform"), "{m}");
    // A misspelt entry point names the ones there are.
    let m = message(shader.compute(&ctx, "dubble", &good));
    assert!(m.contains("double, count"), "{m}");

    // Resources by name: each binding once, nothing unknown.
    let buf = |size: u64, usage| {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size,
            usage,
            mapped_at_creation: false,
        })
    };
    let params = buf(16, wgpu::BufferUsages::UNIFORM);
    let data = buf(256, wgpu::BufferUsages::STORAGE);
    let out = buf(256, wgpu::BufferUsages::STORAGE);
    kernel
        .bind(
            &ctx,
            &[("params", &params), ("input", &data), ("output", &out)],
        )
        .unwrap();
    let m = message(kernel.bind(&ctx, &[("params", &params), ("input", &data)]));
    assert!(m.contains("no resource given for binding `output`"), "{m}");
    let m = message(kernel.bind(
        &ctx,
        &[
            ("params", &params),
            ("input", &data),
            ("output", &out),
            ("outptu", &out),
        ],
    ));
    assert!(
        m.contains("`outptu`") && m.contains("no such binding"),
        "{m}"
    );
    let m = message(kernel.bind(
        &ctx,
        &[
            ("params", &params),
            ("input", &data),
            ("input", &out),
            ("output", &out),
        ],
    ));
    assert!(m.contains("`input` is given twice"), "{m}");
    ctx.check_errors().unwrap();
}

#[test]
fn a_bound_kernel_computes_with_the_buffers_it_was_given() {
    // The explicit layout built from reflection is the one the pipeline runs with.
    let ctx = gpu();
    let shader = Shader::from_source(&ctx, "test_double.wgsl", SOURCE.to_string()).unwrap();
    let kernel = shader
        .compute(
            &ctx,
            "double",
            &[
                uniform("params"),
                storage_read("input"),
                storage_rw("output"),
            ],
        )
        .unwrap();
    use wgpu::util::DeviceExt;
    let values: Vec<f32> = (0..100).map(|i| i as f32 * 0.5).collect();
    let make = |contents: &[u8], usage| {
        ctx.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: None,
                contents,
                usage,
            })
    };
    let params = make(
        bytemuck::bytes_of(&[100u32, 0, 0, 0]),
        wgpu::BufferUsages::UNIFORM,
    );
    let input = make(bytemuck::cast_slice(&values), wgpu::BufferUsages::STORAGE);
    let output = make(
        &vec![0u8; 400],
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
    );
    let bound = kernel
        .bind(
            &ctx,
            &[("output", &output), ("params", &params), ("input", &input)],
        )
        .unwrap();
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        bound.dispatch(&mut pass, 2, 1, 1);
    }
    ctx.queue.submit([encoder.finish()]);
    let bytes = sphlux::gpu::read_buffer(&ctx, &output, 400).unwrap();
    let got: &[f32] = bytemuck::cast_slice(&bytes);
    for (i, (g, v)) in got.iter().zip(&values).enumerate() {
        assert_eq!(*g, 2.0 * v, "element {i}");
    }
}

#[test]
fn live_arguments_follow_the_count_on_the_gpu() {
    use sphlux::gpu::live::{dispatch_for, draw_for, LiveArgs, MAX_GROUPS_PER_DIMENSION};
    let ctx = gpu();
    let count = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 16,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let live = LiveArgs::new(&ctx, "test live args", &count, 64, 6).unwrap();
    let big = MAX_GROUPS_PER_DIMENSION * 64 + 1;
    for n in [0u32, 1, 63, 64, 65, 4096, big] {
        ctx.queue
            .write_buffer(&count, 0, bytemuck::bytes_of(&[n, 0, 0, 0]));
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            live.encode(&mut pass);
        }
        ctx.queue.submit([encoder.finish()]);
        let bytes = sphlux::gpu::read_buffer(&ctx, &live.args, 32).unwrap();
        let words: &[u32] = bytemuck::cast_slice(&bytes);
        assert_eq!(words[0..3], dispatch_for(n, 64), "dispatch for {n}");
        assert_eq!(words[4..8], draw_for(n, 6), "draw for {n}");
    }
    // The split keeps every element covered and each dimension within the limit.
    for n in [1u32, 64 * 65_535, big, 200_000_000] {
        let [x, y, _] = dispatch_for(n, 64);
        assert!(x <= MAX_GROUPS_PER_DIMENSION && y <= MAX_GROUPS_PER_DIMENSION);
        assert!(x as u64 * y as u64 * 64 >= n as u64, "{n}");
    }
    assert_eq!(dispatch_for(0, 64), [0, 0, 1]);
}
