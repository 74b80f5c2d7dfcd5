//! Choosing where scenarios run: the CPU reference path (rayon) or the GPU engine (wgpu), with
//! `auto` taking a working adapter when there is one and falling back to the CPU otherwise.

use crate::catalogue::history::History;
use crate::cpu::{self, Precision};
use crate::gpu::order::lane_order;
use crate::gpu::{GpuContext, GpuEngine, GpuError, RunOptions};
use crate::model::history::HISTORY_CHANNELS;
use crate::model::{Outputs, Params};
use rayon::prelude::*;

#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum BackendChoice {
    Auto,
    Cpu,
    Gpu,
}

/// What the user asked for.
#[derive(Debug, Clone)]
pub struct BackendSpec {
    pub choice: BackendChoice,
    pub adapter: Option<String>,
    /// Float type of the CPU path (the GPU path is f32).
    pub precision: Precision,
    pub gpu: RunOptions,
    /// A calibration of this machine (`crashsweep devices --calibrate`): lets `auto` take a CPU
    /// device (lavapipe) where it measured faster than the CPU path.
    pub measured: Option<Measured>,
}

impl Default for BackendSpec {
    fn default() -> Self {
        Self {
            choice: BackendChoice::Cpu,
            adapter: None,
            precision: Precision::F64,
            gpu: RunOptions::default(),
            measured: None,
        }
    }
}

/// Both paths timed on one machine over the same scenarios.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Measured {
    /// The adapter measured (its name as wgpu reports it).
    pub adapter: String,
    pub cpu_scenarios_per_s: f64,
    pub gpu_scenarios_per_s: f64,
}

impl Measured {
    /// What a calibration found, as `auto`'s reason lines give it.
    fn figures(&self) -> String {
        format!(
            "measured {:.0} scenarios/s here against {:.0} on the CPU path",
            self.gpu_scenarios_per_s, self.cpu_scenarios_per_s
        )
    }
}

/// A request to stop a run, shared with whoever may make it (the Python package's Ctrl-C):
/// checked between scenarios on the CPU path and after every dispatch on the GPU path.
pub type StopFlag = std::sync::Arc<std::sync::atomic::AtomicBool>;

/// How often a CPU run reports its progress.
pub const PROGRESS_PERIOD: std::time::Duration = std::time::Duration::from_millis(200);

/// Outputs in input order, and the histories asked for.
pub struct RunResult {
    pub outputs: Vec<Outputs>,
    pub histories: Vec<History>,
}

pub enum Runner {
    Cpu(Precision),
    Gpu(Box<GpuEngine>, RunOptions),
}

impl Runner {
    /// Open the backend; with `auto`, a GPU failure becomes a one-line notice and the CPU path.
    pub fn open(spec: &BackendSpec) -> Result<(Self, Option<String>), GpuError> {
        let gpu = || -> Result<Self, GpuError> {
            let ctx = GpuContext::open(spec.adapter.as_deref())?;
            Ok(Runner::Gpu(
                Box::new(GpuEngine::new(ctx)?),
                spec.gpu.clone(),
            ))
        };
        match spec.choice {
            BackendChoice::Cpu => Ok((Runner::Cpu(spec.precision), None)),
            BackendChoice::Gpu => Ok((gpu()?, None)),
            BackendChoice::Auto => {
                let unavailable = |e: GpuError| {
                    Ok((
                        Runner::Cpu(spec.precision),
                        Some(format!(
                            "notice: GPU path unavailable ({e}); using the CPU path"
                        )),
                    ))
                };
                let ctx = match GpuContext::open(spec.adapter.as_deref()) {
                    Ok(ctx) => ctx,
                    Err(e) => return unavailable(e),
                };
                // A CPU device (a software rasteriser such as lavapipe) runs the kernel on the
                // cores the CPU path would use: slower than it on some machines (AMD EPYC of
                // this project: 167 against 231 scenarios/s), faster on others (Intel Xeon). It
                // is taken only where a calibration of this machine measured it faster, or
                // where --adapter names it.
                let summary = ctx.summary.clone();
                let measured = spec.measured.as_ref().filter(|m| m.adapter == summary.name);
                let cpu_device = summary.device_type == wgpu::DeviceType::Cpu;
                let measured_faster =
                    measured.is_some_and(|m| m.gpu_scenarios_per_s > m.cpu_scenarios_per_s);
                if cpu_device && spec.adapter.is_none() && !measured_faster {
                    let why = measured.map(Measured::figures).unwrap_or_else(|| {
                        "not measured faster than the CPU path on this machine (`crashsweep \
                         devices --calibrate` times both)"
                            .into()
                    });
                    return Ok((
                        Runner::Cpu(spec.precision),
                        Some(format!(
                            "auto: the CPU path, as the best adapter, {} ({}), is a CPU device \
                             {why}; --backend gpu takes it",
                            summary.name, summary.backend
                        )),
                    ));
                }
                let why = match measured {
                    Some(m) => format!(
                        "auto: {} ({:?} device) {} (`crashsweep devices --calibrate`)",
                        summary.name,
                        summary.device_type,
                        m.figures()
                    ),
                    None => format!("auto: {} is a {:?} GPU", summary.name, summary.device_type),
                };
                match GpuEngine::new(ctx) {
                    Ok(engine) => Ok((Runner::Gpu(Box::new(engine), spec.gpu.clone()), Some(why))),
                    Err(e) => unavailable(e),
                }
            }
        }
    }

    /// `cpu`/`gpu` and the adapter or precision, for manifests and reports.
    pub fn describe(&self) -> String {
        match self {
            Runner::Cpu(p) => format!(
                "cpu {} (rayon, {} threads)",
                p.name(),
                rayon::current_num_threads()
            ),
            Runner::Gpu(e, _) => format!(
                "gpu f32: {} ({}, {:?})",
                e.ctx.summary.name, e.ctx.summary.backend, e.ctx.summary.device_type
            ),
        }
    }

    /// `cpu` or `gpu`.
    pub fn kind(&self) -> &'static str {
        match self {
            Runner::Cpu(_) => "cpu",
            Runner::Gpu(..) => "gpu",
        }
    }

    pub fn adapter(&self) -> Option<String> {
        match self {
            Runner::Cpu(_) => None,
            Runner::Gpu(e, _) => Some(e.ctx.summary.name.clone()),
        }
    }

    /// The float type scenarios are integrated in.
    pub fn precision(&self) -> Precision {
        match self {
            Runner::Cpu(p) => *p,
            Runner::Gpu(..) => Precision::F32,
        }
    }

    pub fn is_gpu(&self) -> bool {
        matches!(self, Runner::Gpu(..))
    }

    /// The GPU path's run options (`None` on the CPU path), for a benchmark or a test that
    /// compares two settings on one engine without building its kernels twice.
    pub fn gpu_options_mut(&mut self) -> Option<&mut RunOptions> {
        match self {
            Runner::Gpu(_, opts) => Some(opts),
            Runner::Cpu(_) => None,
        }
    }

    /// Integrate every scenario; histories of the first `record`. `progress(done)` at least
    /// every `PROGRESS_PERIOD` while it runs, `done` in scenarios (fractional on the GPU, whose
    /// scenarios advance together).
    pub fn run(
        &mut self,
        params: &[Params],
        record: usize,
        progress: &mut dyn FnMut(f64),
    ) -> Result<RunResult, GpuError> {
        self.run_until(params, record, progress, None)
    }

    /// `run`, ending with `GpuError::Stopped` once `stop` is set (by `progress`, which runs on
    /// this thread, or by another thread): no scenario starts after it on the CPU path, no
    /// dispatch on the GPU path. What was integrated is dropped.
    pub fn run_until(
        &mut self,
        params: &[Params],
        record: usize,
        progress: &mut dyn FnMut(f64),
        stop: Option<&StopFlag>,
    ) -> Result<RunResult, GpuError> {
        match self {
            Runner::Cpu(precision) => {
                let precision = *precision;
                let record = record.min(params.len());
                let recorded: Vec<(Outputs, History)> = params[..record]
                    .par_iter()
                    .map(|p| cpu::run_with_history(p, precision))
                    .collect();
                let mut outputs: Vec<Outputs> = recorded.iter().map(|r| r.0).collect();
                outputs.extend(
                    cpu::run_batch_observed(
                        &params[record..],
                        precision,
                        PROGRESS_PERIOD,
                        &mut |done| progress((record + done) as f64),
                        stop.map(|s| &**s),
                    )
                    .ok_or(GpuError::Stopped)?,
                );
                Ok(RunResult {
                    outputs,
                    histories: recorded.into_iter().map(|r| r.1).collect(),
                })
            }
            Runner::Gpu(engine, opts) => {
                let opts = RunOptions {
                    record,
                    stop: stop.cloned(),
                    ..opts.clone()
                };
                // Lay the scenarios out for the lanes and threads (see gpu::order), then restore
                // the input order. Recorded runs keep their order, since the recorded scenarios
                // must come first.
                let order: Vec<usize> = if record == 0 && opts.lane_order {
                    lane_order(params, engine.workgroup_size())
                } else {
                    (0..params.len()).collect()
                };
                let sorted: Vec<Params> = order.iter().map(|&i| params[i]).collect();
                let run = engine.run(&sorted, &opts, progress)?;
                let mut outputs = vec![bytemuck::Zeroable::zeroed(); params.len()];
                for (k, &i) in order.iter().enumerate() {
                    outputs[i] = run.outputs[k];
                }
                let histories = run
                    .histories
                    .into_iter()
                    .zip(&outputs)
                    .map(|(rows, o)| {
                        History::from_si_rows(
                            rows.into_iter().map(widen),
                            o.precrash_travel_m as f64,
                            Precision::F32,
                        )
                    })
                    .collect();
                Ok(RunResult { outputs, histories })
            }
        }
    }
}

fn widen(r: [f32; HISTORY_CHANNELS]) -> [f64; HISTORY_CHANNELS] {
    r.map(|v| v as f64)
}
