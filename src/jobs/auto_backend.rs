//! `auto`'s memory of this machine. A CPU device (lavapipe) runs the kernel on the cores the
//! CPU path would use, faster on some machines and slower on others, so `auto` takes one only
//! where `crashsweep devices --calibrate` timed it faster here. The calibration runs the same
//! scenarios (the six cases over MODEL.md section 7's ranges, as `verify` draws them) on the
//! CPU path in f64 and on the best adapter, and keeps the figures per crashsweep version, CPU
//! model and adapter in `$CRASHSWEEP_CACHE_DIR`, else `$XDG_CACHE_HOME/crashsweep`, else
//! `~/.cache/crashsweep`, file `auto-backend.json`.

use super::verify::{verify_model, verify_rows};
use crate::backend::{BackendChoice, BackendSpec, Measured, Runner};
use crate::config::{parse_config, PAPER_TOML};
use crate::cpu::Precision;
use crate::error::AppError;
use crate::eval::{CrashModel, Histories, Model};
use crate::gpu::{GpuContext, GpuEngine, RunOptions};
use crate::sweep::verify_inputs;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Instant;

/// Scenarios each path is timed on (after a warm-up that builds the GPU kernels).
pub const CALIBRATION_SCENARIOS: usize = 600;

const CACHE_FILE: &str = "auto-backend.json";

/// One machine's calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Entry {
    version: String,
    cpu_model: String,
    scenarios: usize,
    measured: Measured,
}

/// Where calibrations are kept.
pub fn cache_dir() -> Option<PathBuf> {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    var("CRASHSWEEP_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("crashsweep")))
        .or_else(|| var("HOME").map(|h| h.join(".cache").join("crashsweep")))
}

/// The CPU's model name (`/proc/cpuinfo`), or the architecture where there is none.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

fn read_entries() -> Vec<Entry> {
    cache_dir()
        .and_then(|d| std::fs::read_to_string(d.join(CACHE_FILE)).ok())
        .and_then(|s| serde_json::from_str(&s).ok())
        .unwrap_or_default()
}

/// This machine's calibration, if one was made with this version of crashsweep.
pub fn cached() -> Option<Measured> {
    let (version, cpu) = (env!("CARGO_PKG_VERSION"), cpu_model());
    read_entries()
        .into_iter()
        .find(|e| e.version == version && e.cpu_model == cpu)
        .map(|e| e.measured)
}

/// The spec with this machine's calibration, for `auto`.
pub fn with_calibration(spec: &BackendSpec) -> BackendSpec {
    let mut s = spec.clone();
    if s.choice == BackendChoice::Auto && s.measured.is_none() {
        s.measured = cached();
    }
    s
}

/// Scenarios per second of `runner` on `rows` of `model`.
fn rate(
    model: &CrashModel<'_>,
    runner: &mut Runner,
    rows: &[crate::eval::Row],
) -> Result<f64, AppError> {
    let t = Instant::now();
    let e = model.evaluate(Some(runner), rows, &Histories::NONE, &mut |_| {})?;
    e.outputs()?;
    Ok(rows.len() as f64 / t.elapsed().as_secs_f64())
}

/// Time both paths on this machine and keep the figures; the report says what was measured and
/// what `auto` will now take.
pub fn calibrate(adapter: Option<&str>) -> Result<String, AppError> {
    let cfg = parse_config("configs/paper.toml (shipped)", PAPER_TOML, &[])?;
    let cases: Vec<u32> = cfg.config.cases.iter().map(|c| c.id).collect();
    let model = verify_model(&cfg)?;
    let rows = verify_rows(&verify_inputs(7, CALIBRATION_SCENARIOS, &cases));
    let warm = verify_rows(&verify_inputs(8, 64, &cases));
    let ctx = GpuContext::open(adapter)?;
    let summary = ctx.summary.clone();
    let mut gpu = Runner::Gpu(Box::new(GpuEngine::new(ctx)?), RunOptions::default());
    rate(&model, &mut gpu, &warm)?;
    let gpu_rate = rate(&model, &mut gpu, &rows)?;
    let mut cpu = Runner::Cpu(Precision::F64);
    rate(&model, &mut cpu, &warm)?;
    let cpu_rate = rate(&model, &mut cpu, &rows)?;
    let measured = Measured {
        adapter: summary.name.clone(),
        cpu_scenarios_per_s: cpu_rate,
        gpu_scenarios_per_s: gpu_rate,
    };
    let entry = Entry {
        version: env!("CARGO_PKG_VERSION").into(),
        cpu_model: cpu_model(),
        scenarios: rows.len(),
        measured: measured.clone(),
    };
    let dir = cache_dir().ok_or_else(|| {
        AppError::Refused(
            "calibration: no cache directory (set CRASHSWEEP_CACHE_DIR or HOME)".into(),
        )
    })?;
    let mut entries: Vec<Entry> = read_entries()
        .into_iter()
        .filter(|e| {
            (e.version.as_str(), &e.cpu_model) != (entry.version.as_str(), &entry.cpu_model)
        })
        .collect();
    entries.push(entry.clone());
    write_atomically(&dir, &serde_json::to_string_pretty(&entries).expect("JSON"))?;
    let takes = if summary.device_type != wgpu::DeviceType::Cpu || gpu_rate > cpu_rate {
        format!("the GPU path ({})", summary.name)
    } else {
        "the CPU path".to_string()
    };
    Ok(format!(
        "calibration on {} ({} scenarios of the six cases, each path warmed up first):\n  \
         cpu f64 (rayon, {} threads): {cpu_rate:.0} scenarios/s\n  \
         gpu f32 {} ({:?} device, {}): {gpu_rate:.0} scenarios/s\n\
         kept in {}; `--backend auto` now takes {takes}\n",
        entry.cpu_model,
        rows.len(),
        rayon::current_num_threads(),
        summary.name,
        summary.device_type,
        summary.backend,
        dir.join(CACHE_FILE).display(),
    ))
}

/// The cache file written whole or not at all (a temporary file renamed over it).
fn write_atomically(dir: &std::path::Path, text: &str) -> Result<(), AppError> {
    let io = |source: std::io::Error| AppError::Io {
        what: dir.join(CACHE_FILE).display().to_string(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let tmp = dir.join(format!(".{CACHE_FILE}.{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, dir.join(CACHE_FILE)).map_err(io)
}
