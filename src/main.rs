//! The `crashsweep` command line: argument parsing only; the work lives in the library.

use clap::{Args, Parser, Subcommand};
use crashsweep::backend::{BackendChoice, BackendSpec, Runner};
use crashsweep::consistency::compare;
use crashsweep::cpu::Precision;
use crashsweep::gpu::{list_adapters, RunOptions};
use crashsweep::io::config::{load_config, LoadedConfig};
use crashsweep::io::error::AppError;
use crashsweep::io::output_dir::OutputDir;
use crashsweep::io::paper_table::paper_table;
use crashsweep::io::results::{write_case_results, CaseResult};
use crashsweep::sweep::verify_inputs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "crashsweep",
    version,
    about = "Full-frontal vehicle-to-barrier crash scenarios and sweeps"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Where scenarios run.
#[derive(Args, Clone)]
struct BackendArgs {
    /// auto (a working GPU adapter, else the CPU), cpu (the reference path) or gpu. Default:
    /// cpu for paper and run, gpu for verify, the sweep file's for sweep.
    #[arg(long)]
    backend: Option<BackendChoice>,
    /// Use the first adapter whose name contains this (case-insensitive); see `devices`.
    #[arg(long)]
    adapter: Option<String>,
    /// CPU float type: f64 (reference) or f32 (for `verify`, the CPU path it compares against).
    #[arg(long, default_value = "f64")]
    precision: Precision,
    /// RK4 steps per GPU dispatch (lavapipe cuts shader loops past 65,535 iterations: keep it low).
    #[arg(long, default_value_t = crashsweep::gpu::batch::DEFAULT_STEPS_PER_DISPATCH)]
    steps_per_dispatch: u32,
    /// Scenarios per GPU batch (default: as many as the device's limits allow).
    #[arg(long)]
    batch_size: Option<usize>,
}

impl BackendArgs {
    fn or_default(mut self, choice: BackendChoice) -> Self {
        self.backend.get_or_insert(choice);
        self
    }

    fn spec(&self) -> BackendSpec {
        BackendSpec {
            choice: self.backend.unwrap_or(BackendChoice::Cpu),
            adapter: self.adapter.clone(),
            precision: self.precision,
            gpu: RunOptions {
                steps_per_dispatch: self.steps_per_dispatch,
                batch_size: self.batch_size,
                ..Default::default()
            },
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run the paper's six cases and compare with the paper's figures.
    Paper {
        #[arg(long, default_value = "configs/paper.toml")]
        config: PathBuf,
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
        /// Replace an existing output directory.
        #[arg(long)]
        force: bool,
        /// Override a config value, e.g. --set vehicle.mass_kg=1300 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        #[command(flatten)]
        backend: BackendArgs,
    },
    /// Run one scenario of a config.
    Run {
        #[arg(long)]
        config: PathBuf,
        #[arg(long)]
        case: u32,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        backend: BackendArgs,
    },
    /// List the GPU adapters wgpu sees, with the limits that matter here.
    Devices,
    /// Run a Monte Carlo sweep (or one shard of it) into statistics and CSV files.
    Sweep {
        /// The sweep config (TOML), e.g. configs/sweep_default.toml.
        config: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Shard I of N (default: from SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX, else all).
        #[arg(long)]
        shard: Option<String>,
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        backend: BackendArgs,
    },
    /// Combine shard directories into the files of a single run.
    Merge {
        out: PathBuf,
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        #[arg(long)]
        force: bool,
    },
    /// Integrate N random scenarios on the CPU (--precision, f64 by default) and on the GPU and compare every metric.
    Verify {
        #[arg(long, default_value_t = 1000)]
        n: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long, default_value = "configs/paper.toml")]
        config: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        #[command(flatten)]
        backend: BackendArgs,
    },
}

fn open_runner(args: &BackendArgs) -> Result<Runner, AppError> {
    let (runner, notice) =
        Runner::open(&args.spec()).map_err(|e| AppError::Runtime(e.to_string()))?;
    if let Some(n) = notice {
        eprintln!("{n}");
    }
    eprintln!("backend: {}", runner.describe());
    Ok(runner)
}

fn run_cases(
    cfg: &LoadedConfig,
    ids: &[u32],
    args: &BackendArgs,
) -> Result<Vec<CaseResult>, AppError> {
    let params = ids
        .iter()
        .map(|&id| cfg.resolve(id))
        .collect::<Result<Vec<_>, _>>()?;
    let mut runner = open_runner(args)?;
    let result = runner
        .run(&params, params.len(), &mut |_| {})
        .map_err(|e| AppError::Runtime(e.to_string()))?;
    Ok(ids
        .iter()
        .zip(result.outputs)
        .zip(result.histories)
        .map(|((&id, outputs), history)| CaseResult {
            case_id: id,
            name: cfg.case(id).map(|c| c.name.clone()).unwrap_or_default(),
            outputs,
            history,
        })
        .collect())
}

fn write_and_report(
    cfg: &LoadedConfig,
    out: &Path,
    force: bool,
    results: &[CaseResult],
) -> Result<(), AppError> {
    let dir = OutputDir::prepare(out, force)?;
    write_case_results(&dir, &cfg.columns(), results)?;
    let path = dir.commit()?;
    let failed = results.iter().filter(|r| r.outputs.failed()).count();
    eprintln!(
        "wrote {} ({} case(s), {} failed)",
        path.display(),
        results.len(),
        failed
    );
    Ok(())
}

fn devices() -> Result<(), AppError> {
    let adapters = list_adapters();
    if adapters.is_empty() {
        println!("no adapters (install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers`; WGPU_BACKEND restricts the backends)");
    }
    for a in adapters {
        println!("{}", a.name);
        println!(
            "  backend {}, type {}, driver {}",
            a.backend, a.device_type, a.driver
        );
        println!(
            "  max storage binding {} MiB, max buffer {} MiB, workgroups/dim {}, invocations/workgroup {}, storage buffers/stage {}, SHADER_F64 {}",
            a.max_storage_buffer_binding_size >> 20,
            a.max_buffer_size >> 20,
            a.max_compute_workgroups_per_dimension,
            a.max_compute_invocations_per_workgroup,
            a.max_storage_buffers_per_shader_stage,
            if a.shader_f64 { "yes" } else { "no" }
        );
    }
    Ok(())
}

fn verify(n: usize, seed: u64, cfg: &LoadedConfig, args: &BackendArgs) -> Result<bool, AppError> {
    let cases: Vec<u32> = cfg.config.cases.iter().map(|c| c.id).collect();
    let params = verify_inputs(seed, n, &cases)
        .iter()
        .map(|s| s.resolve(cfg))
        .collect::<Result<Vec<_>, _>>()?;
    let mut gpu = open_runner(&args.clone().or_default(BackendChoice::Gpu))?;
    if !gpu.is_gpu() {
        return Err(AppError::Runtime(
            "verify needs a GPU adapter (none works here)".into(),
        ));
    }
    let t = std::time::Instant::now();
    let g = gpu
        .run(&params, 0, &mut |_| {})
        .map_err(|e| AppError::Runtime(e.to_string()))?;
    let gpu_s = t.elapsed().as_secs_f64();
    let mut cpu = Runner::Cpu(args.precision);
    let t = std::time::Instant::now();
    let c = cpu
        .run(&params, 0, &mut |_| {})
        .map_err(|e| AppError::Runtime(e.to_string()))?;
    let cpu_s = t.elapsed().as_secs_f64();
    let report = compare(&cfg.columns(), &c.outputs, &g.outputs);
    print!("{}", report.table());
    println!(
        "reference {}: {:.1} s ({:.1} scenarios/s); {}: {:.1} s ({:.1} scenarios/s)",
        cpu.describe(),
        cpu_s,
        n as f64 / cpu_s,
        gpu.describe(),
        gpu_s,
        n as f64 / gpu_s
    );
    println!(
        "{}",
        if report.ok() {
            "verify: PASS"
        } else {
            "verify: FAIL (a tolerance is broken)"
        }
    );
    Ok(report.ok())
}

fn main_inner() -> Result<bool, AppError> {
    let cli = Cli::parse();
    match cli.command {
        Command::Paper {
            config,
            out,
            force,
            sets,
            backend,
        } => {
            let cfg = load_config(&config, &sets)?;
            refuse_existing(&out, force)?;
            let ids: Vec<u32> = cfg.config.cases.iter().map(|c| c.id).collect();
            let results = run_cases(&cfg, &ids, &backend)?;
            print!("{}", paper_table(&results));
            write_and_report(&cfg, &out, force, &results)?;
            Ok(true)
        }
        Command::Run {
            config,
            case,
            sets,
            out,
            force,
            backend,
        } => {
            let cfg = load_config(&config, &sets)?;
            cfg.case(case)?;
            refuse_existing(&out, force)?;
            let results = run_cases(&cfg, &[case], &backend)?;
            write_and_report(&cfg, &out, force, &results)?;
            Ok(true)
        }
        Command::Devices => devices().map(|_| true),
        Command::Sweep {
            config,
            out,
            shard,
            force,
            backend,
        } => {
            let sweep = crashsweep::sweep::config::load_sweep(&config)?;
            let shard = crashsweep::io::sweep_job::shard_from(shard.as_deref())?;
            refuse_existing(&out, force)?;
            let file_backend: BackendChoice = sweep
                .file
                .sweep
                .backend
                .parse()
                .map_err(AppError::Refused)?;
            let mut args = backend.or_default(file_backend);
            let batch = sweep.file.sweep.batch_size;
            if args.batch_size.is_none() && batch > 0 {
                args.batch_size = Some(batch as usize);
            }
            let mut runner = open_runner(&args)?;
            crashsweep::io::sweep_job::sweep_job(&sweep, &mut runner, shard, &out, force)?;
            Ok(true)
        }
        Command::Merge { out, shards, force } => {
            refuse_existing(&out, force)?;
            crashsweep::io::sweep_job::merge_job(&out, &shards, force)?;
            Ok(true)
        }
        Command::Verify {
            n,
            seed,
            config,
            sets,
            backend,
        } => {
            if n == 0 {
                return Err(AppError::Refused("--n: must be at least 1".into()));
            }
            let cfg = load_config(&config, &sets)?;
            verify(n, seed, &cfg, &backend)
        }
    }
}

/// Fail before integrating anything when the results could not be written anyway.
fn refuse_existing(out: &Path, force: bool) -> Result<(), AppError> {
    if out.exists() && !force {
        return Err(AppError::Refused(format!(
            "{}: output directory exists; pass --force to replace it",
            out.display()
        )));
    }
    Ok(())
}

fn main() -> ExitCode {
    match main_inner() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
