//! The GPU batch engine: one invocation per scenario, the time loop split over dispatches of at
//! most `steps_per_dispatch` RK4 steps with each scenario's `Sim` kept in a storage buffer.
//! Buffers are created once and reused for every batch; each kernel is built the first time a
//! run needs it (`Kernel`).

use super::buffers::{scoped, Buffers, Control};
use super::context::{GpuContext, GpuError};
use super::kernels::{workgroup_for, Kernel, PASS_ALL, PASS_CONTACT, PASS_PRECRASH, PASS_SOLVE};
use super::shader::{kernel_source, struct_layout, validate_wgsl};
use crate::model::history::HISTORY_CHANNELS;
use crate::model::method::Method;
use crate::model::schedule::solve_iterations;
use crate::model::{Outputs, Params};
use std::collections::HashMap;
use std::sync::atomic::Ordering;

/// See `RunOptions::steps_per_dispatch`.
pub const DEFAULT_STEPS_PER_DISPATCH: u32 = 250;

/// See `RunOptions::memory_budget_bytes`: 512 MiB, a quarter of the smallest discrete GPUs'.
pub const DEFAULT_MEMORY_BUDGET_MIB: u64 = 512;

/// How a batch run is cut up and what it records.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// RK4 steps per dispatch. lavapipe silently ends shader loops after 65,535 iterations,
    /// counted together: measured here, 1,000 steps per dispatch cut the UPC's fuzzy grid loop
    /// (outputs off by 1e-3, step counts unchanged), 500 and 611 were exact; 250 keeps a margin.
    /// Short dispatches also keep desktop drivers' watchdogs away.
    pub steps_per_dispatch: u32,
    /// Scenarios per batch; `None` sizes batches from the device's limits and the memory
    /// budget.
    pub batch_size: Option<usize>,
    /// The device memory a batch's buffers may take (`--gpu-memory-mib`): an automatic batch
    /// holds at most this over `GpuEngine::bytes_per_scenario` scenarios. Histories come on
    /// top (`eval::HISTORY_BUDGET_BYTES` bounds them).
    pub memory_budget_bytes: u64,
    /// Record histories of the first `record` scenarios (all in the first batch).
    pub record: usize,
    /// Keep every n-th output sample of those histories (1 = all, at the config's output rate).
    pub record_every: u32,
    /// Run the schedule as kernel.wgsl's three specialised passes (speed solve, pre-crash,
    /// contact) rather than one kernel for all of it (PASS_ALL). The results are bit-identical;
    /// `false` exists to prove that.
    pub passes: bool,
    /// Lay the batch out by `gpu::order::lane_order` before it is dispatched (in
    /// `backend::Runner`), so that a workgroup's lanes hold scenarios of one control class and of
    /// similar length. Every result is tied to its scenario's index, so the outputs are
    /// bit-identical either way; `false` exists to prove that and to measure the gain
    /// (benches/gpu_scenarios.rs, backend `gpu-unordered`).
    pub lane_order: bool,
    /// Checked after every dispatch: once set, the run ends with `GpuError::Stopped` (the
    /// Python package's Ctrl-C; `backend::StopFlag` is this type).
    pub stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            steps_per_dispatch: DEFAULT_STEPS_PER_DISPATCH,
            batch_size: None,
            memory_budget_bytes: DEFAULT_MEMORY_BUDGET_MIB << 20,
            record: 0,
            record_every: 1,
            passes: true,
            lane_order: true,
            stop: None,
        }
    }
}

/// Results in input order; histories as SI rows (see `model::history`).
pub struct GpuRun {
    pub outputs: Vec<Outputs>,
    pub histories: Vec<Vec<[f32; HISTORY_CHANNELS]>>,
    pub dispatches: usize,
    /// Of those, dispatches of the speed-solve pass (none without `RunOptions::passes`).
    pub solve_dispatches: usize,
}

pub struct GpuEngine {
    pub ctx: GpuContext,
    /// The kernels built so far. Each is built the first time a batch needs it, those a run
    /// needs side by side on their own threads: on lavapipe one costs seconds of LLVM, and a
    /// sweep needs three or four of the twenty the shader can be specialised into.
    pub(super) kernels: HashMap<Kernel, wgpu::ComputePipeline>,
    pub(super) shader: wgpu::ShaderModule,
    pub(super) pipeline_layout: wgpu::PipelineLayout,
    pub(super) layout: wgpu::BindGroupLayout,
    pub(super) sim_bytes: u64,
    pub(super) rings_bytes: u64,
    pub(super) workgroup: u32,
    pub(super) buffers: Option<Buffers>,
}

impl GpuEngine {
    /// Validate the shaders (naga, for a readable error), then build the pipelines.
    pub fn new(ctx: GpuContext) -> Result<Self, GpuError> {
        Self::from_source(ctx, &kernel_source())
    }

    /// As `new`, from a given WGSL source (tests feed it broken shaders).
    pub fn from_source(ctx: GpuContext, src: &str) -> Result<Self, GpuError> {
        let module = validate_wgsl(src).map_err(GpuError::Shader)?;
        let span = |name: &str| {
            struct_layout(&module, name)
                .map(|(_, span)| span as u64)
                .ok_or_else(|| GpuError::Shader(format!("no {name} struct")))
        };
        let (sim_bytes, rings_bytes) = (span("Sim")?, span("Rings")?);
        let workgroup = workgroup_for(ctx.summary.device_type);
        let ((shader, (layout, pipeline_layout)), err) =
            scoped(&ctx, wgpu::ErrorFilter::Validation, || {
                let shader = ctx
                    .device
                    .create_shader_module(wgpu::ShaderModuleDescriptor {
                        label: Some("crashsweep model"),
                        source: wgpu::ShaderSource::Wgsl(src.into()),
                    });
                let entries = super::bindings::layout_entries();
                let layout =
                    ctx.device
                        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                            label: Some("crashsweep bindings"),
                            entries: &entries,
                        });
                let pl = ctx
                    .device
                    .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                        label: Some("crashsweep"),
                        bind_group_layouts: &[Some(&layout)],
                        immediate_size: 0,
                    });
                (shader, (layout, pl))
            });
        if let Some(e) = err {
            return Err(GpuError::Shader(e.to_string()));
        }
        ctx.check_health()?;
        Ok(Self {
            ctx,
            kernels: HashMap::new(),
            shader,
            pipeline_layout,
            layout,
            sim_bytes,
            rings_bytes,
            workgroup,
            buffers: None,
        })
    }

    /// Invocations per workgroup of this adapter's pipelines.
    pub fn workgroup_size(&self) -> usize {
        self.workgroup as usize
    }

    pub fn adapter_name(&self) -> &str {
        &self.ctx.summary.name
    }

    /// Device memory one scenario of a batch takes: its parameters, state and criteria rings,
    /// its outputs and their readback copy.
    pub fn bytes_per_scenario(&self) -> u64 {
        std::mem::size_of::<Params>() as u64
            + self.sim_bytes
            + self.rings_bytes
            + 2 * std::mem::size_of::<Outputs>() as u64
    }

    /// The batch an automatic size takes within `budget_bytes`: the device's limit or what fits
    /// in the budget, the smaller (at least one workgroup).
    pub fn batch_within(&self, budget_bytes: u64) -> usize {
        let by_budget = (budget_bytes / self.bytes_per_scenario().max(1)) as usize;
        self.max_batch().min(by_budget.max(self.workgroup as usize))
    }

    /// The largest batch the device's binding and buffer limits allow.
    pub fn max_batch(&self) -> usize {
        let l = &self.ctx.limits;
        let per_binding = l.max_storage_buffer_binding_size.min(l.max_buffer_size);
        let widest = self
            .sim_bytes
            .max(self.rings_bytes)
            .max(std::mem::size_of::<Params>() as u64)
            .max(std::mem::size_of::<Outputs>() as u64);
        let by_memory = (per_binding / widest) as usize;
        let by_grid = l.max_compute_workgroups_per_dimension as usize * self.workgroup as usize;
        by_memory.min(by_grid).max(1)
    }

    /// Integrate every scenario; `progress(done)` is called after every dispatch with the work
    /// done so far in scenarios (fractional: scenarios of a batch advance together).
    pub fn run(
        &mut self,
        params: &[Params],
        opts: &RunOptions,
        progress: &mut dyn FnMut(f64),
    ) -> Result<GpuRun, GpuError> {
        let method = params.first().map_or(Method::Rk4, Method::of);
        if params
            .iter()
            .any(|p| Method::of(p).adaptive() != method.adaptive())
        {
            return Err(GpuError::Unfinished(
                "a batch mixes integrators (schedule.method): run one method per call".into(),
            ));
        }
        if params.iter().any(|p| Method::of(p) != method) {
            return Err(GpuError::Unfinished(
                "a batch mixes pre-crash pairs (schedule.precrash_pair): run one per call".into(),
            ));
        }
        let mut batch = opts
            .batch_size
            .unwrap_or_else(|| self.batch_within(opts.memory_budget_bytes))
            .min(self.max_batch())
            .min(params.len().max(1));
        if opts.record > batch {
            batch = opts.record.min(self.max_batch());
        }
        let rows = params
            .iter()
            .take(opts.record)
            .map(|p| record_rows(p, opts.record_every))
            .max()
            .unwrap_or(0);
        let record_floats = opts.record * rows as usize * HISTORY_CHANNELS;
        // A refused allocation halves the batch until it fits.
        loop {
            match self.ensure_buffers(batch, record_floats) {
                Ok(()) => break,
                Err(GpuError::Allocation(_))
                    if batch > opts.record.max(self.workgroup as usize) =>
                {
                    batch /= 2
                }
                Err(e) => return Err(e),
            }
        }
        let mut out = GpuRun {
            outputs: Vec::with_capacity(params.len()),
            histories: Vec::new(),
            dispatches: 0,
            solve_dispatches: 0,
        };
        // Every kernel the batches will dispatch, built before the first (in parallel).
        let mut needed = Vec::new();
        for (bi, chunk) in params.chunks(batch).enumerate() {
            let record = bi == 0 && opts.record.min(chunk.len()) > 0;
            needed.extend(Kernel::for_batch(chunk, opts.passes, record));
        }
        self.build_kernels(&needed)?;
        for (bi, chunk) in params.chunks(batch).enumerate() {
            let record = if bi == 0 {
                opts.record.min(chunk.len())
            } else {
                0
            };
            let before = out.outputs.len() as f64;
            let part = self.run_batch(chunk, opts, record, rows, &mut |done| {
                progress(before + done)
            })?;
            out.outputs.extend(part.outputs);
            out.histories.extend(part.histories);
            out.dispatches += part.dispatches;
            out.solve_dispatches += part.solve_dispatches;
        }
        Ok(out)
    }

    fn run_batch(
        &self,
        params: &[Params],
        opts: &RunOptions,
        record: usize,
        rows: u32,
        progress: &mut dyn FnMut(f64),
    ) -> Result<GpuRun, GpuError> {
        let b = self.buffers.as_ref().expect("buffers allocated");
        let n = params.len();
        let q = &self.ctx.queue;
        q.write_buffer(&b.params, 0, bytemuck::cast_slice(params));
        // A step of the method weighs its attempt weight in RK4 steps of lavapipe's loop
        // budget.
        let method = params.first().map_or(Method::Rk4, Method::of);
        let per_dispatch = method.steps_per_dispatch(opts.steps_per_dispatch);
        let control = Control {
            count: n as u32,
            max_steps: per_dispatch,
            record_count: record as u32,
            record_every: opts.record_every.max(1),
            record_rows: rows,
            pad0: 0,
            pad1: 0,
            pad2: 0,
        };
        q.write_buffer(&b.control, 0, bytemuck::bytes_of(&control));
        let groups = (n as u32).div_ceil(self.workgroup);
        let dispatch = |enc: &mut wgpu::CommandEncoder, pipeline: &wgpu::ComputePipeline| {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: None,
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &b.bind_group, &[]);
            pass.dispatch_workgroups(groups, 1, 1);
        };
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        dispatch(&mut enc, self.kernel(Kernel::INIT));
        self.submit_and_wait(enc)?;
        // Enough dispatches, in each pass, for the longest possible schedule; then it is a bug,
        // not a wait.
        let bound = params
            .iter()
            .map(|p| Method::of(p).max_steps(p))
            .max()
            .unwrap_or(0);
        let max_dispatches = (bound / control.max_steps as u64 + 2) as usize;
        // Until `left` is 0: the speed-solve pass counts the scenarios still in the solve's
        // non-final iterations, the general kernel those not done.
        let run_until_none_left = |pipeline: &wgpu::ComputePipeline,
                                   dispatches: &mut usize,
                                   report: &mut dyn FnMut(u32)|
         -> Result<(), GpuError> {
            for _ in 0..=max_dispatches {
                let mut enc = self.ctx.device.create_command_encoder(&Default::default());
                enc.clear_buffer(&b.unfinished, 0, None);
                dispatch(&mut enc, pipeline);
                enc.copy_buffer_to_buffer(&b.unfinished, 0, &b.counter_readback, 0, 4);
                self.submit_and_wait(enc)?;
                *dispatches += 1;
                let left = u32::from_le_bytes(
                    self.read(&b.counter_readback, 4)?[..4]
                        .try_into()
                        .expect("4 bytes"),
                );
                report(left);
                if left == 0 {
                    return Ok(());
                }
                if opts
                    .stop
                    .as_ref()
                    .is_some_and(|s| s.load(Ordering::Relaxed))
                {
                    return Err(GpuError::Stopped);
                }
            }
            Err(GpuError::Unfinished(format!(
                "scenarios still running after {dispatches} dispatches"
            )))
        };
        // Progress as work: every dispatch advances each scenario still running by up to
        // `max_steps` steps, against the steps the batch is expected to take; never less than
        // the scenarios finished, never all of them before they are.
        let expected: f64 = params
            .iter()
            .map(|p| Method::of(p).expected_steps(p) as f64)
            .sum();
        let per_dispatch = control.max_steps as f64;
        let work = std::cell::Cell::new(0.0f64);
        let running = std::cell::Cell::new(n as u32);
        let advance = |left: u32, finished: usize, progress: &mut dyn FnMut(f64)| {
            work.set(work.get() + per_dispatch * running.get() as f64);
            running.set(left);
            let estimate = (n as f64 * work.get() / expected.max(1.0)).min(n as f64 - 0.5);
            let floor = finished as f64;
            progress(if left == 0 && finished == n {
                n as f64
            } else {
                estimate.max(floor)
            });
        };
        let rec = record > 0;
        let advance_in = |pass, record| self.kernel(Kernel::advance(params, pass, record));
        let mut solve_dispatches = 0;
        let mut dispatches = 0;
        if opts.passes {
            if params.iter().any(|p| solve_iterations(p) > 1) {
                running.set(params.iter().filter(|p| solve_iterations(p) > 1).count() as u32);
                run_until_none_left(
                    advance_in(PASS_SOLVE, false),
                    &mut solve_dispatches,
                    &mut |left| advance(left, 0, progress),
                )?;
            }
            dispatches = solve_dispatches;
            running.set(n as u32);
            run_until_none_left(
                advance_in(PASS_PRECRASH, rec),
                &mut dispatches,
                &mut |left| advance(left, 0, progress),
            )?;
            running.set(n as u32);
            run_until_none_left(
                advance_in(PASS_CONTACT, rec),
                &mut dispatches,
                &mut |left| advance(left, n - left as usize, progress),
            )?;
        } else {
            run_until_none_left(advance_in(PASS_ALL, rec), &mut dispatches, &mut |left| {
                advance(left, n - left as usize, progress)
            })?;
        }
        let out_bytes = (n * std::mem::size_of::<Outputs>()) as u64;
        let hist_floats = record * rows as usize * HISTORY_CHANNELS;
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(&b.outputs, 0, &b.readback, 0, out_bytes);
        if hist_floats > 0 {
            enc.copy_buffer_to_buffer(
                &b.history,
                0,
                &b.history_readback,
                0,
                (hist_floats * 4) as u64,
            );
        }
        self.submit_and_wait(enc)?;
        let outputs: Vec<Outputs> =
            bytemuck::pod_collect_to_vec(&self.read(&b.readback, out_bytes)?);
        let mut histories = Vec::new();
        if hist_floats > 0 {
            let floats: Vec<f32> = bytemuck::pod_collect_to_vec(
                &self.read(&b.history_readback, (hist_floats * 4) as u64)?,
            );
            for (s, p) in params.iter().enumerate().take(record) {
                let rows_of = record_rows(p, control.record_every) as usize;
                let base = s * rows as usize * HISTORY_CHANNELS;
                histories.push(
                    (0..rows_of)
                        .map(|r| {
                            let at = base + r * HISTORY_CHANNELS;
                            floats[at..at + HISTORY_CHANNELS].try_into().expect("row")
                        })
                        .collect(),
                );
            }
        }
        Ok(GpuRun {
            outputs,
            histories,
            dispatches,
            solve_dispatches,
        })
    }
}

/// History rows of one scenario: every output tick from t0 to t_end, thinned by `every`.
pub fn record_rows(p: &Params, every: u32) -> u32 {
    let samples = p.total_ticks / p.output_ticks + 1;
    samples.div_ceil(every.max(1))
}
