//! A compute pipeline with an automatic layout and its bind groups, built from WGSL source:
//! what every compute pass of the solver and the ray caster needs.

use super::GpuContext;

pub struct ComputeStage {
    pub pipeline: wgpu::ComputePipeline,
    pub group0: wgpu::BindGroup,
    pub group1: Option<wgpu::BindGroup>,
}

impl ComputeStage {
    /// `group0[k]` is bound at binding k (`None` where the entry point does not use binding k:
    /// automatic layouts hold exactly the bindings used); `group1`, if any, at group 1 binding 0.
    pub fn new(
        ctx: &GpuContext,
        label: &str,
        source: &str,
        entry: &str,
        group0: &[Option<&wgpu::Buffer>],
        group1: Option<&wgpu::Buffer>,
    ) -> Self {
        let module = super::shader_module(&ctx.device, label, source);
        let pipeline = ctx
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            });
        let bind = |group: u32, buffers: &[Option<&wgpu::Buffer>]| {
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(entry),
                layout: &pipeline.get_bind_group_layout(group),
                entries: &buffers
                    .iter()
                    .enumerate()
                    .filter_map(|(i, b)| {
                        b.map(|b| wgpu::BindGroupEntry {
                            binding: i as u32,
                            resource: b.as_entire_binding(),
                        })
                    })
                    .collect::<Vec<_>>(),
            })
        };
        let group0 = bind(0, group0);
        let group1 = group1.map(|b| bind(1, &[Some(b)]));
        Self {
            pipeline,
            group0,
            group1,
        }
    }

    /// Sets the pipeline and bind groups on `pass`.
    pub fn bind(&self, pass: &mut wgpu::ComputePass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.group0, &[]);
        if let Some(g1) = &self.group1 {
            pass.set_bind_group(1, g1, &[]);
        }
    }
}
