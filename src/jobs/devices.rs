//! The `devices` job: the adapters wgpu sees, with the limits that matter here.

use crate::gpu::batch::DEFAULT_MEMORY_BUDGET_MIB;
use crate::gpu::{list_adapters, GpuContext, GpuEngine};

pub fn devices_report() -> String {
    let adapters = list_adapters();
    let mut s = String::new();
    if adapters.is_empty() {
        s.push_str("no adapters (install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers`; WGPU_BACKEND restricts the backends)\n");
    }
    for a in adapters {
        s.push_str(&format!("{}\n", a.name));
        s.push_str(&format!(
            "  backend {}, type {:?}, driver {}\n",
            a.backend, a.device_type, a.driver
        ));
        s.push_str(&format!(
            "  max storage binding {} MiB, max buffer {} MiB, workgroups/dim {}, invocations/workgroup {}, storage buffers/stage {}, SHADER_F64 {}\n",
            a.max_storage_buffer_binding_size >> 20,
            a.max_buffer_size >> 20,
            a.max_compute_workgroups_per_dimension,
            a.max_compute_invocations_per_workgroup,
            a.max_storage_buffers_per_shader_stage,
            if a.shader_f64 { "yes" } else { "no" }
        ));
        // The engine's buffers per scenario (from the shader's reflected layout): what the
        // memory budget divides.
        if let Ok(engine) = GpuContext::open(Some(&a.name)).and_then(GpuEngine::new) {
            s.push_str(&format!(
                "  {} bytes of buffers per scenario; automatic batch {} scenarios within the default --gpu-memory-mib {} (the device's limits allow {})\n",
                engine.bytes_per_scenario(),
                engine.batch_within(DEFAULT_MEMORY_BUDGET_MIB << 20),
                DEFAULT_MEMORY_BUDGET_MIB,
                engine.max_batch()
            ));
        }
    }
    s
}
