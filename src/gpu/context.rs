//! Instance, adapter and device creation, for headless use or for a window surface.

use std::sync::{Arc, Mutex};

/// How to pick the adapter. `WGPU_BACKEND` (vulkan, metal, dx12, gl) is honoured by the instance.
#[derive(Clone, Debug, Default)]
pub struct GpuOptions {
    /// Case-insensitive substring of the adapter name; also read from `WGPU_ADAPTER_NAME`.
    pub adapter_name: Option<String>,
}

/// What was picked, for logs and `run.json`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub driver: String,
    pub timestamp_queries: bool,
}

/// One adapter of `--list-adapters`.
#[derive(Clone, Debug)]
pub struct AdapterListing {
    pub summary: AdapterSummary,
    /// The adapter sphlux would pick with these options.
    pub picked: bool,
}

fn summary_of(adapter: &wgpu::Adapter) -> AdapterSummary {
    let info = adapter.get_info();
    AdapterSummary {
        name: info.name.clone(),
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
        driver: format!("{} {}", info.driver, info.driver_info)
            .trim()
            .to_string(),
        timestamp_queries: adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY),
    }
}

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found{}.\n  On Linux without a GPU driver, install a software Vulkan driver: \
         `apt-get install -y mesa-vulkan-drivers`.\n  Otherwise install your GPU's Vulkan/Metal/DX12 driver, \
         or pick another backend with WGPU_BACKEND=vulkan|gl|metal|dx12.",
        backend_note()
    )]
    NoAdapter,
    #[error("no GPU adapter matches \"{wanted}\" (available: {available}). Unset WGPU_ADAPTER_NAME / --adapter or pick one of these.")]
    NoMatchingAdapter { wanted: String, available: String },
    #[error("the GPU adapter \"{adapter}\" could not create a device: {error}. Update the driver or try another adapter (WGPU_ADAPTER_NAME) or backend (WGPU_BACKEND).")]
    RequestDevice {
        adapter: String,
        error: wgpu::RequestDeviceError,
    },
    #[error("GPU error: {0}\n  If this says out of memory, use a smaller --size or scene; if the device was lost, update the driver or retry.")]
    Runtime(String),
}

fn backend_note() -> String {
    match std::env::var("WGPU_BACKEND") {
        Ok(b) => format!(" for WGPU_BACKEND={b}"),
        Err(_) => String::new(),
    }
}

/// The device and everything a pass needs to create resources.
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub summary: AdapterSummary,
    /// First uncaptured validation / out-of-memory / device-lost error, if any.
    errors: Arc<Mutex<Option<String>>>,
}

impl GpuContext {
    /// An instance configured from the environment (`WGPU_BACKEND`, `WGPU_DEBUG`, ...). Without
    /// `WGPU_BACKEND` it uses the primary backends (Vulkan, Metal, DX12): probing OpenGL as well
    /// prints EGL errors on machines without a GL driver.
    pub fn create_instance() -> wgpu::Instance {
        Self::instance_with(Self::backend_from_env().unwrap_or(wgpu::Backends::PRIMARY))
    }

    fn backend_from_env() -> Option<wgpu::Backends> {
        std::env::var_os("WGPU_BACKEND").and(wgpu::Backends::from_env())
    }

    fn instance_with(backends: wgpu::Backends) -> wgpu::Instance {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = backends;
        wgpu::Instance::new(desc)
    }

    /// Headless: no surface. Falls back to OpenGL when no primary backend has an adapter.
    pub fn new_headless(options: &GpuOptions) -> Result<Self, GpuError> {
        match pollster::block_on(Self::new(Self::create_instance(), None, options)) {
            Err(GpuError::NoAdapter) if Self::backend_from_env().is_none() => {
                log::info!("no Vulkan/Metal/DX12 adapter; trying OpenGL");
                pollster::block_on(Self::new(
                    Self::instance_with(wgpu::Backends::GL),
                    None,
                    options,
                ))
            }
            other => other,
        }
    }

    /// The adapter `options` pick (compatible with `surface` when given): the first whose name
    /// contains `--adapter` / `WGPU_ADAPTER_NAME`, else wgpu's choice for `WGPU_POWER_PREF`
    /// (high performance by default).
    async fn choose_adapter(
        instance: &wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
        options: &GpuOptions,
    ) -> Result<wgpu::Adapter, GpuError> {
        let wanted = options
            .adapter_name
            .clone()
            .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok())
            .filter(|s| !s.is_empty());
        match &wanted {
            Some(name) => {
                let adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
                let lower = name.to_lowercase();
                let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
                adapters
                    .into_iter()
                    .find(|a| {
                        a.get_info().name.to_lowercase().contains(&lower)
                            && surface.is_none_or(|s| a.is_surface_supported(s))
                    })
                    .ok_or_else(|| GpuError::NoMatchingAdapter {
                        wanted: name.clone(),
                        available: if names.is_empty() {
                            "none".into()
                        } else {
                            names.join(", ")
                        },
                    })
            }
            None => instance
                .request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::from_env()
                        .unwrap_or(wgpu::PowerPreference::HighPerformance),
                    force_fallback_adapter: false,
                    compatible_surface: surface,
                    apply_limit_buckets: false,
                })
                .await
                .map_err(|_| GpuError::NoAdapter),
        }
    }

    /// Every adapter headless output could use, with the one it would pick marked (for
    /// `--list-adapters`): the primary backends' adapters, or the OpenGL ones where there are
    /// none (the fallback of [`Self::new_headless`]). Also says why none is picked, if so.
    pub fn list_adapters(options: &GpuOptions) -> (Vec<AdapterListing>, Option<GpuError>) {
        let mut instance = Self::create_instance();
        let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        if adapters.is_empty() && Self::backend_from_env().is_none() {
            instance = Self::instance_with(wgpu::Backends::GL);
            adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        }
        let picked = pollster::block_on(Self::choose_adapter(&instance, None, options));
        let picked_info = picked.as_ref().ok().map(wgpu::Adapter::get_info);
        let listing = adapters
            .iter()
            .map(|a| AdapterListing {
                summary: summary_of(a),
                picked: picked_info.as_ref() == Some(&a.get_info()),
            })
            .collect();
        (listing, picked.err())
    }

    /// Picks an adapter (compatible with `surface` when given) and creates the device.
    pub async fn new(
        instance: wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
        options: &GpuOptions,
    ) -> Result<Self, GpuError> {
        let adapter = Self::choose_adapter(&instance, surface, options).await?;
        let info = adapter.get_info();
        let mut required_features = wgpu::Features::empty();
        if adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            required_features |= wgpu::Features::TIMESTAMP_QUERY;
        }
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("sphlux device"),
                required_features,
                required_limits: adapter.limits(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|error| GpuError::RequestDevice {
                adapter: info.name.clone(),
                error,
            })?;
        let errors = Arc::new(Mutex::new(None));
        {
            let errors = errors.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                log::error!("GPU error: {e}");
                let mut slot = errors.lock().unwrap_or_else(|p| p.into_inner());
                slot.get_or_insert_with(|| e.to_string());
            }));
        }
        {
            let errors = errors.clone();
            device.set_device_lost_callback(move |reason, message| {
                if reason != wgpu::DeviceLostReason::Destroyed {
                    let mut slot = errors.lock().unwrap_or_else(|p| p.into_inner());
                    slot.get_or_insert_with(|| format!("device lost ({reason:?}): {message}"));
                }
            });
        }
        let summary = summary_of(&adapter);
        log::info!(
            "GPU adapter: {} (backend {}, type {}, driver {})",
            summary.name,
            summary.backend,
            summary.device_type,
            summary.driver
        );
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            summary,
            errors,
        })
    }

    /// Fails with the first GPU error reported since the device was created.
    pub fn check_errors(&self) -> Result<(), GpuError> {
        let slot = self.errors.lock().unwrap_or_else(|p| p.into_inner());
        match slot.as_ref() {
            Some(e) => Err(GpuError::Runtime(e.clone())),
            None => Ok(()),
        }
    }

    /// Blocks until all submitted work is done.
    pub fn wait_idle(&self) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Runtime(e.to_string()))?;
        self.check_errors()
    }
}

impl From<crate::gpu::ReadbackError> for GpuError {
    fn from(e: crate::gpu::ReadbackError) -> Self {
        GpuError::Runtime(e.to_string())
    }
}
