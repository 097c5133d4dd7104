//! GPU context: one code path for headless rendering (a texture read back to the CPU) and for a
//! window (a surface), with adapter choice by name and backend by environment.

#![warn(missing_docs)]

pub mod faults;
pub mod limits;
pub mod readback;
pub mod resources;
pub mod timing;

pub use readback::read_texture_rgba8;

/// What went wrong getting or using a GPU.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found{which}.\n\
         dermis needs a Vulkan (or Metal/DX12/GL) driver. On a machine without a GPU install Mesa's \
         CPU Vulkan driver, lavapipe: `apt-get install mesa-vulkan-drivers libvulkan1` (Debian/Ubuntu). \
         `dermis adapters` lists what wgpu can see; WGPU_BACKEND=vulkan|gl|metal|dx12 picks a backend."
    )]
    /// wgpu offers no adapter at all on the backends searched.
    NoAdapter {
        /// Empty, or ` (asked for "name")` when an adapter name was given.
        which: String,
    },
    /// Adapters exist, but none whose name contains the one asked for.
    #[error("adapter {name:?} not found; available: {available}. (`dermis adapters` lists them)")]
    AdapterNotFound {
        /// The name asked for ([`AdapterChoice::name`]).
        name: String,
        /// Every adapter seen, as [`GpuContext::describe`] writes them, comma-separated.
        available: String,
    },
    /// The adapter refused [`device_descriptor`]'s request.
    #[error("could not open a device on adapter {adapter}: {message}")]
    Device {
        /// The adapter, as [`GpuContext::describe`] writes it.
        adapter: String,
        /// wgpu's error.
        message: String,
    },
    #[error(
        "adapter {adapter} cannot run the renderer: {reasons}.\n\
         dermis needs a Vulkan (or Metal/DX12) driver. On a machine without a GPU install Mesa's \
         CPU Vulkan driver, lavapipe: `apt-get install mesa-vulkan-drivers libvulkan1` (Debian/Ubuntu). \
         `dermis adapters` lists what wgpu can see; --adapter or WGPU_ADAPTER_NAME picks another."
    )]
    /// The adapter lacks something the renderer needs ([`unsuitable`]).
    Unsuitable {
        /// The adapter, as [`GpuContext::describe`] writes it.
        adapter: String,
        /// What it lacks, `; `-separated.
        reasons: String,
    },
    /// A wgpu validation or out-of-memory error, or an uncaptured error reported by
    /// [`faults::Faults`].
    #[error("GPU error during {what}: {message}")]
    Validation {
        /// The operation that raised it (the `what` given to [`GpuContext::checked`]).
        what: String,
        /// wgpu's error.
        message: String,
    },
    /// The device was lost (driver reset, `destroy`, out of memory); the context is unusable, see
    /// [`GpuContext::reopen`]. Holds wgpu's reason.
    #[error("the GPU device was lost: {0}")]
    Lost(String),
    /// A read back to the CPU failed: mapping failed, the source lacks `COPY_SRC`, or its format
    /// cannot be read back.
    #[error("GPU readback failed: {0}")]
    Readback(String),
}

impl GpuError {
    /// Exit code for the command line: 2 for "no usable adapter", 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            GpuError::NoAdapter { .. }
            | GpuError::AdapterNotFound { .. }
            | GpuError::Unsuitable { .. } => 2,
            _ => 1,
        }
    }
}

/// Storage textures one compute stage must be able to write (the atlas dilation writes five).
pub const MIN_STORAGE_TEXTURES: u32 = 5;

/// What an adapter lacks that the renderer needs, checked before any work starts (an OpenGL
/// adapter, say, cannot render into the Rgba32Float atlas and would fail minutes later, deep in
/// renderer construction). Empty: it can run it. `usages` gives a format's allowed usages.
pub fn unsuitable(
    limits: &wgpu::Limits,
    downlevel: &wgpu::DownlevelCapabilities,
    usages: &dyn Fn(wgpu::TextureFormat) -> wgpu::TextureUsages,
) -> Vec<String> {
    use wgpu::{TextureFormat as F, TextureUsages as U};
    let mut reasons = Vec::new();
    if !downlevel
        .flags
        .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
    {
        reasons.push("no compute shaders".to_string());
    }
    if limits.max_storage_textures_per_shader_stage < MIN_STORAGE_TEXTURES {
        reasons.push(format!(
            "{} storage textures per shader stage, the atlas dilation writes {MIN_STORAGE_TEXTURES}",
            limits.max_storage_textures_per_shader_stage
        ));
    }
    for (format, usage, what) in [
        (
            F::Rgba32Float,
            U::RENDER_ATTACHMENT,
            "render into Rgba32Float (the atlas's positions)",
        ),
        (
            F::Rgba16Float,
            U::STORAGE_BINDING,
            "write Rgba16Float storage textures (the blurs)",
        ),
        (
            F::Rgba8Snorm,
            U::STORAGE_BINDING,
            "write Rgba8Snorm storage textures (the atlas's triangle normals)",
        ),
    ] {
        if !usages(format).contains(usage) {
            reasons.push(format!("cannot {what}"));
        }
    }
    reasons
}

/// How to pick an adapter.
#[derive(Clone, Debug, Default)]
pub struct AdapterChoice {
    /// Case-insensitive substring of the adapter name (`--adapter`, else `WGPU_ADAPTER_NAME`).
    pub name: Option<String>,
}

impl AdapterChoice {
    /// `name` (a `--adapter` value) if given, else `WGPU_ADAPTER_NAME`; empty means none (the
    /// default high-performance adapter).
    pub fn from_env_or(name: Option<String>) -> Self {
        let name = name
            .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok())
            .filter(|s| !s.is_empty());
        Self { name }
    }
}

/// Device, queue and what was learned about the adapter.
pub struct GpuContext {
    /// The instance the adapter came from (the host's, with [`GpuContext::from_host`]).
    pub instance: wgpu::Instance,
    /// The adapter in use.
    pub adapter: wgpu::Adapter,
    /// The device every resource is made on.
    pub device: wgpu::Device,
    /// The device's queue.
    pub queue: wgpu::Queue,
    /// `adapter.get_info()`, kept.
    pub info: wgpu::AdapterInfo,
    /// Timestamp queries can be written around passes.
    pub timestamps: bool,
    /// Uncaptured errors and device loss, reported by `checked` and `wait_idle`.
    pub faults: faults::Faults,
    /// The backends `instance` was searched on, for [`GpuContext::reopen`].
    backends: wgpu::Backends,
}

/// What dermis asks of a device on `adapter`: the features it uses where the adapter has them
/// (timestamp queries, filterable f32 textures, primitive indices, 64-bit atomics), and limits raised to what the adapter offers for
/// large atlases and meshes. A host that wants to draw dermis with its own device requests it with
/// this (or with limits at least as high; its own features may be added).
pub fn device_descriptor(adapter: &wgpu::Adapter) -> wgpu::DeviceDescriptor<'static> {
    let wanted = wgpu::Features::TIMESTAMP_QUERY
        | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS
        // A frame's compute work in one pass, its parts timed inside it (render::recorder).
        | wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES
        | wgpu::Features::FLOAT32_FILTERABLE
        // The visibility buffer's triangle ids (render::visibility).
        | wgpu::Features::PRIMITIVE_INDEX
        // The shadow maps rasterised in compute (render::shadow_compute).
        | crate::render::shadow_compute::FEATURES;
    let alimits = adapter.limits();
    let mut required_limits = wgpu::Limits::default().using_resolution(alimits.clone());
    // Large atlases and meshes: take what the adapter offers.
    required_limits.max_buffer_size = alimits.max_buffer_size;
    required_limits.max_storage_buffer_binding_size = alimits.max_storage_buffer_binding_size;
    required_limits.max_texture_dimension_2d = alimits.max_texture_dimension_2d;
    required_limits.max_storage_textures_per_shader_stage =
        alimits.max_storage_textures_per_shader_stage.min(8);
    required_limits.max_sampled_textures_per_shader_stage =
        alimits.max_sampled_textures_per_shader_stage.min(32);
    required_limits.max_texture_array_layers = alimits.max_texture_array_layers;
    wgpu::DeviceDescriptor {
        label: Some("dermis"),
        required_features: adapter.features() & wanted,
        required_limits,
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    }
}

/// The instance settings: `WGPU_BACKEND` (and the other WGPU_* variables) when set, otherwise the
/// primary backends (Vulkan, Metal, DX12).
pub fn instance_descriptor() -> wgpu::InstanceDescriptor {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if !backend_from_env() {
        desc.backends = wgpu::Backends::PRIMARY;
    }
    desc
}

fn backend_from_env() -> bool {
    std::env::var("WGPU_BACKEND").is_ok_and(|v| !v.is_empty())
}

/// The instance to fall back to when the primary backends have no adapter: OpenGL (ES).
fn fallback_instance() -> Option<wgpu::Instance> {
    if backend_from_env() {
        return None;
    }
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = wgpu::Backends::GL;
    Some(wgpu::Instance::new(desc))
}

/// Every adapter wgpu can see with the current environment (GL only where no primary backend has one).
pub fn list_adapters() -> Vec<wgpu::AdapterInfo> {
    let backends = instance_descriptor().backends;
    let instance = wgpu::Instance::new(instance_descriptor());
    let mut list: Vec<_> = pollster::block_on(instance.enumerate_adapters(backends))
        .iter()
        .map(|a| a.get_info())
        .collect();
    if list.is_empty()
        && let Some(gl) = fallback_instance()
    {
        list = pollster::block_on(gl.enumerate_adapters(wgpu::Backends::GL))
            .iter()
            .map(|a| a.get_info())
            .collect();
    }
    list
}

fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
}

impl GpuContext {
    /// A context without a window: everything renders into textures that are read back.
    pub fn headless(choice: &AdapterChoice) -> Result<Self, GpuError> {
        let instance = wgpu::Instance::new(instance_descriptor());
        match Self::with_instance(instance, choice, None) {
            Err(GpuError::NoAdapter { .. }) if fallback_instance().is_some() => {
                let gl = fallback_instance().expect("checked above");
                Self::with_instance_on(gl, wgpu::Backends::GL, choice, None)
            }
            other => other,
        }
    }

    /// A context able to present to `surface` (made from `instance`).
    pub fn with_instance(
        instance: wgpu::Instance,
        choice: &AdapterChoice,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Self, GpuError> {
        Self::with_instance_on(instance, instance_descriptor().backends, choice, surface)
    }

    fn with_instance_on(
        instance: wgpu::Instance,
        backends: wgpu::Backends,
        choice: &AdapterChoice,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Self, GpuError> {
        let adapter = match &choice.name {
            Some(name) => {
                let all = pollster::block_on(instance.enumerate_adapters(backends));
                let wanted = name.to_lowercase();
                let found = all.iter().position(|a| {
                    a.get_info().name.to_lowercase().contains(&wanted)
                        && surface.is_none_or(|s| a.is_surface_supported(s))
                });
                match found {
                    Some(i) => all.into_iter().nth(i).ok_or_else(|| GpuError::NoAdapter {
                        which: String::new(),
                    })?,
                    None => {
                        let available: Vec<String> =
                            all.iter().map(|a| describe(&a.get_info())).collect();
                        if available.is_empty() {
                            return Err(GpuError::NoAdapter {
                                which: format!(" (asked for {name:?})"),
                            });
                        }
                        return Err(GpuError::AdapterNotFound {
                            name: name.clone(),
                            available: available.join(", "),
                        });
                    }
                }
            }
            None => pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: surface,
                apply_limit_buckets: false,
            }))
            .map_err(|_| GpuError::NoAdapter {
                which: String::new(),
            })?,
        };
        let info = adapter.get_info();
        let reasons = unsuitable(
            &adapter.limits(),
            &adapter.get_downlevel_capabilities(),
            &|f| adapter.get_texture_format_features(f).allowed_usages,
        );
        if !reasons.is_empty() {
            return Err(GpuError::Unsuitable {
                adapter: describe(&info),
                reasons: reasons.join("; "),
            });
        }
        let descriptor = device_descriptor(&adapter);
        let required_features = descriptor.required_features;
        let (device, queue) =
            pollster::block_on(adapter.request_device(&descriptor)).map_err(|e| {
                GpuError::Device {
                    adapter: describe(&info),
                    message: e.to_string(),
                }
            })?;
        let timestamps = required_features.contains(wgpu::Features::TIMESTAMP_QUERY);
        let faults = faults::Faults::watch(&device);
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            info,
            timestamps,
            faults,
            backends,
        })
    }

    /// A context around a host application's own device and queue (and the instance and adapter
    /// they came from). Nothing is installed on the device: the host's error handler and
    /// device-lost callback stay, and errors reach the host as wgpu reports them (besides the
    /// [`GpuContext::checked`] scopes the renderer opens around its construction). The device
    /// must have been requested with at least [`device_descriptor`]'s limits; one without is
    /// refused, saying which.
    pub fn from_host(
        instance: &wgpu::Instance,
        adapter: &wgpu::Adapter,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<Self, GpuError> {
        let info = adapter.get_info();
        let reasons = unsuitable(
            &device.limits(),
            &adapter.get_downlevel_capabilities(),
            &|f| adapter.get_texture_format_features(f).allowed_usages,
        );
        if !reasons.is_empty() {
            return Err(GpuError::Unsuitable {
                adapter: describe(&info),
                reasons: format!(
                    "{} (request the device with dermis::gpu::device_descriptor's limits)",
                    reasons.join("; ")
                ),
            });
        }
        Ok(Self {
            instance: instance.clone(),
            adapter: adapter.clone(),
            device: device.clone(),
            queue: queue.clone(),
            timestamps: device.features().contains(wgpu::Features::TIMESTAMP_QUERY),
            info,
            faults: faults::Faults::default(),
            backends: wgpu::Backends::all(),
        })
    }

    /// A new context on this one's instance, the adapter chosen again by `choice` (and able to
    /// present to `surface`, made from the same instance): what replaces a lost device.
    pub fn reopen(
        &self,
        choice: &AdapterChoice,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Self, GpuError> {
        Self::with_instance_on(self.instance.clone(), self.backends, choice, surface)
    }

    /// Why the device was lost, if it was. Polls the device first, without waiting: wgpu reports
    /// some losses (a `destroy`, running out of memory) only from a poll.
    pub fn device_lost(&self) -> Option<String> {
        if let Some(reason) = self.faults.lost() {
            return Some(reason);
        }
        let _ = self.device.poll(wgpu::PollType::Poll);
        self.faults.lost()
    }

    /// The adapter as `name (backend, device type)`, for logs and errors.
    pub fn describe(&self) -> String {
        describe(&self.info)
    }

    /// Run `f`, turning any validation or out-of-memory error it raises into a `GpuError`
    /// instead of wgpu's default panic.
    pub fn checked<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T, GpuError> {
        let scope_oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let scope_val = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = f();
        let val = pollster::block_on(scope_val.pop());
        let oom = pollster::block_on(scope_oom.pop());
        if let Some(e) = val.or(oom) {
            return Err(GpuError::Validation {
                what: what.to_string(),
                message: e.to_string(),
            });
        }
        self.faults.check()?;
        Ok(out)
    }

    /// Block until the GPU is idle.
    pub fn wait_idle(&self) -> Result<(), GpuError> {
        let polled = self
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ());
        self.faults.check()?;
        polled.map_err(|e| GpuError::Lost(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_adapter_without_what_the_renderer_needs_is_refused_with_reasons() {
        let all = |_| wgpu::TextureUsages::all();
        let full = wgpu::DownlevelCapabilities::default();
        let limits = wgpu::Limits {
            max_storage_textures_per_shader_stage: 8,
            ..Default::default()
        };
        assert_eq!(unsuitable(&limits, &full, &all), Vec::<String>::new());
        // WebGL2-like: no compute, no storage textures, no float render targets.
        let gl = wgpu::DownlevelCapabilities {
            flags: wgpu::DownlevelFlags::empty(),
            ..full
        };
        let none = |_| wgpu::TextureUsages::TEXTURE_BINDING;
        let reasons = unsuitable(&wgpu::Limits::downlevel_webgl2_defaults(), &gl, &none).join("; ");
        for needle in [
            "compute",
            "storage textures per shader stage",
            "Rgba32Float",
            "Rgba16Float",
            "Rgba8Snorm",
        ] {
            assert!(reasons.contains(needle), "{needle}: {reasons}");
        }
    }
}
