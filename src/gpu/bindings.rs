//! The batch kernel's bindings, declared once: the WGSL declarations (generated into
//! shaders/constants.wgsl), the bind group layout and the bind group all come from `BINDINGS`.

/// Binding slots of group 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Binding {
    Params = 0,
    Sims = 1,
    Outputs = 2,
    History = 3,
    Unfinished = 4,
    Control = 5,
    Rings = 6,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    Read,
    ReadWrite,
    Uniform,
}

pub struct BindingDecl {
    pub binding: Binding,
    /// The WGSL variable.
    pub var: &'static str,
    pub access: Access,
    pub wgsl_type: &'static str,
}

pub const BINDINGS: [BindingDecl; 7] = [
    BindingDecl {
        binding: Binding::Params,
        var: "params_in",
        access: Access::Read,
        wgsl_type: "array<Params>",
    },
    BindingDecl {
        binding: Binding::Sims,
        var: "sims",
        access: Access::ReadWrite,
        wgsl_type: "array<Sim>",
    },
    BindingDecl {
        binding: Binding::Outputs,
        var: "outputs",
        access: Access::ReadWrite,
        wgsl_type: "array<Outputs>",
    },
    BindingDecl {
        binding: Binding::History,
        var: "history",
        access: Access::ReadWrite,
        wgsl_type: "array<f32>",
    },
    BindingDecl {
        binding: Binding::Unfinished,
        var: "unfinished",
        access: Access::ReadWrite,
        wgsl_type: "atomic<u32>",
    },
    BindingDecl {
        binding: Binding::Control,
        var: "ctl",
        access: Access::Uniform,
        wgsl_type: "Control",
    },
    BindingDecl {
        binding: Binding::Rings,
        var: "rings",
        access: Access::ReadWrite,
        wgsl_type: "array<Rings>",
    },
];

/// The bind group layout's entries, in `BINDINGS` order.
pub fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    BINDINGS
        .iter()
        .map(|b| wgpu::BindGroupLayoutEntry {
            binding: b.binding as u32,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: match b.access {
                    Access::Read => wgpu::BufferBindingType::Storage { read_only: true },
                    Access::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                    Access::Uniform => wgpu::BufferBindingType::Uniform,
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect()
}
