//! The GPU batch engine: one invocation per scenario, the time loop split over dispatches of at
//! most `steps_per_dispatch` RK4 steps with each scenario's `Sim` kept in a storage buffer.
//! Buffers are created once and reused for every batch; each kernel is built the first time a
//! run needs it (`Kernel`).

use super::bindings::{Binding, BINDINGS};
use super::context::{GpuContext, GpuError};
use super::shader::{kernel_source, struct_layout, validate_wgsl};
use crate::model::history::HISTORY_CHANNELS;
use crate::model::params::{METHOD_DP5, PRECRASH_PAIR_BS3};
use crate::model::schedule::solve_iterations;
use crate::model::{Outputs, Params};
use std::collections::HashMap;
use std::time::Duration;
use wgpu::util::DeviceExt;

/// How long one submission may take before we call the device hung.
const SUBMIT_TIMEOUT: Duration = Duration::from_secs(120);

/// See `RunOptions::steps_per_dispatch`.
pub const DEFAULT_STEPS_PER_DISPATCH: u32 = 250;

/// RK4 steps an adaptive attempt counts as against `steps_per_dispatch` (see `run_batch`):
/// the default 250 gives 15 attempts per dispatch, under 30,000 shader loop iterations at the
/// worst (12-step event bisections over the rail curves and contacts, the peak searches; a
/// controller sample's fuzzy centroid, 530 iterations when this was set, is now 16), under half
/// lavapipe's 65,535.
pub const DP5_ATTEMPT_WEIGHT: u32 = 16;

/// How a batch run is cut up and what it records.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// RK4 steps per dispatch. lavapipe silently ends shader loops after 65,535 iterations,
    /// counted together: measured here, 1,000 steps per dispatch cut the UPC's fuzzy grid loop
    /// (outputs off by 1e-3, step counts unchanged), 500 and 611 were exact; 250 keeps a margin.
    /// Short dispatches also keep desktop drivers' watchdogs away.
    pub steps_per_dispatch: u32,
    /// Scenarios per batch; `None` sizes batches from the device's limits.
    pub batch_size: Option<usize>,
    /// Record histories of the first `record` scenarios (all in the first batch).
    pub record: usize,
    /// Keep every n-th output sample of those histories (1 = all, at the config's output rate).
    pub record_every: u32,
    /// Run the schedule as kernel.wgsl's three specialised passes (speed solve, pre-crash,
    /// contact) rather than one kernel for all of it (PASS_ALL). The results are bit-identical;
    /// `false` exists to prove that.
    pub passes: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            steps_per_dispatch: DEFAULT_STEPS_PER_DISPATCH,
            batch_size: None,
            record: 0,
            record_every: 1,
            passes: true,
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

struct Buffers {
    capacity: usize,
    record_floats: usize,
    params: wgpu::Buffer,
    // Only the kernels touch the scenario states; held here for their lifetime.
    _sims: wgpu::Buffer,
    _rings: wgpu::Buffer,
    outputs: wgpu::Buffer,
    history: wgpu::Buffer,
    unfinished: wgpu::Buffer,
    control: wgpu::Buffer,
    readback: wgpu::Buffer,
    counter_readback: wgpu::Buffer,
    history_readback: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

/// kernel.wgsl's `override PASS` values (generated into shaders/constants.wgsl).
pub const PASS_ALL: u32 = 0;
pub const PASS_SOLVE: u32 = 1;
pub const PASS_PRECRASH: u32 = 2;
pub const PASS_CONTACT: u32 = 3;

/// One kernel of the shader as its pipeline constants specialise it (kernel.wgsl): the entry
/// point, the integrator (`ADAPTIVE`) and the adaptive one's pair before contact
/// (`PRECRASH_BS3`), the part of the schedule (`PASS`), and whether it records histories.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Kernel {
    init: bool,
    adaptive: bool,
    precrash_bs3: bool,
    pass: u32,
    record: bool,
}

impl Kernel {
    /// `init` (sim_new reads the method from Params: one kernel serves every integrator).
    const INIT: Kernel = Kernel {
        init: true,
        adaptive: false,
        precrash_bs3: false,
        pass: PASS_ALL,
        record: false,
    };

    /// `advance` for a batch of `params` (one method, one pair) in `pass`.
    fn advance(params: &[Params], pass: u32, record: bool) -> Kernel {
        let first = params.first();
        let adaptive = first.is_some_and(|p| p.method == METHOD_DP5);
        Kernel {
            init: false,
            adaptive,
            precrash_bs3: adaptive && first.is_some_and(|p| p.precrash_pair == PRECRASH_PAIR_BS3),
            pass,
            record,
        }
    }

    /// The kernels a batch of `params` dispatches (see `run_batch`).
    fn for_batch(params: &[Params], passes: bool, record: bool) -> Vec<Kernel> {
        let mut v = vec![Kernel::INIT];
        if !passes {
            v.push(Kernel::advance(params, PASS_ALL, record));
            return v;
        }
        if params.iter().any(|p| solve_iterations(p) > 1) {
            v.push(Kernel::advance(params, PASS_SOLVE, false));
        }
        v.push(Kernel::advance(params, PASS_PRECRASH, record));
        v.push(Kernel::advance(params, PASS_CONTACT, record));
        v
    }
}

pub struct GpuEngine {
    pub ctx: GpuContext,
    /// The kernels built so far. Each is built the first time a batch needs it, those a run
    /// needs side by side on their own threads: on lavapipe one costs seconds of LLVM, and a
    /// sweep needs three or four of the twenty the shader can be specialised into.
    kernels: HashMap<Kernel, wgpu::ComputePipeline>,
    shader: wgpu::ShaderModule,
    pipeline_layout: wgpu::PipelineLayout,
    layout: wgpu::BindGroupLayout,
    sim_bytes: u64,
    rings_bytes: u64,
    workgroup: u32,
    buffers: Option<Buffers>,
}

/// Invocations per workgroup for an adapter (see kernel.wgsl's WORKGROUP_SIZE).
fn workgroup_for(device_type: wgpu::DeviceType) -> u32 {
    if device_type == wgpu::DeviceType::Cpu {
        16
    } else {
        64
    }
}

/// The pipeline of one kernel.
fn build_kernel(
    ctx: &GpuContext,
    shader: &wgpu::ShaderModule,
    pl: &wgpu::PipelineLayout,
    workgroup: u32,
    k: Kernel,
) -> wgpu::ComputePipeline {
    let flag = |on: bool| if on { 1.0 } else { 0.0 };
    let constants = [
        ("RECORD_HISTORY", flag(k.record)),
        ("PASS", k.pass as f64),
        ("WORKGROUP_SIZE", workgroup as f64),
        ("ADAPTIVE", flag(k.adaptive)),
        ("PRECRASH_BS3", flag(k.precrash_bs3)),
    ];
    let entry = if k.init { "init" } else { "advance" };
    ctx.device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(pl),
            module: shader,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            },
            cache: None,
        })
}

fn scoped<T>(
    ctx: &GpuContext,
    filter: wgpu::ErrorFilter,
    f: impl FnOnce() -> T,
) -> (T, Option<wgpu::Error>) {
    let scope = ctx.device.push_error_scope(filter);
    let v = f();
    (v, pollster::block_on(scope.pop()))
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

    fn ensure_buffers(&mut self, capacity: usize, record_floats: usize) -> Result<(), GpuError> {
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

    fn submit_and_wait(&self, encoder: wgpu::CommandEncoder) -> Result<(), GpuError> {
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

    fn read(&self, buffer: &wgpu::Buffer, bytes: u64) -> Result<Vec<u8>, GpuError> {
        let slice = buffer.slice(..bytes);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.ctx
            .device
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

    /// Build the kernels of `needed` not built yet, each on its own thread (lavapipe compiles
    /// a pipeline on the calling thread), each thread in its own error scope.
    fn build_kernels(&mut self, needed: &[Kernel]) -> Result<(), GpuError> {
        let mut missing: Vec<Kernel> = Vec::new();
        for k in needed {
            if !self.kernels.contains_key(k) && !missing.contains(k) {
                missing.push(*k);
            }
        }
        let (ctx, shader, pl, wg) = (
            &self.ctx,
            &self.shader,
            &self.pipeline_layout,
            self.workgroup,
        );
        let built: Vec<(Kernel, wgpu::ComputePipeline, Option<wgpu::Error>)> =
            std::thread::scope(|s| {
                let handles: Vec<_> = missing
                    .iter()
                    .map(|&k| {
                        s.spawn(move || {
                            let (p, err) = scoped(ctx, wgpu::ErrorFilter::Validation, || {
                                build_kernel(ctx, shader, pl, wg, k)
                            });
                            (k, p, err)
                        })
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("pipeline thread"))
                    .collect()
            });
        for (k, p, err) in built {
            if let Some(e) = err {
                return Err(GpuError::Shader(e.to_string()));
            }
            self.kernels.insert(k, p);
        }
        Ok(())
    }

    /// A kernel `build_kernels` has built.
    fn kernel(&self, k: Kernel) -> &wgpu::ComputePipeline {
        self.kernels.get(&k).expect("kernel built before the batch")
    }

    /// Integrate every scenario; `progress(done)` is called after every dispatch with the work
    /// done so far in scenarios (fractional: scenarios of a batch advance together).
    pub fn run(
        &mut self,
        params: &[Params],
        opts: &RunOptions,
        progress: &mut dyn FnMut(f64),
    ) -> Result<GpuRun, GpuError> {
        let adaptive = params.first().is_some_and(|p| p.method == METHOD_DP5);
        if params.iter().any(|p| (p.method == METHOD_DP5) != adaptive) {
            return Err(GpuError::Unfinished(
                "a batch mixes integrators (schedule.method): run one method per call".into(),
            ));
        }
        let pair = params.first().map_or(0, |p| p.precrash_pair);
        if adaptive && params.iter().any(|p| p.precrash_pair != pair) {
            return Err(GpuError::Unfinished(
                "a batch mixes pre-crash pairs (schedule.precrash_pair): run one per call".into(),
            ));
        }
        let mut batch = opts
            .batch_size
            .unwrap_or(usize::MAX)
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
        let adaptive = params.first().is_some_and(|p| p.method == METHOD_DP5);
        // An adaptive attempt weighs about DP5_ATTEMPT_WEIGHT RK4 steps in lavapipe's loop
        // budget (seven right-hand sides, a controller sample, event, extremum and peak
        // searches, the grid samples inside the step).
        let per_dispatch = if adaptive {
            (opts.steps_per_dispatch / DP5_ATTEMPT_WEIGHT).max(1)
        } else {
            opts.steps_per_dispatch.max(1)
        };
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
        let bound = params.iter().map(max_steps).max().unwrap_or(0);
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
            }
            Err(GpuError::Unfinished(format!(
                "scenarios still running after {dispatches} dispatches"
            )))
        };
        // Progress as work: every dispatch advances each scenario still running by up to
        // `max_steps` steps, against the steps the batch is expected to take; never less than
        // the scenarios finished, never all of them before they are.
        let expected: f64 = params.iter().map(|p| expected_steps(p) as f64).sum();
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

/// The RK4 steps (adaptive attempts) a scenario is expected to take, for progress reports only: every solve
/// iteration's pre-crash steps, then the fine step through the occupant window (or the fine
/// hold after a typical 0.1 s of rail contact, if longer), the post step after.
pub fn expected_steps(p: &Params) -> u64 {
    if p.method == METHOD_DP5 {
        // Adaptive attempts, roughly: the controllers' samples are landed on while they act,
        // about 800 steps through the crash otherwise (progress reports only).
        let controlled = p.abs_on != 0 || p.upc_on != 0;
        let runs = solve_iterations(p).min(3) as u64;
        let pre = if controlled {
            (p.precrash_ticks / p.controller_ticks.max(1)) as u64
        } else {
            50
        };
        let post = if controlled {
            ((p.total_ticks - p.precrash_ticks) / p.controller_ticks.max(1)) as u64
        } else {
            300
        };
        return pre * runs + 800 + post;
    }
    let pre = (p.precrash_ticks / p.pre_step_ticks.max(1)) as u64 * solve_iterations(p) as u64;
    let after = (p.total_ticks - p.precrash_ticks) as u64;
    let typical_rails_off = (0.1 / p.tick_s as f64) as u64;
    let fine = (p.occupant_window_end_tick.saturating_sub(p.precrash_ticks) as u64)
        .max(typical_rails_off + p.fine_hold_ticks as u64)
        .min(after);
    pre + fine + (after - fine) / p.post_step_ticks.max(1) as u64
}

/// An upper bound of the RK4 steps a scenario can take (all solve iterations, the crash phase
/// at the fine step throughout), or of its adaptive attempts.
pub fn max_steps(p: &Params) -> u64 {
    if p.method == METHOD_DP5 {
        // Attempts are capped per scenario (STATUS_STEP_CAP past it).
        return p.max_attempts as u64 + 2;
    }
    let pre = (p.precrash_ticks / p.pre_step_ticks) as u64 * p.v0_iterations.max(1) as u64;
    pre + (p.total_ticks - p.precrash_ticks) as u64 + 2
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::{METHOD_RK4, PRECRASH_PAIR_DP5};

    fn params(method: u32, pair: u32, abs: u32) -> Params {
        let mut p: Params = bytemuck::Zeroable::zeroed();
        p.method = method;
        p.precrash_pair = pair;
        p.abs_on = abs;
        p.v0_iterations = 4;
        p
    }

    #[test]
    fn a_batch_needs_only_the_kernels_it_dispatches() {
        let braking = [params(METHOD_DP5, PRECRASH_PAIR_BS3, 1)];
        let k = Kernel::for_batch(&braking, true, false);
        assert_eq!(k.len(), 4, "init, solve, pre-crash, contact: {k:?}");
        assert_eq!(k[0], Kernel::INIT);
        assert!(k[1..]
            .iter()
            .all(|k| k.adaptive && k.precrash_bs3 && !k.record));
        let passes: Vec<u32> = k[1..].iter().map(|k| k.pass).collect();
        assert_eq!(passes, [PASS_SOLVE, PASS_PRECRASH, PASS_CONTACT]);
        // A rolling car has no speed solve; a recording batch records in the passes that
        // observe (the solve observes nothing).
        let rolling = [params(METHOD_DP5, PRECRASH_PAIR_DP5, 0)];
        let k = Kernel::for_batch(&rolling, true, true);
        assert_eq!(k.len(), 3);
        assert!(k[1..].iter().all(|k| k.record && !k.precrash_bs3));
        // RK4 has no pre-crash pair; one kernel for the whole schedule without passes.
        let rk4 = [params(METHOD_RK4, PRECRASH_PAIR_BS3, 1)];
        let k = Kernel::for_batch(&rk4, false, false);
        assert_eq!(k.len(), 2);
        assert!(!k[1].adaptive && !k[1].precrash_bs3 && k[1].pass == PASS_ALL);
    }
}
