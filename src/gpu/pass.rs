//! GPU passes with named, checked bindings.
//!
//! A pass declares the bindings it uses by name and kind ([`Binding`]); [`Shader`] reflects the
//! composed WGSL with naga once, and [`Shader::layout`] checks the declaration against the
//! globals the pass's entry points use: a binding the shader uses but the pass does not
//! declare, one it declares that the shader does not use, or a kind that differs (uniform
//! given as storage, read-only given as read-write) is a [`ShaderError::Binding`] naming the
//! shader, the entry point and the binding. Group and binding numbers come from the shader,
//! so the Rust side never repeats them, and [`PassLayout::bind_groups`] takes resources by
//! name, so two buffers of the same type cannot be swapped by position.

use super::shaders::{Constant, ShaderError};
use super::GpuContext;

/// How a pass uses one binding; checked against the shader's declaration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    Uniform,
    /// `var<storage, read>`.
    StorageRead,
    /// `var<storage, read_write>` (atomics included).
    StorageReadWrite,
    /// A filterable float 2-D texture.
    Texture2d,
    /// A filtering sampler.
    Sampler,
}

/// One named binding of a pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Binding {
    pub name: &'static str,
    pub kind: BindingKind,
}

pub const fn uniform(name: &'static str) -> Binding {
    Binding {
        name,
        kind: BindingKind::Uniform,
    }
}

pub const fn storage_read(name: &'static str) -> Binding {
    Binding {
        name,
        kind: BindingKind::StorageRead,
    }
}

pub const fn storage_rw(name: &'static str) -> Binding {
    Binding {
        name,
        kind: BindingKind::StorageReadWrite,
    }
}

pub const fn texture_2d(name: &'static str) -> Binding {
    Binding {
        name,
        kind: BindingKind::Texture2d,
    }
}

pub const fn sampler(name: &'static str) -> Binding {
    Binding {
        name,
        kind: BindingKind::Sampler,
    }
}

/// A resource global of a shader, as naga reflects it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Reflected {
    pub name: String,
    pub group: u32,
    pub binding: u32,
    pub kind: BindingKind,
}

/// A composed WGSL pass: its text, its wgpu module and its reflected interface.
pub struct Shader {
    pub file: String,
    pub source: String,
    pub module: wgpu::ShaderModule,
    /// Per entry point: its name, its stage and the resource globals it uses.
    entries: Vec<EntryUses>,
}

/// The resource globals each entry point of `source` uses (naga's analysis of the module).
pub fn reflect(file: &str, source: &str) -> Result<Vec<(String, Vec<Reflected>)>, ShaderError> {
    Ok(reflect_with_stages(file, source)?
        .into_iter()
        .map(|(name, _, globals)| (name, globals))
        .collect())
}

/// An entry point's name, its stage and the resource globals it uses.
type EntryUses = (String, wgpu::ShaderStages, Vec<Reflected>);

/// [`reflect`] with the stage of each entry point.
fn reflect_with_stages(file: &str, source: &str) -> Result<Vec<EntryUses>, ShaderError> {
    let invalid = |message: String| ShaderError::Invalid {
        file: file.to_string(),
        message,
    };
    let module =
        naga::front::wgsl::parse_str(source).map_err(|e| invalid(e.emit_to_string(source)))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| invalid(e.emit_to_string(source)))?;
    let mut out = Vec::new();
    for (index, entry) in module.entry_points.iter().enumerate() {
        let uses = info.get_entry_point(index);
        let mut globals = Vec::new();
        for (handle, var) in module.global_variables.iter() {
            let Some(rb) = var.binding else { continue };
            if uses[handle].is_empty() {
                continue;
            }
            let kind = match var.space {
                naga::AddressSpace::Uniform => BindingKind::Uniform,
                naga::AddressSpace::Storage { access } => {
                    if access.contains(naga::StorageAccess::STORE) {
                        BindingKind::StorageReadWrite
                    } else {
                        BindingKind::StorageRead
                    }
                }
                naga::AddressSpace::Handle => match module.types[var.ty].inner {
                    naga::TypeInner::Sampler { .. } => BindingKind::Sampler,
                    _ => BindingKind::Texture2d,
                },
                _ => continue,
            };
            globals.push(Reflected {
                name: var.name.clone().unwrap_or_default(),
                group: rb.group,
                binding: rb.binding,
                kind,
            });
        }
        let stage = match entry.stage {
            naga::ShaderStage::Vertex => wgpu::ShaderStages::VERTEX,
            naga::ShaderStage::Fragment => wgpu::ShaderStages::FRAGMENT,
            _ => wgpu::ShaderStages::COMPUTE,
        };
        out.push((entry.name.clone(), stage, globals));
    }
    Ok(out)
}

impl Shader {
    /// The compiled-in `file` behind a prelude of `constants`, reflected and compiled.
    pub fn new(ctx: &GpuContext, file: &str, constants: &[Constant]) -> Result<Self, ShaderError> {
        let source = super::shaders::source(file, constants)?;
        Self::from_source(ctx, file, source)
    }

    /// A shader from composed WGSL text (tests provoke binding errors with this).
    pub fn from_source(ctx: &GpuContext, file: &str, source: String) -> Result<Self, ShaderError> {
        let entries = reflect_with_stages(file, &source)?;
        let module = super::shader_module(&ctx.device, file, &source);
        Ok(Self {
            file: file.to_string(),
            source,
            module,
            entries,
        })
    }

    /// The resource globals `entry` uses.
    pub fn uses(&self, entry: &str) -> Result<&[Reflected], ShaderError> {
        self.entries
            .iter()
            .find(|(n, _, _)| n == entry)
            .map(|(_, _, g)| g.as_slice())
            .ok_or_else(|| ShaderError::Binding {
                file: self.file.clone(),
                entry: entry.to_string(),
                what: format!(
                    "no such entry point (it has: {})",
                    self.entries
                        .iter()
                        .map(|(n, _, _)| n.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
    }

    /// An explicit layout for `entries` (the entry points one pipeline uses: one compute entry,
    /// or a vertex and a fragment entry) with exactly the `bindings` declared, checked against
    /// what those entry points use.
    pub fn layout(
        &self,
        ctx: &GpuContext,
        entries: &[&str],
        visibility: wgpu::ShaderStages,
        bindings: &[Binding],
    ) -> Result<PassLayout, ShaderError> {
        let label = entries.join("+");
        let err = |what: String| ShaderError::Binding {
            file: self.file.clone(),
            entry: label.clone(),
            what,
        };
        let mut used: Vec<Reflected> = Vec::new();
        for e in entries {
            for r in self.uses(e)? {
                if !used.contains(r) {
                    used.push(r.clone());
                }
            }
        }
        for (i, b) in bindings.iter().enumerate() {
            if bindings[..i].iter().any(|c| c.name == b.name) {
                return Err(err(format!("binding `{}` is declared twice", b.name)));
            }
            match used.iter().find(|r| r.name == b.name) {
                None => {
                    return Err(err(format!(
                        "the pass declares binding `{}`, which the shader does not use",
                        b.name
                    )))
                }
                Some(r) if r.kind != b.kind => {
                    return Err(err(format!(
                    "binding `{}` (group {}, binding {}) is {:?} in the shader but declared {:?}",
                    b.name, r.group, r.binding, r.kind, b.kind
                )))
                }
                Some(_) => {}
            }
        }
        if let Some(r) = used
            .iter()
            .find(|r| !bindings.iter().any(|b| b.name == r.name))
        {
            return Err(err(format!(
                "the shader uses binding `{}` (group {}, binding {}, {:?}), which the pass does \
                 not declare",
                r.name, r.group, r.binding, r.kind
            )));
        }
        let groups = used.iter().map(|r| r.group + 1).max().unwrap_or(0);
        let mut layouts = Vec::new();
        let mut names = Vec::new();
        for g in 0..groups {
            let mut in_group: Vec<&Reflected> = used.iter().filter(|r| r.group == g).collect();
            in_group.sort_by_key(|r| r.binding);
            let entries: Vec<wgpu::BindGroupLayoutEntry> = in_group
                .iter()
                .map(|r| wgpu::BindGroupLayoutEntry {
                    binding: r.binding,
                    // Visible to the stages whose entry points use it (a writable storage
                    // buffer of a fragment shader must not be visible to the vertex stage).
                    visibility: visibility & self.stages_using(entries, r),
                    ty: binding_type(r.kind),
                    count: None,
                })
                .collect();
            layouts.push(
                ctx.device
                    .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                        label: Some(&format!("{} group {g}", self.file)),
                        entries: &entries,
                    }),
            );
            names.push(
                in_group
                    .iter()
                    .map(|r| (r.name.clone(), r.binding))
                    .collect(),
            );
        }
        let refs: Vec<Option<&wgpu::BindGroupLayout>> = layouts.iter().map(Some).collect();
        let pipeline_layout = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(&self.file),
                bind_group_layouts: &refs,
                immediate_size: 0,
            });
        Ok(PassLayout {
            file: self.file.clone(),
            label,
            groups: layouts,
            names,
            pipeline_layout,
        })
    }

    /// The stages of those of `entries` that use `global`.
    fn stages_using(&self, entries: &[&str], global: &Reflected) -> wgpu::ShaderStages {
        self.entries
            .iter()
            .filter(|(n, _, g)| entries.contains(&n.as_str()) && g.contains(global))
            .fold(wgpu::ShaderStages::NONE, |all, (_, stage, _)| all | *stage)
    }

    /// A compute pass for `entry` with exactly `bindings`.
    pub fn compute(
        &self,
        ctx: &GpuContext,
        entry: &str,
        bindings: &[Binding],
    ) -> Result<ComputeKernel, ShaderError> {
        let layout = self.layout(ctx, &[entry], wgpu::ShaderStages::COMPUTE, bindings)?;
        let pipeline = ctx
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(&format!("{} {entry}", self.file)),
                layout: Some(&layout.pipeline_layout),
                module: &self.module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            });
        Ok(ComputeKernel { layout, pipeline })
    }
}

fn binding_type(kind: BindingKind) -> wgpu::BindingType {
    let buffer = |ty| wgpu::BindingType::Buffer {
        ty,
        has_dynamic_offset: false,
        min_binding_size: None,
    };
    match kind {
        BindingKind::Uniform => buffer(wgpu::BufferBindingType::Uniform),
        BindingKind::StorageRead => buffer(wgpu::BufferBindingType::Storage { read_only: true }),
        BindingKind::StorageReadWrite => {
            buffer(wgpu::BufferBindingType::Storage { read_only: false })
        }
        BindingKind::Texture2d => wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        BindingKind::Sampler => wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
    }
}

/// The checked bind group layouts of one pipeline, and which name sits at which binding.
pub struct PassLayout {
    file: String,
    label: String,
    pub groups: Vec<wgpu::BindGroupLayout>,
    /// Per group: (name, binding number).
    names: Vec<Vec<(String, u32)>>,
    pub pipeline_layout: wgpu::PipelineLayout,
}

impl PassLayout {
    /// Bind groups with each binding's resource given by name: every binding of the layout
    /// exactly once, nothing else.
    pub fn bind_groups(
        &self,
        ctx: &GpuContext,
        resources: &[(&str, wgpu::BindingResource<'_>)],
    ) -> Result<BindGroups, ShaderError> {
        let err = |what: String| ShaderError::Binding {
            file: self.file.clone(),
            entry: self.label.clone(),
            what,
        };
        for (i, (name, _)) in resources.iter().enumerate() {
            if resources[..i].iter().any(|(n, _)| n == name) {
                return Err(err(format!("resource `{name}` is given twice")));
            }
            if !self.names.iter().flatten().any(|(n, _)| n == name) {
                return Err(err(format!(
                    "resource `{name}` is given but the pass has no such binding"
                )));
            }
        }
        let mut groups = Vec::new();
        for (g, names) in self.names.iter().enumerate() {
            let mut entries = Vec::new();
            for (name, binding) in names {
                let resource = resources
                    .iter()
                    .find(|(n, _)| n == name)
                    .map(|(_, r)| r.clone())
                    .ok_or_else(|| err(format!("no resource given for binding `{name}`")))?;
                entries.push(wgpu::BindGroupEntry {
                    binding: *binding,
                    resource,
                });
            }
            groups.push(ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&format!("{} {} group {g}", self.file, self.label)),
                layout: &self.groups[g],
                entries: &entries,
            }));
        }
        Ok(BindGroups(groups))
    }

    /// Buffers by name, each bound whole.
    pub fn bind_buffers(
        &self,
        ctx: &GpuContext,
        buffers: &[(&str, &wgpu::Buffer)],
    ) -> Result<BindGroups, ShaderError> {
        let resources: Vec<(&str, wgpu::BindingResource<'_>)> = buffers
            .iter()
            .map(|(n, b)| (*n, b.as_entire_binding()))
            .collect();
        self.bind_groups(ctx, &resources)
    }
}

/// The bind groups of one pipeline, in group order.
#[derive(Clone)]
pub struct BindGroups(pub Vec<wgpu::BindGroup>);

impl BindGroups {
    pub fn set_compute(&self, pass: &mut wgpu::ComputePass<'_>) {
        for (g, group) in self.0.iter().enumerate() {
            pass.set_bind_group(g as u32, group, &[]);
        }
    }

    pub fn set_render(&self, pass: &mut wgpu::RenderPass<'_>) {
        for (g, group) in self.0.iter().enumerate() {
            pass.set_bind_group(g as u32, group, &[]);
        }
    }
}

/// A compute pipeline with its checked, explicit layout.
pub struct ComputeKernel {
    pub layout: PassLayout,
    pub pipeline: wgpu::ComputePipeline,
}

impl ComputeKernel {
    /// This kernel bound to buffers given by name.
    pub fn bind(
        &self,
        ctx: &GpuContext,
        buffers: &[(&str, &wgpu::Buffer)],
    ) -> Result<BoundKernel, ShaderError> {
        Ok(BoundKernel {
            pipeline: self.pipeline.clone(),
            groups: self.layout.bind_buffers(ctx, buffers)?,
        })
    }
}

/// A compute pipeline and the bind groups it runs with.
#[derive(Clone)]
pub struct BoundKernel {
    pub pipeline: wgpu::ComputePipeline,
    pub groups: BindGroups,
}

impl BoundKernel {
    /// Sets the pipeline and its bind groups on `pass`.
    pub fn set(&self, pass: &mut wgpu::ComputePass<'_>) {
        pass.set_pipeline(&self.pipeline);
        self.groups.set_compute(pass);
    }

    pub fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, x: u32, y: u32, z: u32) {
        self.set(pass);
        pass.dispatch_workgroups(x, y, z);
    }

    pub fn dispatch_indirect(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        args: &wgpu::Buffer,
        offset: u64,
    ) {
        self.set(pass);
        pass.dispatch_workgroups_indirect(args, offset);
    }
}
