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

#[cfg(test)]
mod tests {
    use super::*;

    fn io() -> std::io::Error {
        std::io::Error::new(std::io::ErrorKind::StorageFull, "no space left on device")
    }

    #[test]
    fn a_bare_io_error_is_an_output_failure_and_a_read_one_bad_input() {
        let write = anyhow::Error::new(io()).context("writing out/run.json");
        assert_eq!(code_of(&write), OUTPUT);
        let read = anyhow::Error::new(crate::settings::SettingsError::Io {
            file: "scene.toml".into(),
            source: io(),
        });
        assert_eq!(code_of(&read), BAD_INPUT);
        let image = anyhow::Error::new(crate::compare::CompareError::Read {
            file: "a.png".into(),
            error: image::ImageError::IoError(io()),
        });
        assert_eq!(code_of(&image), BAD_INPUT);
    }

    #[test]
    fn gpu_simulation_and_front_end_errors_have_their_codes() {
        let gpu = anyhow::Error::new(crate::gpu::GpuError::NoAdapter).context("bench sph");
        assert_eq!(code_of(&gpu), GPU);
        let blew_up = crate::sim::gpu::SimError::BlewUp {
            step: 3,
            time: 0.1,
            what: "NaN".into(),
        };
        let e = anyhow::Error::new(blew_up).context("the 2-particle dam break");
        assert_eq!(code_of(&e), SIMULATION);
        assert_eq!(
            code_of(&anyhow::anyhow!("--video x: needs .mp4")),
            BAD_INPUT
        );
        let e = anyhow::Error::new(crate::video::VideoError::NoFfmpeg).context("--video v.mp4");
        assert_eq!(code_of(&e), OUTPUT);
        assert_eq!(code_of(&crate::interrupt::Interrupted.into()), INTERRUPTED);
    }
}
