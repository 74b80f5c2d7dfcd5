//! The batch engine's device memory and submissions: the buffers every kernel binds (created
//! once, grown when a batch needs more), the uniform each dispatch reads, submitting a command
//! buffer and waiting for it, reading a buffer back, and error scopes around each.

use super::batch::GpuEngine;
use super::bindings::{Binding, BINDINGS};
use super::context::{GpuContext, GpuError};
use crate::model::{Outputs, Params};
use std::time::Duration;
use wgpu::util::DeviceExt;

/// How long one submission may take before we call the device hung.
const SUBMIT_TIMEOUT: Duration = Duration::from_secs(120);

crate::flat_struct! {
    /// The uniform every dispatch reads (its WGSL twin is generated: src/gpu/vocabulary.rs).
    pub struct Control {
        /// Scenarios in the batch.
        pub count: u32,
        /// RK4 steps per dispatch.
        pub max_steps: u32,
        /// The first `record_count` scenarios record histories, every `record_every` output
        /// tick, `record_rows` rows each.
        pub record_count: u32,
        pub record_every: u32,
        pub record_rows: u32,
        /// Padding to 16 bytes (uniform layout).
        pub pad0: u32,
        pub pad1: u32,
        pub pad2: u32,
    }
}

pub(super) struct Buffers {
    pub(super) capacity: usize,
    pub(super) record_floats: usize,
    pub(super) params: wgpu::Buffer,
    // Only the kernels touch the scenario states; held here for their lifetime.
    pub(super) _sims: wgpu::Buffer,
    pub(super) _rings: wgpu::Buffer,
    pub(super) outputs: wgpu::Buffer,
    pub(super) history: wgpu::Buffer,
    pub(super) unfinished: wgpu::Buffer,
    pub(super) control: wgpu::Buffer,
    pub(super) readback: wgpu::Buffer,
    pub(super) counter_readback: wgpu::Buffer,
    pub(super) history_readback: wgpu::Buffer,
    pub(super) bind_group: wgpu::BindGroup,
}

pub(super) fn scoped<T>(
    ctx: &GpuContext,
    filter: wgpu::ErrorFilter,
    f: impl FnOnce() -> T,
) -> (T, Option<wgpu::Error>) {
    let scope = ctx.device.push_error_scope(filter);
    let v = f();
    (v, pollster::block_on(scope.pop()))
}

impl GpuEngine {
    pub(super) fn ensure_buffers(
        &mut self,
        capacity: usize,
        record_floats: usize,
    ) -> Result<(), GpuError> {
        if let Some(b) = &self.buffers {
            if b.capacity >= capacity && b.record_floats >= record_floats {
                return Ok(());
            }
        }
        self.buffers = None;
        let dev = &self.ctx.device;
        let n = capacity as u64;
        let out_bytes = n * std::mem::size_of::<Outputs>() as u64;
        let hist_bytes = (record_floats.max(1) * 4) as u64;
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let buf = |label: &str, size: u64, usage| {
            dev.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        let (b, err) = scoped(&self.ctx, wgpu::ErrorFilter::OutOfMemory, || {
            let params = buf("params", n * std::mem::size_of::<Params>() as u64, storage);
            let sims = buf("sims", n * self.sim_bytes, storage);
            let outputs = buf("outputs", out_bytes, storage);
            let history = buf("history", hist_bytes, storage);
            let unfinished = buf("unfinished", 4, storage);
            let rings = buf("criteria rings", n * self.rings_bytes, storage);
            let control = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("control"),
                contents: bytemuck::bytes_of(&<Control as bytemuck::Zeroable>::zeroed()),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
            let read = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
            let readback = buf("outputs readback", out_bytes, read);
            let counter_readback = buf("counter readback", 4, read);
            let history_readback = buf("history readback", hist_bytes, read);
            let bound = |b: Binding| match b {
                Binding::Params => &params,
                Binding::Sims => &sims,
                Binding::Outputs => &outputs,
                Binding::History => &history,
                Binding::Unfinished => &unfinished,
                Binding::Control => &control,
                Binding::Rings => &rings,
            };
            let entries: Vec<wgpu::BindGroupEntry> = BINDINGS
                .iter()
                .map(|b| wgpu::BindGroupEntry {
                    binding: b.binding as u32,
                    resource: bound(b.binding).as_entire_binding(),
                })
                .collect();
            let bind_group = dev.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("crashsweep"),
                layout: &self.layout,
                entries: &entries,
            });
            Buffers {
                capacity,
                record_floats,
                params,
                _sims: sims,
                _rings: rings,
                outputs,
                history,
                unfinished,
                control,
                readback,
                counter_readback,
                history_readback,
                bind_group,
            }
        });
        if let Some(e) = err {
            return Err(GpuError::Allocation(format!("{capacity} scenarios: {e}")));
        }
        self.ctx.check_health()?;
        self.buffers = Some(b);
        Ok(())
    }

    pub(super) fn submit_and_wait(&self, encoder: wgpu::CommandEncoder) -> Result<(), GpuError> {
        let (idx, err) = scoped(&self.ctx, wgpu::ErrorFilter::Validation, || {
            self.ctx.queue.submit([encoder.finish()])
        });
        if let Some(e) = err {
            return Err(GpuError::Validation(e.to_string()));
        }
        self.ctx
            .device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(idx),
                timeout: Some(SUBMIT_TIMEOUT),
            })
            .map_err(|e| GpuError::Timeout(e.to_string()))?;
        self.ctx.check_health()
    }

    pub(super) fn read(&self, buffer: &wgpu::Buffer, bytes: u64) -> Result<Vec<u8>, GpuError> {
        read_back(&self.ctx, buffer, bytes)
    }
}

/// The first `bytes` of a MAP_READ buffer, once the submissions writing it are done.
pub(super) fn read_back(
    ctx: &GpuContext,
    buffer: &wgpu::Buffer,
    bytes: u64,
) -> Result<Vec<u8>, GpuError> {
    let slice = buffer.slice(..bytes);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    ctx.device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: Some(SUBMIT_TIMEOUT),
        })
        .map_err(|e| GpuError::Timeout(e.to_string()))?;
    rx.recv()
        .map_err(|e| GpuError::Lost(e.to_string()))?
        .map_err(|e| GpuError::Lost(format!("map failed: {e}")))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| GpuError::Lost(format!("map failed: {e:?}")))?
        .to_vec();
    buffer.unmap();
    Ok(data)
}
