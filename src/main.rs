//! The `crashsweep` command line: argument parsing only; the work lives in the library.

#[path = "cli/args.rs"]
mod args;

use args::*;
use clap::{Parser, Subcommand};
use crashsweep::backend::BackendChoice;
use crashsweep::config::load_config;
use crashsweep::cpu::Precision;
use crashsweep::error::AppError;
use crashsweep::io::output_dir::{OutputCommand, OutputDir};
use crashsweep::jobs::outcome::JobOutcome;
use crashsweep::jobs::plot::{plot_job, PlotOptions};
use crashsweep::jobs::resume::prepare_run;
use crashsweep::jobs::{
    accuracy, calibrate, merge, paper, sensitivity, sensitivity_merge, sweep, verify,
};
use crashsweep::plot::{ImageFormat, Outputs};
use std::path::PathBuf;
use std::process::ExitCode;

/// Most scenarios `verify` integrates (each path holds all of them in memory).
const MAX_VERIFY_N: usize = 1_000_000;

#[derive(Parser)]
#[command(
    name = "crashsweep",
    version,
    about = "Full-frontal vehicle-to-barrier crash scenarios and sweeps",
    long_about = "Full-frontal vehicle-to-barrier crash scenarios (vehicle dynamics and crash \
                  model with VDCS and an extendable bumper, 3-body occupant, injury criteria) \
                  and Monte Carlo sweeps of them into injury-risk statistics, on the GPU or the \
                  CPU.\n\nStart with `crashsweep paper` (the paper's six cases) or `crashsweep \
                  sweep configs/sweep_default.toml --out out/sweep`; for what drives the \
                  risks, `crashsweep sensitivity configs/sensitivity_default.toml --out \
                  out/sensitivity`. To look at any of them: `crashsweep plot DIR` (or --plot on \
                  the run) draws its figures and report.html into DIR/plots.\n\nExit codes: 0 done; 1 \
                  the run failed (a backend error, or every scenario failed: files still \
                  written and flagged); 2 bad input or a refusal (nothing written); 130/143 \
                  interrupted (nothing left behind).",
    after_help = "Every command takes --help; every command and flag: docs/CLI.md. Model config \
                  keys and their valid ranges: docs/CONFIG_KEYS.md; the model: docs/MODEL.md.\n\n\
                  Example:\n  crashsweep sweep configs/sweep_default.toml --out out/sweep --plot"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the paper's six cases and print them beside the paper's figures; writes
    /// summary.csv and histories/caseN.csv.
    #[command(
        after_help = "Example:\n  crashsweep paper --set vehicle.mass_kg=1300 --out out/paper-1300"
    )]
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
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Run one case of a config (with overrides); writes summary.csv and its history.
    #[command(
        after_help = "Example:\n  crashsweep run --config configs/paper.toml --case 2 --set options.abs_model=ideal --out out/case2"
    )]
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
        #[command(flatten)]
        job: JobArgs,
    },
    /// List the GPU adapters wgpu sees, with the limits that matter here.
    #[command(after_help = "Example:\n  crashsweep devices --calibrate")]
    Devices {
        /// Time the CPU path and the best adapter (or --adapter's) on the same 600 scenarios and
        /// keep the figures for this machine, so that `--backend auto` takes a CPU device
        /// (lavapipe) only where it measured faster than the CPU path.
        #[arg(long)]
        calibrate: bool,
        /// With --calibrate: the adapter to time (first whose name contains this).
        #[arg(long, value_name = "NAME", requires = "calibrate")]
        adapter: Option<String>,
    },
    /// Run a Monte Carlo sweep (or one shard of it) into statistics and CSV files.
    #[command(
        after_help = "Example:\n  crashsweep sweep configs/sweep_default.toml --out out/shard0 --shard 0/4"
    )]
    Sweep {
        /// The sweep config (TOML), e.g. configs/sweep_default.toml.
        config: PathBuf,
        #[command(flatten)]
        job: ShardedJobArgs,
    },
    /// Global sensitivity analysis (Sobol indices, Morris screening, or a grid) of every
    /// metric, risk and limit indicator, or one shard of it; writes sobol.csv, sobol2.csv,
    /// convergence.csv, morris.csv or grid.csv, design.csv if asked, and manifest.json.
    #[command(
        long_about = "Global sensitivity analysis through the batch engine: which inputs move \
                      HIC15, BrIC, the chest clip, the risks and the exceedance probabilities, \
                      and by how much.\n\nThe config is a sweep config's [inputs.NAME] (any \
                      sweep distribution, first-class input or dotted model key) plus a \
                      [sensitivity] table: method = \"sobol\" (Saltelli design, S1 and ST, S2 \
                      with second_order = true, bootstrap intervals), \"morris\" (elementary \
                      effects mu, mu*, sigma) or \"grid\" ([grid.NAME] axes). Start with \
                      configs/sensitivity_default.toml; docs/SENSITIVITY.md explains every file \
                      and how to read convergence.csv and the flag column.\n\nShards (--shard I/N) merge with `crashsweep \
                      merge` into the same indices as one run, bit for bit."
    )]
    #[command(
        after_help = "Example:\n  crashsweep sensitivity configs/sensitivity_default.toml --out out/sensitivity --plot"
    )]
    Sensitivity {
        /// The sensitivity config (TOML), e.g. configs/sensitivity_default.toml.
        config: PathBuf,
        #[command(flatten)]
        job: ShardedJobArgs,
    },
    /// Fit a model config's inputs to figures and measured curves (ISO/TS 18571): a global
    /// Sobol stage, then IPOP-CMA-ES; writes candidates.csv, fit.csv, calibrated.toml,
    /// profiles.csv, correlations.csv, identifiability.csv, curves.csv and manifest.json.
    #[command(
        long_about = "Fit a model config's unpublished inputs to stated figures or to your own \
                      crash test, by massively parallel search: every generation's candidates \
                      x cases run as one batch.\n\nThe config has a [calibration] table (base \
                      model config, seed, budget in candidates, population, restarts, \
                      tolerances), [parameters.NAME] (any numeric model key, first-class \
                      input, a list as one factor or one element `key[i]`, with lo, hi and an \
                      optional scale = \"log\") and [[targets]] of kind scalar, difference, \
                      ordering, boolean or curve (a CSV `t_s, value` rated by ISO/TS 18571 or \
                      L2). Start with configs/calibrate_paper.toml or \
                      configs/examples/calibrate_pulse.toml; docs/CALIBRATION.md explains \
                      every key and file.\n\n`crashsweep paper --config OUT/calibrated.toml` \
                      runs the fit."
    )]
    #[command(
        after_help = "Example:\n  crashsweep calibrate configs/calibrate_paper.toml --out out/calibrate --plot"
    )]
    Calibrate {
        /// The calibration config (TOML), e.g. configs/calibrate_paper.toml.
        config: PathBuf,
        #[command(flatten)]
        job: JobArgs,
    },
    /// Combine shard directories into the files of a single run (statistics, scenarios.csv,
    /// a manifest of every shard's backend and timing).
    #[command(
        after_help = "Example:\n  crashsweep merge out/sweep out/shard0 out/shard1 out/shard2 out/shard3"
    )]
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
    #[command(after_help = "Example:\n  crashsweep verify --n 1000 --seed 7")]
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
        /// Instead of GPU against CPU: the integrators' accuracy gate, on the CPU in f64. RK4 at
        /// a quarter of the configured steps is the reference; the adaptive solver (the
        /// config's tolerances) must hold every metric within 0.1 % at the 99.9th percentile on
        /// the config's cases and on the --n random scenarios; RK4 on the configured steps is
        /// shown beside it. No GPU needed.
        #[arg(long)]
        accuracy: bool,
        #[command(flatten)]
        backend: BackendArgs,
    },
    /// Draw an output directory's figures (PNG, SVG) and report.html, into DIR/plots.
    #[command(
        long_about = "Draw what fits the directory's kind, into DIR/plots (or --out), with \
                      report.html: one self-contained page of the summary tables, the manifest \
                      and every figure.\n\n\
                      paper / run: the paper's Figures 7-15 (deformation, deceleration, pitch \
                      angle and acceleration, pelvis displacement and deceleration, chest and \
                      head angles and angular accelerations) with every case overlaid, plus the \
                      rail forces and the bumper stroke; the paper's stated figures marked.\n\
                      sweep / merge: exceedance probabilities with Clopper-Pearson intervals and \
                      expected risks by case; per metric the histogram by case and the \
                      empirical CDF; with scenarios.csv, each metric against each sampled input.\n\
                      sensitivity: S1/ST bars with intervals, the S2 heat map, the convergence \
                      with N (sobol); the mu*-sigma plane (morris); lines or heat maps over the \
                      grid (grid).\n\n\
                      Figures are drawn for the injury criteria and headline metrics (hic15, \
                      bric, chest_clip3ms_g, asi, peak decelerations and angles); --all draws \
                      every output. `paper`, `run`, `sweep` and `sensitivity` take --plot to \
                      do this when they finish."
    )]
    #[command(after_help = "Example:\n  crashsweep plot out/sweep --format svg")]
    Plot {
        /// An output directory of paper, run, sweep, merge or sensitivity.
        dir: PathBuf,
        /// Where the images and report.html go (default: DIR/plots).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Image files: png, svg or both (report.html inlines SVG either way).
        #[arg(long, value_enum, default_value_t = ImageFormat::Both)]
        format: ImageFormat,
        /// Every output, not only the injury criteria and the headline metrics.
        #[arg(long)]
        all: bool,
        #[command(flatten)]
        out_args: OutArgs,
    },
}

/// Exit 1 when every scenario failed: the files are there, flagged, but nothing worked.
fn outcome(o: JobOutcome) -> Result<bool, AppError> {
    if o.all_failed() {
        eprintln!(
            "error: every {} failed ({} of {}); the files in {} are written and flagged \
             (see status and the manifest's failure counts)",
            o.unit,
            o.failed,
            o.scenarios,
            o.path.display()
        );
        return Ok(false);
    }
    Ok(true)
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
            plot,
        } => {
            let cfg = load_config(&config, &sets)?;
            backend.spec()?;
            let dir = OutputDir::prepare(&out, out_args.force, OutputCommand::Paper)?;
            let worked = outcome(paper::paper_job(&cfg, &mut backend.open()?, dir)?)?;
            plot.after(&out, worked)
        }
        Command::Run {
            config,
            case,
            sets,
            job,
        } => {
            let cfg = load_config(&config, &sets)?;
            cfg.case(case)?;
            job.backend.spec()?;
            let dir = OutputDir::prepare(&job.out, job.out_args.force, OutputCommand::Run)?;
            let worked = outcome(paper::run_job(&cfg, case, &mut job.backend.open()?, dir)?)?;
            job.plot.after(&job.out, worked)
        }
        Command::Devices { calibrate, adapter } => {
            if calibrate {
                print!(
                    "{}",
                    crashsweep::jobs::auto_backend::calibrate(adapter.as_deref())?
                );
            } else {
                print!("{}", crashsweep::jobs::devices::devices_report());
            }
            Ok(true)
        }
        Command::Sweep { config, job } => {
            let plan = crashsweep::sweep::config::load_sweep(&config)?;
            crashsweep::sweep::run::preflight(&plan)?;
            let (shard, progress, args) =
                job.checked(plan.file.sweep.backend, plan.file.sweep.batch_size)?;
            let mut resume = job.checkpoint.resume()?;
            let (dir, mut runner, from) = prepare_run(
                &job.out,
                job.out_args.force,
                OutputCommand::Sweep,
                job.checkpoint.resume,
                || args.open(),
                |runner, staging| sweep::sweep_checkpoint(&plan, shard, runner, staging),
            )?;
            resume.from = from;
            let worked = outcome(sweep::sweep_job(
                &plan,
                &mut runner,
                shard,
                dir,
                progress,
                resume,
            )?)?;
            job.plot.after(&job.out, worked)
        }
        Command::Sensitivity { config, job } => {
            let study = crashsweep::sensitivity::config::load_sensitivity(&config)?;
            let (shard, progress, args) = job.checked(study.backend, study.batch_size)?;
            sensitivity::unit_range(&study, shard)?;
            let mut resume = job.checkpoint.resume()?;
            let (dir, mut runner, from) = prepare_run(
                &job.out,
                job.out_args.force,
                OutputCommand::Sensitivity,
                job.checkpoint.resume,
                // The analytic test models are evaluated directly: no backend to open.
                || match study.sweep {
                    Some(_) => Ok(Some(args.open()?)),
                    None => Ok(None),
                },
                |runner, staging| {
                    sensitivity::sensitivity_checkpoint(&study, shard, runner.as_ref(), staging)
                },
            )?;
            resume.from = from;
            let worked = outcome(sensitivity::sensitivity_job(
                &study,
                runner.as_mut(),
                shard,
                dir,
                progress,
                resume,
            )?)?;
            job.plot.after(&job.out, worked)
        }
        Command::Calibrate { config, job } => {
            let cal = crashsweep::calibrate::load_calibration(&config)?;
            let backend = job.backend.or_default(cal.file.calibration.backend);
            backend.spec()?;
            let dir = OutputDir::prepare(&job.out, job.out_args.force, OutputCommand::Calibrate)?;
            let worked = outcome(calibrate::calibrate_job(&cal, &mut backend.open()?, dir)?)?;
            job.plot.after(&job.out, worked)
        }
        Command::Merge {
            out,
            shards,
            out_args,
            allow_mixed,
        } => {
            if sensitivity_merge::is_sensitivity(&shards)? {
                let parts = sensitivity_merge::check_sensitivity_merge(&shards, allow_mixed)?;
                let dir = OutputDir::prepare(&out, out_args.force, OutputCommand::Merge)?;
                return outcome(sensitivity_merge::merge_sensitivity_job(parts, dir)?);
            }
            let parts = merge::check_merge(&shards, allow_mixed)?;
            let dir = OutputDir::prepare(&out, out_args.force, OutputCommand::Merge)?;
            outcome(merge::merge_job(parts, dir)?)
        }
        Command::Verify {
            n,
            seed,
            config,
            sets,
            accuracy,
            backend,
        } => {
            if !(1..=MAX_VERIFY_N).contains(&n) {
                return Err(AppError::Refused(format!(
                    "--n: must be between 1 and {MAX_VERIFY_N} (got {n})"
                )));
            }
            let cfg = load_config(&config, &sets)?;
            if accuracy {
                if !backend.is_default() {
                    return Err(AppError::Refused(
                        "--accuracy runs on the CPU in f64 only: it takes no --backend, \
                         --adapter, --precision or GPU option"
                            .into(),
                    ));
                }
                return accuracy::accuracy_job(&cfg, n, seed);
            }
            let gpu_args = backend.clone().or_default(BackendChoice::Gpu);
            if gpu_args.backend == Some(BackendChoice::Cpu) {
                return Err(AppError::Refused(
                    "verify compares the GPU path against the CPU reference: --backend must be \
                     gpu (the default) or auto, not cpu; --precision picks the CPU reference's \
                     float type"
                        .into(),
                ));
            }
            // --precision is the reference's float type here, not the GPU's.
            let mut gpu = BackendArgs {
                precision: None,
                ..gpu_args
            }
            .open()?;
            let reference = backend.precision.unwrap_or(Precision::F64);
            verify::verify_job(n, seed, &cfg, &mut gpu, reference)
        }
        Command::Plot {
            dir,
            out,
            format,
            all,
            out_args,
        } => {
            let outputs = if all { Outputs::All } else { Outputs::Key };
            plot_job(
                &dir,
                out.as_deref(),
                out_args.force,
                PlotOptions { format, outputs },
            )?;
            Ok(true)
        }
    }
}

fn main() -> ExitCode {
    // First, before any vector instruction: on a CPU without the build's extensions say so
    // (std's own code, built for the baseline, prints it) rather than die of SIGILL.
    if !crashsweep::cpu::features::cpu_runs_this_build() {
        use std::io::Write;
        let _ = std::io::stderr().write_all(
            b"error: this crashsweep was built for x86-64-v3 (AVX2, FMA; .cargo/config.toml) and \
              this CPU lacks them: rebuild it with RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build \
              --release\n",
        );
        return ExitCode::from(2);
    }
    run_main()
}

#[inline(never)]
fn run_main() -> ExitCode {
    crashsweep::io::signals::private_runtime_dir();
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
