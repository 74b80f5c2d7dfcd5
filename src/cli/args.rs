//! The command line's argument groups (clap), shared by the subcommands in `main.rs`: where
//! scenarios run, how results are written, progress, shards and checkpoints. Parsing and
//! checking only; the work lives in the library.

use clap::builder::TypedValueParser as _;
use clap::Args;
use crashsweep::backend::{BackendChoice, BackendSpec, Runner};
use crashsweep::cpu::Precision;
use crashsweep::error::AppError;
use crashsweep::gpu::RunOptions;
use crashsweep::io::progress::ProgressMode;
use crashsweep::jobs::open_runner;
use crashsweep::jobs::outcome::ProgressOptions;
use crashsweep::jobs::plot::{plot_job, PlotOptions};
use crashsweep::jobs::resume::Resume;
use crashsweep::jobs::sweep;
use crashsweep::sweep::run::Shard;
use std::path::PathBuf;

/// Most RK4 steps per GPU dispatch: lavapipe ends shader loops after 65,535 iterations.
pub const MAX_STEPS_PER_DISPATCH: u32 = 10_000;

/// `--precision f64|f32`: the model's Precision by its own names (the model knows no clap).
pub fn precision_parser() -> impl clap::builder::TypedValueParser<Value = Precision> {
    clap::builder::PossibleValuesParser::new(Precision::ALL.map(Precision::name)).map(|s| {
        *Precision::ALL
            .iter()
            .find(|p| p.name() == s)
            .expect("one of the possible values")
    })
}

/// Where scenarios run.
#[derive(Args, Clone)]
pub struct BackendArgs {
    /// auto (a working GPU adapter, else the CPU with a notice), cpu (the reference path) or
    /// gpu. Default: cpu for paper and run, gpu for verify, the config's for sweep, sensitivity
    /// and calibrate.
    #[arg(long)]
    pub backend: Option<BackendChoice>,
    /// Use the first adapter whose name contains this (case-insensitive); see `devices`.
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// CPU float type: f64 (the reference, default) or f32. The GPU path is always f32, so
    /// `--backend gpu --precision f64` is refused; for verify it is the CPU reference's type.
    #[arg(long, value_parser = precision_parser())]
    pub precision: Option<Precision>,
    /// RK4 steps per GPU dispatch, 1 to 10,000; an adaptive (dp5) attempt counts as 16 (lavapipe
    /// ends shader loops past 65,535 iterations, counted together: keep it low there).
    #[arg(long, value_name = "STEPS", default_value_t = crashsweep::gpu::batch::DEFAULT_STEPS_PER_DISPATCH,
          value_parser = clap::value_parser!(u32).range(1..=MAX_STEPS_PER_DISPATCH as i64))]
    pub steps_per_dispatch: u32,
    /// Scenarios per GPU batch; 0 (as in a config's batch_size) or absent: as many as the
    /// device's limits allow.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(0..=(1 << 22)))]
    pub batch_size: Option<u64>,
    /// GPU memory an automatically sized batch may take, in MiB, 16 to 1,048,576 [default:
    /// 512]; `devices` shows the bytes per scenario. (The driver's own memory comes on top: on
    /// lavapipe about 750 MB for the compiled kernels, whatever the batch.)
    #[arg(long, value_name = "MIB", value_parser = clap::value_parser!(u64).range(16..=(1 << 20)))]
    pub gpu_memory_mib: Option<u64>,
}

impl BackendArgs {
    /// Nothing given on the command line.
    pub fn is_default(&self) -> bool {
        self.backend.is_none()
            && self.adapter.is_none()
            && self.precision.is_none()
            && self.batch_size.is_none()
            && self.gpu_memory_mib.is_none()
            && self.steps_per_dispatch == crashsweep::gpu::batch::DEFAULT_STEPS_PER_DISPATCH
    }

    pub fn or_default(mut self, choice: BackendChoice) -> Self {
        self.backend.get_or_insert(choice);
        self
    }

    /// The spec, refusing what the chosen backend cannot do rather than changing it.
    pub fn spec(&self) -> Result<BackendSpec, AppError> {
        let choice = self.backend.unwrap_or(BackendChoice::Cpu);
        if choice == BackendChoice::Gpu && self.precision == Some(Precision::F64) {
            return Err(AppError::Refused(
                "--precision f64 with --backend gpu: the GPU path integrates in f32; use \
                 --backend cpu for f64"
                    .into(),
            ));
        }
        Ok(BackendSpec {
            choice,
            adapter: self.adapter.clone(),
            precision: self.precision.unwrap_or(Precision::F64),
            gpu: RunOptions {
                steps_per_dispatch: self.steps_per_dispatch,
                batch_size: self.batch_size.filter(|&b| b > 0).map(|b| b as usize),
                memory_budget_bytes: self
                    .gpu_memory_mib
                    .unwrap_or(crashsweep::gpu::batch::DEFAULT_MEMORY_BUDGET_MIB)
                    << 20,
                ..Default::default()
            },
            measured: None,
        })
    }
}

/// Where and how results are written.
impl BackendArgs {
    pub fn open(&self) -> Result<Runner, AppError> {
        open_runner(&self.spec()?, self.precision.is_some())
    }
}

#[derive(Args, Clone)]
pub struct OutArgs {
    /// Replace an existing output directory (only one crashsweep wrote; never while another
    /// run holds it).
    #[arg(long)]
    pub force: bool,
}

/// Figures at the end of a run.
#[derive(Args, Clone)]
pub struct PlotArgs {
    /// When the run is written, draw its figures and report.html into OUT/plots (what
    /// `crashsweep plot OUT` does; PNG and SVG, the key outputs).
    #[arg(long)]
    pub plot: bool,
}

impl PlotArgs {
    /// Draw the committed run's figures, if asked and if anything worked.
    pub fn after(&self, out: &std::path::Path, worked: bool) -> Result<bool, AppError> {
        if self.plot && worked {
            plot_job(out, None, false, PlotOptions::default())?;
        }
        Ok(worked)
    }
}

/// How long runs show progress.
#[derive(Args, Clone)]
pub struct ProgressArgs {
    /// auto: a bar on a terminal, else a log line every --progress-interval; bar; log; off.
    #[arg(long, value_enum, default_value_t = ProgressMode::Auto)]
    pub progress: ProgressMode,
    /// Seconds between progress log lines.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
    pub progress_interval: f64,
}

impl ProgressArgs {
    pub fn options(&self) -> Result<ProgressOptions, AppError> {
        if !(self.progress_interval.is_finite() && self.progress_interval > 0.0) {
            return Err(AppError::Refused(format!(
                "--progress-interval: must be a positive number of seconds (got {})",
                self.progress_interval
            )));
        }
        Ok(ProgressOptions {
            mode: self.progress,
            interval: std::time::Duration::from_secs_f64(self.progress_interval.min(86_400.0)),
        })
    }
}

/// What `run` and `calibrate` share: an output directory they must be given, where scenarios
/// run, and the figures at the end.
#[derive(Args, Clone)]
pub struct JobArgs {
    /// Output directory (written whole, or not at all).
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub out_args: OutArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    #[command(flatten)]
    pub plot: PlotArgs,
}

/// What a sweep and a sensitivity run share: where, which shard, how shown, on what.
#[derive(Args, Clone)]
pub struct ShardedJobArgs {
    /// Output directory (written whole, or not at all; locked while the run lasts).
    #[arg(long)]
    pub out: PathBuf,
    /// Shard I of N, 0 <= I < N (default: from SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN
    /// of SLURM_ARRAY_TASK_COUNT, or JOB_COMPLETION_INDEX of CRASHSWEEP_SHARDS; else all).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    #[command(flatten)]
    pub out_args: OutArgs,
    #[command(flatten)]
    pub progress: ProgressArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    #[command(flatten)]
    pub plot: PlotArgs,
    #[command(flatten)]
    pub checkpoint: CheckpointArgs,
}

/// Checkpoints, and resuming from them.
#[derive(Args, Clone)]
pub struct CheckpointArgs {
    /// Continue the interrupted run of this --out (killed, pre-empted, a power cut) from its
    /// last checkpoint, with the same command and binary; with no checkpoint left, start from
    /// the beginning. The results equal an uninterrupted run's, byte for byte.
    #[arg(long)]
    pub resume: bool,
    /// Least seconds between checkpoints, taken at the end of a chunk, and never more often
    /// than keeps their writing within 2 % of the run; 0: after every chunk, whatever it costs.
    #[arg(long, value_name = "SECONDS", default_value_t = crashsweep::io::checkpoint::DEFAULT_INTERVAL_S)]
    pub checkpoint_interval: f64,
    /// Runs integrated per chunk (the unit of checkpoints, and of the memory the host holds);
    /// results do not depend on it.
    #[arg(long, value_name = "RUNS", default_value_t = crashsweep::sweep::run::CHUNK)]
    pub chunk: u64,
}

impl CheckpointArgs {
    pub fn resume<C>(&self) -> Result<Resume<C>, AppError> {
        Resume::from_options(self.checkpoint_interval, self.chunk)
    }
}

impl ShardedJobArgs {
    /// The shard, the progress options and the backend (the config's backend and batch size
    /// unless the command line gives them), all checked before the output is taken.
    pub fn checked(
        &self,
        backend: BackendChoice,
        batch_size: u64,
    ) -> Result<(Shard, ProgressOptions, BackendArgs), AppError> {
        let shard = sweep::shard_from(self.shard.as_deref())?;
        if self.plot.plot && shard.count > 1 {
            return Err(AppError::Refused(format!(
                "--plot with shard {}/{}: one shard's partial result has no figures of its \
                 own; merge the shards, then `crashsweep plot MERGED`",
                shard.index, shard.count
            )));
        }
        let progress = self.progress.options()?;
        let mut args = self.backend.clone().or_default(backend);
        if args.batch_size.is_none() && batch_size > 0 {
            args.batch_size = Some(batch_size);
        }
        args.spec()?;
        Ok((shard, progress, args))
    }
}
