//! The `crashsweep` command line: argument parsing only; the work lives in the library.

use clap::{Args, Parser, Subcommand};
use crashsweep::backend::{BackendChoice, BackendSpec, Runner};
use crashsweep::config::{load_config, LoadedConfig};
use crashsweep::cpu::Precision;
use crashsweep::error::AppError;
use crashsweep::gpu::{list_adapters, RunOptions};
use crashsweep::io::output_dir::OutputDir;
use crashsweep::io::paper_table::paper_table;
use crashsweep::io::progress::ProgressMode;
use crashsweep::io::results::{write_case_results, CaseResult};
use crashsweep::io::sweep_job::{JobOutcome, ProgressOptions};
use crashsweep::stats::consistency::compare;
use crashsweep::sweep::verify_inputs;
use std::path::PathBuf;
use std::process::ExitCode;

/// Most scenarios `verify` integrates (each path holds all of them in memory).
const MAX_VERIFY_N: usize = 1_000_000;
/// Most RK4 steps per GPU dispatch: lavapipe ends shader loops after 65,535 iterations.
const MAX_STEPS_PER_DISPATCH: u32 = 10_000;

#[derive(Parser)]
#[command(
    name = "crashsweep",
    version,
    about = "Full-frontal vehicle-to-barrier crash scenarios and sweeps",
    long_about = "Full-frontal vehicle-to-barrier crash scenarios (vehicle dynamics and crash \
                  model with VDCS and an extendable bumper, 3-body occupant, injury criteria) \
                  and Monte Carlo sweeps of them into injury-risk statistics, on the GPU or the \
                  CPU.\n\nStart with `crashsweep paper` (the paper's six cases) or `crashsweep \
                  sweep configs/sweep_default.toml --out out/sweep`.\n\nExit codes: 0 done; 1 \
                  the run failed (a backend error, or every scenario failed: files still \
                  written and flagged); 2 bad input or a refusal (nothing written); 130/143 \
                  interrupted (nothing left behind).",
    after_help = "Every command takes --help. Model config keys and their valid ranges: \
                  docs/CONFIG_KEYS.md; the model: docs/MODEL.md."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Where scenarios run.
#[derive(Args, Clone)]
struct BackendArgs {
    /// auto (a working GPU adapter, else the CPU with a notice), cpu (the reference path) or
    /// gpu. Default: cpu for paper and run, gpu for verify, the sweep file's for sweep.
    #[arg(long)]
    backend: Option<BackendChoice>,
    /// Use the first adapter whose name contains this (case-insensitive); see `devices`.
    #[arg(long, value_name = "NAME")]
    adapter: Option<String>,
    /// CPU float type: f64 (the reference, default) or f32. The GPU path is always f32, so
    /// `--backend gpu --precision f64` is refused; for verify it is the CPU reference's type.
    #[arg(long)]
    precision: Option<Precision>,
    /// RK4 steps per GPU dispatch, 1 to 10,000 (lavapipe ends shader loops past 65,535
    /// iterations, counted together: keep it low there).
    #[arg(long, value_name = "STEPS", default_value_t = crashsweep::gpu::batch::DEFAULT_STEPS_PER_DISPATCH,
          value_parser = clap::value_parser!(u32).range(1..=MAX_STEPS_PER_DISPATCH as i64))]
    steps_per_dispatch: u32,
    /// Scenarios per GPU batch (default: as many as the device's limits allow).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=(1 << 22)))]
    batch_size: Option<u64>,
}

impl BackendArgs {
    fn or_default(mut self, choice: BackendChoice) -> Self {
        self.backend.get_or_insert(choice);
        self
    }

    /// The spec, refusing what the chosen backend cannot do rather than changing it.
    fn spec(&self) -> Result<BackendSpec, AppError> {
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
                batch_size: self.batch_size.map(|b| b as usize),
                ..Default::default()
            },
        })
    }
}

/// Where and how results are written.
#[derive(Args, Clone)]
struct OutArgs {
    /// Replace an existing output directory (only one crashsweep wrote; never while another
    /// run holds it).
    #[arg(long)]
    force: bool,
}

/// How long runs show progress.
#[derive(Args, Clone)]
struct ProgressArgs {
    /// auto: a bar on a terminal, else a log line every --progress-interval; bar; log; off.
    #[arg(long, value_enum, default_value_t = ProgressMode::Auto)]
    progress: ProgressMode,
    /// Seconds between progress log lines.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
    progress_interval: f64,
}

impl ProgressArgs {
    fn options(&self) -> Result<ProgressOptions, AppError> {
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

#[derive(Subcommand)]
enum Command {
    /// Run the paper's six cases and print them beside the paper's figures; writes
    /// summary.csv and histories/caseN.csv.
    Paper {
        /// The model config (TOML).
        #[arg(long, default_value = "configs/paper.toml")]
        config: PathBuf,
        /// Output directory (written whole, or not at all).
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
        #[command(flatten)]
        out_args: OutArgs,
        /// Override a config value, e.g. --set vehicle.mass_kg=1300 (repeatable; TOML values).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        #[command(flatten)]
        backend: BackendArgs,
    },
    /// Run one case of a config (with overrides); writes summary.csv and its history.
    Run {
        /// The model config (TOML).
        #[arg(long)]
        config: PathBuf,
        /// The case id ([[cases]] id in the config, 1 to 6 in configs/paper.toml).
        #[arg(long)]
        case: u32,
        /// Override a config value, e.g. --set options.abs_model=ideal (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Output directory (written whole, or not at all).
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        out_args: OutArgs,
        #[command(flatten)]
        backend: BackendArgs,
    },
    /// List the GPU adapters wgpu sees, with the limits that matter here.
    Devices,
    /// Run a Monte Carlo sweep (or one shard of it) into statistics and CSV files.
    Sweep {
        /// The sweep config (TOML), e.g. configs/sweep_default.toml.
        config: PathBuf,
        /// Output directory (written whole, or not at all; locked while the run lasts).
        #[arg(long)]
        out: PathBuf,
        /// Shard I of N, 0 <= I < N (default: from SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN
        /// of SLURM_ARRAY_TASK_COUNT, or JOB_COMPLETION_INDEX of CRASHSWEEP_SHARDS; else all).
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        #[command(flatten)]
        out_args: OutArgs,
        #[command(flatten)]
        progress: ProgressArgs,
        #[command(flatten)]
        backend: BackendArgs,
    },
    /// Combine shard directories into the files of a single run (statistics, scenarios.csv,
    /// a manifest of every shard's backend and timing).
    Merge {
        /// Output directory of the merged files.
        out: PathBuf,
        /// Every shard's directory (any order).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        #[command(flatten)]
        out_args: OutArgs,
        /// Merge shards that ran on different backends or precisions (recorded as mixed).
        #[arg(long)]
        allow_mixed: bool,
    },
    /// Integrate N random scenarios on the GPU and on the CPU (f64 by default) and compare
    /// every metric; exits 1 when a tolerance breaks.
    Verify {
        /// Scenarios, 1 to 1,000,000 (all six cases over MODEL.md section 7's ranges).
        #[arg(long, default_value_t = 1000)]
        n: usize,
        /// Seed of the random scenarios.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The model config (TOML).
        #[arg(long, default_value = "configs/paper.toml")]
        config: PathBuf,
        /// Override a config value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        #[command(flatten)]
        backend: BackendArgs,
    },
}

fn open_runner(args: &BackendArgs) -> Result<Runner, AppError> {
    let (runner, notice) =
        Runner::open(&args.spec()?).map_err(|e| AppError::Runtime(e.to_string()))?;
    if let Some(n) = notice {
        eprintln!("{n}");
    }
    if runner.is_gpu() && args.precision == Some(Precision::F64) {
        eprintln!("notice: --precision f64 applies to the CPU path; the GPU path runs in f32");
    }
    eprintln!("backend: {}", runner.describe());
    Ok(runner)
}

fn run_cases(
    cfg: &LoadedConfig,
    ids: &[u32],
    runner: &mut Runner,
) -> Result<Vec<CaseResult>, AppError> {
    let params = ids
        .iter()
        .map(|&id| cfg.resolve(id))
        .collect::<Result<Vec<_>, _>>()?;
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
    dir: OutputDir,
    results: &[CaseResult],
) -> Result<JobOutcome, AppError> {
    write_case_results(&dir, &cfg.columns(), results)?;
    let path = dir.commit()?;
    let failed = results.iter().filter(|r| r.outputs.failed()).count();
    eprintln!(
        "wrote {} ({} case(s), {} failed)",
        path.display(),
        results.len(),
        failed
    );
    Ok(JobOutcome {
        path,
        scenarios: results.len() as u64,
        failed: failed as u64,
    })
}

/// Exit 1 when every scenario failed: the files are there, flagged, but nothing worked.
fn outcome(o: JobOutcome) -> Result<bool, AppError> {
    if o.all_failed() {
        eprintln!(
            "error: every scenario failed ({} of {}); the files in {} are written and flagged \
             (see status and the manifest's failure counts)",
            o.failed,
            o.scenarios,
            o.path.display()
        );
        return Ok(false);
    }
    Ok(true)
}

fn devices() -> Result<(), AppError> {
    let adapters = list_adapters();
    if adapters.is_empty() {
        println!("no adapters (install a Vulkan driver, e.g. `apt-get install mesa-vulkan-drivers`; WGPU_BACKEND restricts the backends)");
    }
    for a in adapters {
        println!("{}", a.name);
        println!(
            "  backend {}, type {:?}, driver {}",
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
    let inputs = verify_inputs(seed, n, &cases);
    let params = inputs
        .iter()
        .map(|s| s.resolve(cfg))
        .collect::<Result<Vec<_>, _>>()?;
    let gpu_args = args.clone().or_default(BackendChoice::Gpu);
    if gpu_args.backend == Some(BackendChoice::Cpu) {
        return Err(AppError::Refused(
            "verify compares the GPU path against the CPU reference: --backend must be gpu \
             (the default) or auto, not cpu; --precision picks the CPU reference's float type"
                .into(),
        ));
    }
    let gpu_spec = BackendArgs {
        precision: None,
        ..gpu_args
    };
    let mut gpu = open_runner(&gpu_spec)?;
    if !gpu.is_gpu() {
        return Err(AppError::Runtime(
            "verify needs a GPU adapter and --backend auto found none that works (see \
             `crashsweep devices`)"
                .into(),
        ));
    }
    let t = std::time::Instant::now();
    let g = gpu
        .run(&params, 0, &mut |_| {})
        .map_err(|e| AppError::Runtime(e.to_string()))?;
    let gpu_s = t.elapsed().as_secs_f64();
    let mut cpu = Runner::Cpu(args.precision.unwrap_or(Precision::F64));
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
    if report.ok() {
        println!("verify: PASS");
    } else {
        let describe = |i: usize| {
            let s = &inputs[i];
            format!(
                "case {}, {:.2} km/h, {:.1} kg, CG {:.3} m, belts {:.0} N/m; seed {seed}",
                s.case, s.impact_speed_kmh, s.mass_kg, s.cg_height_m, s.belt_total_stiffness_npm
            )
        };
        println!("verify: FAIL");
        for line in report.failures(&describe) {
            println!("  {line}");
        }
    }
    Ok(report.ok())
}

fn main_inner() -> Result<bool, AppError> {
    let cli = Cli::parse();
    match cli.command {
        Command::Paper {
            config,
            out,
            out_args,
            sets,
            backend,
        } => {
            let cfg = load_config(&config, &sets)?;
            backend.spec()?;
            let dir = OutputDir::prepare(&out, out_args.force)?;
            let mut runner = open_runner(&backend)?;
            let ids: Vec<u32> = cfg.config.cases.iter().map(|c| c.id).collect();
            let results = run_cases(&cfg, &ids, &mut runner)?;
            print!("{}", paper_table(&results));
            outcome(write_and_report(&cfg, dir, &results)?)
        }
        Command::Run {
            config,
            case,
            sets,
            out,
            out_args,
            backend,
        } => {
            let cfg = load_config(&config, &sets)?;
            cfg.case(case)?;
            backend.spec()?;
            let dir = OutputDir::prepare(&out, out_args.force)?;
            let mut runner = open_runner(&backend)?;
            let results = run_cases(&cfg, &[case], &mut runner)?;
            outcome(write_and_report(&cfg, dir, &results)?)
        }
        Command::Devices => devices().map(|_| true),
        Command::Sweep {
            config,
            out,
            shard,
            out_args,
            progress,
            backend,
        } => {
            let sweep = crashsweep::sweep::config::load_sweep(&config)?;
            crashsweep::sweep::run::preflight(&sweep)?;
            let shard = crashsweep::io::sweep_job::shard_from(shard.as_deref())?;
            let progress = progress.options()?;
            let mut args = backend.or_default(sweep.file.sweep.backend);
            let batch = sweep.file.sweep.batch_size;
            if args.batch_size.is_none() && batch > 0 {
                args.batch_size = Some(batch);
            }
            args.spec()?;
            let dir = OutputDir::prepare(&out, out_args.force)?;
            let mut runner = open_runner(&args)?;
            outcome(crashsweep::io::sweep_job::sweep_job(
                &sweep,
                &mut runner,
                shard,
                dir,
                progress,
            )?)
        }
        Command::Merge {
            out,
            shards,
            out_args,
            allow_mixed,
        } => {
            let parts = crashsweep::io::sweep_job::check_merge(&shards, allow_mixed)?;
            let dir = OutputDir::prepare(&out, out_args.force)?;
            outcome(crashsweep::io::sweep_job::merge_job(parts, dir)?)
        }
        Command::Verify {
            n,
            seed,
            config,
            sets,
            backend,
        } => {
            if !(1..=MAX_VERIFY_N).contains(&n) {
                return Err(AppError::Refused(format!(
                    "--n: must be between 1 and {MAX_VERIFY_N} (got {n})"
                )));
            }
            let cfg = load_config(&config, &sets)?;
            verify(n, seed, &cfg, &backend)
        }
    }
}

/// Mesa's Vulkan drivers print "XDG_RUNTIME_DIR is invalid or not set" on every start when it
/// is missing (CI, containers, cron), which reads like a failure: give them a private one.
fn private_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir()) {
        return;
    }
    let dir = std::env::temp_dir().join(format!("crashsweep-runtime-{}", std::process::id()));
    let made = std::fs::create_dir_all(&dir).is_ok() && {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).is_ok()
        }
        #[cfg(not(unix))]
        true
    };
    if made {
        // Before any other thread exists: nothing reads the environment concurrently.
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
        crashsweep::io::signals::register(dir);
    }
}

fn main() -> ExitCode {
    private_runtime_dir();
    crashsweep::io::signals::install();
    let result = main_inner();
    crashsweep::io::signals::cleanup_now();
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
