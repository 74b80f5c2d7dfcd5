//! A headless wgpu context: adapter discovery and choice, device creation, and the device-level
//! error and loss reporting the batch engine checks after each submission.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Everything that can go wrong on the GPU path; each maps to a clear message, never a panic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter: {0}")]
    NoAdapter(String),
    #[error("GPU device request failed: {0}")]
    Device(String),
    #[error("GPU shader failed to compile or validate: {0}")]
    Shader(String),
    #[error("GPU allocation refused: {0}")]
    Allocation(String),
    #[error("GPU device lost: {0}")]
    Lost(String),
    #[error("GPU did not answer in time: {0}")]
    Timeout(String),
    #[error("GPU validation error: {0}")]
    Validation(String),
    #[error("GPU batch did not finish: {0}")]
    Unfinished(String),
    /// The run was stopped on request (`RunOptions::stop`, or the CPU path's flag through
    /// `Runner::run_until`): not a failure of the device. The backend's one error type.
    #[error("stopped on request")]
    Stopped,
}

impl From<GpuError> for crate::error::AppError {
    fn from(e: GpuError) -> Self {
        crate::error::AppError::Backend(Box::new(e))
    }
}

/// One adapter as `crashsweep devices` lists it.
#[derive(Debug, Clone)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    /// Cpu for software rasterisers (lavapipe), which want other workgroup sizes.
    pub device_type: wgpu::DeviceType,
    pub driver: String,
    pub shader_f64: bool,
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
    pub max_compute_workgroups_per_dimension: u32,
    pub max_compute_invocations_per_workgroup: u32,
    pub max_storage_buffers_per_shader_stage: u32,
}

/// The instance: the native backends, `WGPU_BACKEND` overriding (the GL backend is not built in:
/// we test on Vulkan, and lavapipe's GL adapter would shadow it).
pub fn instance() -> wgpu::Instance {
    let base = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    let backends =
        (wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12).with_env();
    wgpu::Instance::new(wgpu::InstanceDescriptor { backends, ..base })
}

fn summarize(a: &wgpu::Adapter) -> AdapterSummary {
    let i = a.get_info();
    let l = a.limits();
    AdapterSummary {
        name: i.name,
        backend: format!("{:?}", i.backend),
        device_type: i.device_type,
        driver: format!("{} {}", i.driver, i.driver_info).trim().to_string(),
        shader_f64: a.features().contains(wgpu::Features::SHADER_F64),
        max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
        max_buffer_size: l.max_buffer_size,
        max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
        max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
        max_storage_buffers_per_shader_stage: l.max_storage_buffers_per_shader_stage,
    }
}

/// Every adapter the instance sees.
pub fn list_adapters() -> Vec<AdapterSummary> {
    let inst = instance();
    pollster::block_on(inst.enumerate_adapters(wgpu::Backends::all()))
        .iter()
        .map(summarize)
        .collect()
}

/// Preference among adapters: real GPUs first, a CPU rasteriser (lavapipe) last.
fn rank(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

/// An open device and what the engine needs to know about it.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub summary: AdapterSummary,
    pub limits: wgpu::Limits,
    lost: Arc<AtomicBool>,
    lost_reason: Arc<Mutex<String>>,
    uncaptured: Arc<Mutex<Vec<String>>>,
}

impl GpuContext {
    /// Open the preferred adapter, or the first whose name contains `name` (case-insensitive).
    pub fn open(name: Option<&str>) -> Result<Self, GpuError> {
        let inst = instance();
        let mut adapters = pollster::block_on(inst.enumerate_adapters(wgpu::Backends::all()));
        let seen: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
        if let Some(n) = name {
            let n = n.to_lowercase();
            adapters.retain(|a| a.get_info().name.to_lowercase().contains(&n));
        }
        adapters.sort_by_key(|a| rank(a.get_info().device_type));
        let adapter = adapters.into_iter().next().ok_or_else(|| {
            GpuError::NoAdapter(match (name, seen.is_empty()) {
                (_, true) => "no adapter found (install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers`, or check WGPU_BACKEND)".into(),
                (Some(n), false) => format!("no adapter matches `{n}` (seen: {})", seen.join(", ")),
                (None, false) => "no usable adapter".into(),
            })
        })?;
        let summary = summarize(&adapter);
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("crashsweep"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| GpuError::Device(format!("{}: {e}", summary.name)))?;
        let lost = Arc::new(AtomicBool::new(false));
        let lost_reason = Arc::new(Mutex::new(String::new()));
        {
            let (lost, reason) = (lost.clone(), lost_reason.clone());
            device.set_device_lost_callback(move |r, msg| {
                lost.store(true, Ordering::SeqCst);
                if let Ok(mut s) = reason.lock() {
                    *s = format!("{r:?}: {msg}");
                }
            });
        }
        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        {
            let sink = uncaptured.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                if let Ok(mut v) = sink.lock() {
                    v.push(e.to_string());
                }
            }));
        }
        Ok(Self {
            device,
            queue,
            summary,
            limits,
            lost,
            lost_reason,
            uncaptured,
        })
    }

    /// Fail if the device was lost or reported an error nobody caught.
    pub fn check_health(&self) -> Result<(), GpuError> {
        if self.lost.load(Ordering::SeqCst) {
            let why = self
                .lost_reason
                .lock()
                .map(|s| s.clone())
                .unwrap_or_default();
            return Err(GpuError::Lost(why));
        }
        if let Ok(mut v) = self.uncaptured.lock() {
            if let Some(first) = v.drain(..).next() {
                return Err(GpuError::Validation(first));
            }
        }
        Ok(())
    }
}
