//! Single WGSL functions of the model called on the device, so a slip between the twins shows
//! at the function that slipped, not only in whole scenarios (vello keeps a CPU twin per stage
//! for this). A call runs WGSL statements in a one-invocation kernel over the model's assembled
//! source, a shader file optionally replaced (say, scenario.wgsl by y′ = λy to test a pair's
//! tableau alone): `p` holds the given Params, `harness_in` the inputs, and the statements
//! write `harness_out`, which comes back.

use super::buffers::{read_back, scoped};
use super::context::{GpuContext, GpuError};
use super::shader::{validate_wgsl, SHADER_FILES};
use crate::model::Params;
use wgpu::util::DeviceExt;

/// Bindings of the harness, in group 0 beside the batch kernel's (which it does not use).
const HARNESS_BINDINGS: &str = "
@group(0) @binding(100) var<storage, read> harness_params: array<Params>;
@group(0) @binding(101) var<storage, read> harness_in: array<f32>;
@group(0) @binding(102) var<storage, read_write> harness_out: array<f32>;
";

/// The member names of a WGSL struct of the model, in order (for writing a `State` out).
pub fn struct_members(name: &str) -> Vec<String> {
    let src = super::shader::kernel_source();
    let start = src
        .find(&format!("struct {name} {{"))
        .unwrap_or_else(|| panic!("no struct {name}"));
    let body = &src[start..start + src[start..].find('}').expect("struct end")];
    body.lines()
        .skip(1)
        .filter_map(|l| {
            let l = l.split("//").next()?.trim();
            l.split_once(':').map(|(n, _)| n.trim().to_string())
        })
        .filter(|n| !n.is_empty())
        .collect()
}

/// The model's source with `replace` (file name, new text) swapped in, and an entry point
/// `harness` that loads `p` and runs `body`.
pub fn harness_source(replace: &[(&str, &str)], body: &str) -> String {
    let mut s = String::new();
    for (name, text) in SHADER_FILES {
        let text = replace
            .iter()
            .find(|(n, _)| n == name)
            .map_or(*text, |(_, t)| *t);
        s.push_str(&format!("// ---- {name} ----\n{text}\n"));
    }
    s.push_str(HARNESS_BINDINGS);
    s.push_str(&format!(
        "\n@compute @workgroup_size(1)\nfn harness() {{\n    p = harness_params[0];\n{body}\n}}\n"
    ));
    s
}

/// Run `body` (see `harness_source`) once with `params` and `input`; the first `outputs`
/// values of `harness_out`.
pub fn call(
    ctx: &GpuContext,
    replace: &[(&str, &str)],
    body: &str,
    params: &Params,
    input: &[f32],
    outputs: usize,
) -> Result<Vec<f32>, GpuError> {
    let src = harness_source(replace, body);
    validate_wgsl(&src).map_err(GpuError::Shader)?;
    let dev = &ctx.device;
    let ((pipeline, buffers), err) = scoped(ctx, wgpu::ErrorFilter::Validation, || {
        let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("harness"),
            source: wgpu::ShaderSource::Wgsl(src.as_str().into()),
        });
        let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("harness"),
            layout: None,
            module: &module,
            entry_point: Some("harness"),
            compilation_options: Default::default(),
            cache: None,
        });
        let storage = |label: &str, bytes: &[u8]| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            })
        };
        let input = if input.is_empty() { &[0.0][..] } else { input };
        let p = storage("harness params", bytemuck::bytes_of(params));
        let i = storage("harness in", bytemuck::cast_slice(input));
        let o = storage("harness out", &vec![0u8; outputs.max(1) * 4]);
        let read = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("harness readback"),
            size: (outputs.max(1) * 4) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        (pipeline, (p, i, o, read))
    });
    if let Some(e) = err {
        return Err(GpuError::Shader(e.to_string()));
    }
    let (p, i, o, read) = buffers;
    let (_, err) = scoped(ctx, wgpu::ErrorFilter::Validation, || {
        let entries = [(100, &p), (101, &i), (102, &o)].map(|(binding, b)| wgpu::BindGroupEntry {
            binding,
            resource: b.as_entire_binding(),
        });
        let group = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("harness"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        let mut enc = dev.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        enc.copy_buffer_to_buffer(&o, 0, &read, 0, read.size());
        ctx.queue.submit([enc.finish()])
    });
    if let Some(e) = err {
        return Err(GpuError::Validation(e.to_string()));
    }
    let out: Vec<f32> = bytemuck::pod_collect_to_vec(&read_back(ctx, &read, read.size())?);
    Ok(out[..outputs].to_vec())
}
