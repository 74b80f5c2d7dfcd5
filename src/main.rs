//! The `crashsweep` command line: argument parsing only; the work lives in the library.

use clap::{Parser, Subcommand};
use crashsweep::cpu::{self, Precision};
use crashsweep::io::config::{load_config, LoadedConfig};
use crashsweep::io::error::AppError;
use crashsweep::io::output_dir::OutputDir;
use crashsweep::io::paper_table::paper_table;
use crashsweep::io::results::{write_case_results, CaseResult};
use rayon::prelude::*;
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
        /// CPU float type: f64 (reference) or f32.
        #[arg(long, default_value = "f64")]
        precision: Precision,
        /// Override a config value, e.g. --set vehicle.mass_kg=1300 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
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
        #[arg(long, default_value = "f64")]
        precision: Precision,
    },
}

fn run_cases(
    cfg: &LoadedConfig,
    ids: &[u32],
    precision: Precision,
) -> Result<Vec<CaseResult>, AppError> {
    let params = ids
        .iter()
        .map(|&id| cfg.resolve(id))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ids
        .par_iter()
        .zip(params.par_iter())
        .map(|(&id, p)| {
            let (outputs, history) = cpu::run_with_history(p, precision);
            let name = cfg.case(id).map(|c| c.name.clone()).unwrap_or_default();
            CaseResult {
                case_id: id,
                name,
                outputs,
                history,
            }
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

fn main_inner() -> Result<(), AppError> {
    let cli = Cli::parse();
    match cli.command {
        Command::Paper {
            config,
            out,
            force,
            precision,
            sets,
        } => {
            let cfg = load_config(&config, &sets)?;
            refuse_existing(&out, force)?;
            let ids: Vec<u32> = cfg.config.cases.iter().map(|c| c.id).collect();
            let results = run_cases(&cfg, &ids, precision)?;
            print!("{}", paper_table(&results));
            write_and_report(&cfg, &out, force, &results)
        }
        Command::Run {
            config,
            case,
            sets,
            out,
            force,
            precision,
        } => {
            let cfg = load_config(&config, &sets)?;
            cfg.case(case)?;
            refuse_existing(&out, force)?;
            let results = run_cases(&cfg, &[case], precision)?;
            write_and_report(&cfg, &out, force, &results)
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
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
