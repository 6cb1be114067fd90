//! Exit codes: what a script or CI job can act on without reading the message.
//!
//! | code | meaning |
//! |------|---------|
//! | 0    | success |
//! | 2    | bad input: command line, scene file, camera path, particle file, settings |
//! | 3    | no usable GPU adapter or window surface, or the device was lost / out of memory |
//! | 4    | the simulation stopped (blew up or ran away) |
//! | 5    | output or encoder failure (folder in use or not ours, disk, PNG / VTK / run.json, ffmpeg) |
//! | 130  | interrupted (SIGINT / SIGTERM) |
//!
//! `--help` shows the same table ([`crate::cli::EXIT_CODES`]). Clap's own usage errors exit 2
//! as well; `sphlux compare` exits 1 when the images differ.

pub const SUCCESS: u8 = 0;
pub const BAD_INPUT: u8 = 2;
pub const GPU: u8 = 3;
pub const SIMULATION: u8 = 4;
pub const OUTPUT: u8 = 5;
pub const INTERRUPTED: u8 = crate::interrupt::EXIT_CODE;

/// The exit code for a run that failed with `e` (looks through the whole error chain).
pub fn code_of(e: &anyhow::Error) -> u8 {
    use crate::gpu::GpuError;
    use crate::output::{FolderError, OutputError};
    use crate::runtime::RuntimeError;
    use crate::settings::SettingsError;
    use crate::sim::gpu::SimError;
    use crate::video::VideoError;

    if is_interrupted(e) {
        return INTERRUPTED;
    }
    // Outermost first: an input error that wraps an I/O error (a scene file that cannot be
    // read) is bad input, not an output failure.
    for cause in e.chain() {
        if cause.is::<SettingsError>()
            || cause.is::<crate::camera::PathShapeError>()
            || cause.is::<crate::compare::CompareError>()
        {
            return BAD_INPUT;
        }
        if cause.is::<GpuError>()
            || cause.is::<crate::gpu::ReadbackError>()
            || cause.is::<crate::gpu::ShaderError>()
            || cause.is::<wgpu::CreateSurfaceError>()
            || cause.is::<wgpu::RequestDeviceError>()
            || cause.is::<winit::error::EventLoopError>()
            || cause.is::<winit::error::OsError>()
        {
            return GPU;
        }
        if let Some(s) = cause.downcast_ref::<SimError>() {
            return match s {
                SimError::Gpu(_) | SimError::Readback(_) | SimError::Shader(_) => GPU,
                SimError::Setup(_) => BAD_INPUT,
                SimError::Interrupted(_) => INTERRUPTED,
                SimError::BlewUp { .. } | SimError::Runaway { .. } => SIMULATION,
            };
        }
        if let Some(r) = cause.downcast_ref::<RuntimeError>() {
            return match r {
                RuntimeError::Sim(SimError::BlewUp { .. } | SimError::Runaway { .. }) => SIMULATION,
                RuntimeError::Sim(SimError::Setup(_)) => BAD_INPUT,
                RuntimeError::Sim(SimError::Interrupted(_)) => INTERRUPTED,
                RuntimeError::Sim(_) | RuntimeError::Gpu(_) | RuntimeError::Feathers(_) => GPU,
                RuntimeError::InvalidSettings { .. } | RuntimeError::ColorMap(_) => BAD_INPUT,
            };
        }
        if cause.is::<FolderError>()
            || cause.is::<OutputError>()
            || cause.is::<VideoError>()
            || cause.is::<image::ImageError>()
            // Every file sphlux reads is read through a typed input error (above): a bare I/O
            // error is a write (run.json, VTK export, bench images).
            || cause.is::<std::io::Error>()
        {
            return OUTPUT;
        }
    }
    // Unclassified failures are input errors raised with `bail!` by the front ends.
    BAD_INPUT
}

/// Whether `e` is a run stopped by SIGINT or SIGTERM (between frames or between solver batches).
pub fn is_interrupted(e: &anyhow::Error) -> bool {
    use crate::runtime::RuntimeError;
    use crate::sim::gpu::SimError;
    // The transparent wrappers hide the type from anyhow's chain: look inside them.
    e.is::<crate::interrupt::Interrupted>()
        || matches!(e.downcast_ref::<SimError>(), Some(SimError::Interrupted(_)))
        || matches!(
            e.downcast_ref::<RuntimeError>(),
            Some(RuntimeError::Sim(SimError::Interrupted(_)))
        )
}
