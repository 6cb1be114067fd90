//! GPU plumbing shared by every pass: adapter and device, readback, timing, shader sources.

mod compute;
mod context;
mod readback;
mod timing;

pub use compute::ComputeStage;
pub use context::{AdapterSummary, GpuContext, GpuError, GpuOptions};
pub use readback::{read_buffer, read_buffers, read_texture_rgba8, AsyncReadback, ReadbackError};
pub use timing::{GpuTimer, PassTiming};

/// WGSL sources of every pass, compiled in. Keep in sync with the files in `shaders/`
/// (the naga test validates each file there, with its includes resolved).
pub mod shaders {
    pub const PARTICLES: &str = include_str!("../../shaders/particles.wgsl");
    /// The window canvas copied onto the surface.
    pub const BLIT: &str = include_str!("../../shaders/blit.wgsl");
    pub const BOUNDS: &str = include_str!("../../shaders/bounds.wgsl");

    /// Shared pieces, pulled into a pass by a line `//!include common/NAME.wgsl`.
    pub const COMMON: &[(&str, &str)] = &[
        (
            "common/kernels.wgsl",
            include_str!("../../shaders/common/kernels.wgsl"),
        ),
        (
            "common/sph.wgsl",
            include_str!("../../shaders/common/sph.wgsl"),
        ),
        (
            "common/sph_grid.wgsl",
            include_str!("../../shaders/common/sph_grid.wgsl"),
        ),
        (
            "common/sph_boundary_grid.wgsl",
            include_str!("../../shaders/common/sph_boundary_grid.wgsl"),
        ),
        (
            "common/sph_volume.wgsl",
            include_str!("../../shaders/common/sph_volume.wgsl"),
        ),
        (
            "common/scan.wgsl",
            include_str!("../../shaders/common/scan.wgsl"),
        ),
        (
            "common/raycast.wgsl",
            include_str!("../../shaders/common/raycast.wgsl"),
        ),
        (
            "common/raycast_cells.wgsl",
            include_str!("../../shaders/common/raycast_cells.wgsl"),
        ),
        (
            "common/feathers.wgsl",
            include_str!("../../shaders/common/feathers.wgsl"),
        ),
    ];

    /// The stream feather passes (dissertation ch. 6), by file name.
    pub const FEATHERS: &[(&str, &str)] = &[
        (
            "feathers_trace.wgsl",
            include_str!("../../shaders/feathers_trace.wgsl"),
        ),
        (
            "feathers_draw.wgsl",
            include_str!("../../shaders/feathers_draw.wgsl"),
        ),
    ];

    /// The SPH solver's passes (dissertation ch. 3), by file name.
    pub const SPH: &[(&str, &str)] = &[
        (
            "sph_time_step.wgsl",
            include_str!("../../shaders/sph_time_step.wgsl"),
        ),
        (
            "sph_grid_count.wgsl",
            include_str!("../../shaders/sph_grid_count.wgsl"),
        ),
        ("sph_scan.wgsl", include_str!("../../shaders/sph_scan.wgsl")),
        (
            "sph_grid_scatter.wgsl",
            include_str!("../../shaders/sph_grid_scatter.wgsl"),
        ),
        (
            "sph_grid_sort_cells.wgsl",
            include_str!("../../shaders/sph_grid_sort_cells.wgsl"),
        ),
        (
            "sph_reorder.wgsl",
            include_str!("../../shaders/sph_reorder.wgsl"),
        ),
        (
            "sph_density.wgsl",
            include_str!("../../shaders/sph_density.wgsl"),
        ),
        (
            "sph_normals.wgsl",
            include_str!("../../shaders/sph_normals.wgsl"),
        ),
        (
            "sph_surface_area.wgsl",
            include_str!("../../shaders/sph_surface_area.wgsl"),
        ),
        (
            "sph_forces.wgsl",
            include_str!("../../shaders/sph_forces.wgsl"),
        ),
        (
            "sph_pcisph_predict.wgsl",
            include_str!("../../shaders/sph_pcisph_predict.wgsl"),
        ),
        (
            "sph_pcisph_control.wgsl",
            include_str!("../../shaders/sph_pcisph_control.wgsl"),
        ),
        (
            "sph_pcisph_accel.wgsl",
            include_str!("../../shaders/sph_pcisph_accel.wgsl"),
        ),
        (
            "sph_integrate.wgsl",
            include_str!("../../shaders/sph_integrate.wgsl"),
        ),
    ];

    /// The volume ray caster's passes (dissertation ch. 5), by file name.
    pub const RAYCAST: &[(&str, &str)] = &[
        (
            "raycast_prepare.wgsl",
            include_str!("../../shaders/raycast_prepare.wgsl"),
        ),
        (
            "raycast_frame.wgsl",
            include_str!("../../shaders/raycast_frame.wgsl"),
        ),
        (
            "raycast_grid.wgsl",
            include_str!("../../shaders/raycast_grid.wgsl"),
        ),
        (
            "raycast_scan.wgsl",
            include_str!("../../shaders/raycast_scan.wgsl"),
        ),
        (
            "raycast_compact.wgsl",
            include_str!("../../shaders/raycast_compact.wgsl"),
        ),
        (
            "raycast_analyse.wgsl",
            include_str!("../../shaders/raycast_analyse.wgsl"),
        ),
        (
            "raycast_greedy.wgsl",
            include_str!("../../shaders/raycast_greedy.wgsl"),
        ),
        (
            "raycast_march.wgsl",
            include_str!("../../shaders/raycast_march.wgsl"),
        ),
        (
            "raycast_composite.wgsl",
            include_str!("../../shaders/raycast_composite.wgsl"),
        ),
    ];

    /// Replaces each `//!include PATH` line of `source` by `lookup(PATH)`, each piece once.
    pub fn compose(
        source: &str,
        lookup: &dyn Fn(&str) -> Option<String>,
    ) -> Result<String, String> {
        let mut out = String::with_capacity(source.len() * 2);
        let mut seen = Vec::new();
        for line in source.lines() {
            if let Some(path) = line.trim().strip_prefix("//!include ") {
                let path = path.trim();
                if seen.iter().any(|p| p == path) {
                    continue;
                }
                let piece = lookup(path).ok_or_else(|| format!("unknown include `{path}`"))?;
                out.push_str(&compose(&piece, lookup)?);
                out.push('\n');
                seen.push(path.to_string());
            } else {
                out.push_str(line);
                out.push('\n');
            }
        }
        Ok(out)
    }

    /// The compiled-in source of an SPH or ray-casting pass with its includes resolved.
    pub fn sph(name: &str) -> String {
        let source = SPH
            .iter()
            .chain(RAYCAST)
            .chain(FEATHERS)
            .find(|(n, _)| *n == name)
            .unwrap_or_else(|| panic!("no compiled-in pass {name}"))
            .1;
        let lookup = |p: &str| {
            COMMON
                .iter()
                .find(|(n, _)| *n == p)
                .map(|(_, s)| s.to_string())
        };
        compose(source, &lookup).expect("compiled-in includes resolve")
    }
}

/// Creates a shader module from WGSL source.
pub fn shader_module(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}
