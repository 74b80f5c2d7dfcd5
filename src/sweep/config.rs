//! Sweep configs (TOML): a base model config, the varied inputs with their distributions, the
//! sampling plan, N, the master seed, backend, batch size and outputs.

use super::dist::Dist;
use super::plan::{Plan, SOBOL_DIMS};
use crate::config::{load_config, LoadedConfig};
use crate::error::InputError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

use crate::eval::inputs::check_input_name;
pub use crate::eval::inputs::{first_class_key, input_range, is_input_key, FIRST_CLASS};

/// Largest sizes a sweep config may ask for, checked before anything runs.
pub const MAX_N: u64 = 1_000_000_000;
pub const MAX_HISTOGRAM_BINS: u32 = 10_000;
pub const MAX_BATCH_SIZE: u64 = 1 << 22;
pub const MAX_INPUTS: usize = 64;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSection {
    /// The model config, relative to the sweep file.
    pub base: String,
    pub n: u64,
    pub seed: u64,
    pub plan: Plan,
    /// auto | cpu | gpu (the command line's --backend overrides it).
    pub backend: crate::backend::BackendChoice,
    /// Scenarios per GPU batch; 0 sizes batches from the device's limits.
    pub batch_size: u64,
    /// Write scenarios.csv (one row per scenario; off for huge N).
    pub scenarios_csv: bool,
    /// Bins per histogram.
    pub histogram_bins: u32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    pub sweep: SweepSection,
    pub inputs: BTreeMap<String, Dist>,
}

/// A sweep config with its base model config, checked.
#[derive(Debug, Clone)]
pub struct LoadedSweep {
    pub source: String,
    pub file: SweepFile,
    pub base: LoadedConfig,
    /// The base config as a TOML table, for setting arbitrary inputs by key.
    pub base_table: toml::Table,
    /// The text both configs were read from, for the identity hash.
    pub text: String,
}

pub fn load_sweep(path: &Path) -> Result<LoadedSweep, InputError> {
    let source = path.display().to_string();
    let text = crate::error::read_text(path)
        .map_err(|e| InputError::new(&source, "", format!("cannot read sweep config: {e}")))?;
    let file: SweepFile = toml::from_str(&text)
        .map_err(|e| crate::config::toml_error_in(&source, &text, &e, &["sweep", "inputs"]))?;
    check_sweep(path, source, text, file)
}

/// Check a parsed sweep file (read from `path`, whose text is `text`) and load its base
/// config: what `load_sweep` does after parsing, shared with the sensitivity configs, whose
/// designs run as sweeps of the same inputs.
pub fn check_sweep(
    path: &Path,
    source: String,
    text: String,
    file: SweepFile,
) -> Result<LoadedSweep, InputError> {
    let s = &file.sweep;
    let size = |key: &str, v: u64, lo: u64, hi: u64| {
        if v < lo || v > hi {
            Err(InputError::new(
                &source,
                key,
                format!("must be between {lo} and {hi} (got {v})"),
            ))
        } else {
            Ok(())
        }
    };
    size("sweep.n", s.n, 1, MAX_N)?;
    size(
        "sweep.histogram_bins",
        s.histogram_bins as u64,
        1,
        MAX_HISTOGRAM_BINS as u64,
    )?;
    size("sweep.batch_size", s.batch_size, 0, MAX_BATCH_SIZE)?;
    // The cap is on what varies (a fixed input is a constant, not a dimension of the study);
    // every input, fixed or not, takes one plan dimension.
    let varied = file
        .inputs
        .values()
        .filter(|d| !matches!(d, Dist::Fixed { .. }))
        .count();
    if varied > MAX_INPUTS || file.inputs.len() > SOBOL_DIMS {
        return Err(InputError::new(
            &source,
            "inputs",
            format!(
                "at most {MAX_INPUTS} varied inputs and {SOBOL_DIMS} in all (got {varied} and {})",
                file.inputs.len()
            ),
        ));
    }
    let (base, base_table, base_text) = load_base(&source, "sweep.base", path, &s.base)?;
    for (name, dist) in &file.inputs {
        let key = format!("inputs.{name}");
        dist.validate()
            .map_err(|(field, msg)| InputError::new(&source, format!("{key}.{field}"), msg))?;
        if name == "case" {
            let ids: Vec<u32> = base.config.cases.iter().map(|c| c.id).collect();
            let bad = |v: f64| v.fract() != 0.0 || !ids.contains(&(v as u32));
            let values: Vec<f64> = match dist {
                Dist::Fixed { value } => vec![*value],
                Dist::Discrete { values, .. } => values.clone(),
                _ => {
                    return Err(InputError::new(
                        &source,
                        format!("{key}.dist"),
                        "the case is drawn from `fixed` or `discrete` values",
                    ))
                }
            };
            if let Some(v) = values.iter().find(|v| bad(**v)) {
                return Err(InputError::new(
                    &source,
                    key,
                    format!("case {v} is not one of the base config's cases {ids:?}"),
                ));
            }
        } else {
            check_input_name(&source, &base.source, Some(&base_table), name)?;
            check_support(&source, &key, name, dist)?;
        }
    }
    if s.plan == Plan::Sobol && file.inputs.len() > SOBOL_DIMS {
        return Err(InputError::new(
            &source,
            "sweep.plan",
            format!(
                "sobol supports at most {SOBOL_DIMS} inputs (got {})",
                file.inputs.len()
            ),
        ));
    }
    Ok(LoadedSweep {
        source,
        file,
        base,
        base_table,
        text: format!("{text}\n---\n{base_text}"),
    })
}

/// The model config `base` names (relative to `path`, the file whose key `key` names it) with
/// its table for setting inputs by key and the text its identity covers: shared by sweep,
/// sensitivity and calibration configs. Errors name the key, or the model config's own file.
pub fn load_base(
    source: &str,
    key: &str,
    path: &Path,
    base: &str,
) -> Result<(LoadedConfig, toml::Table, String), InputError> {
    let base_path = path.parent().unwrap_or(Path::new(".")).join(base);
    // The base itself named by its key: the model config's own errors name its file.
    if base.trim().is_empty() {
        return Err(InputError::new(
            source,
            key,
            "is empty: name the model config, e.g. base = \"paper.toml\"",
        ));
    }
    if let Err(e) = crate::error::read_text(&base_path) {
        return Err(InputError::new(
            source,
            key,
            format!("cannot read {}: {e}", base_path.display()),
        ));
    }
    let base = load_config(&base_path, &[]).map_err(|mut e| {
        e.message = format!("{} (base of {source})", e.message);
        e
    })?;
    let mut base_text = std::fs::read_to_string(&base_path).unwrap_or_default();
    let mut base_table: toml::Table =
        toml::from_str(&base_text).map_err(|e| InputError::new(&base.source, "", e.to_string()))?;
    if base_table.contains_key("base") {
        // The model config names a base of its own: inputs are set on the merged config, and
        // the identity covers every value, not only this file's.
        base_table = toml::Table::try_from(&base.config)
            .map_err(|e| InputError::new(&base.source, "", e.to_string()))?;
        base_text.push_str(&format!("\n---\n{base_table}"));
    }
    Ok((base, base_table, base_text))
}

/// The input's support must lie in its key's valid range; an unbounded distribution needs
/// `out_of_range = "reject"` (draws outside become failed scenarios, never clipped values).
fn check_support(source: &str, key: &str, name: &str, dist: &Dist) -> Result<(), InputError> {
    let model_key = first_class_key(name).unwrap_or(name);
    let Some(range) = input_range(name) else {
        return Err(InputError::new(
            source,
            key,
            format!("`{model_key}` has no declared valid range, so it cannot be sampled"),
        ));
    };
    if range.integer {
        return Err(InputError::new(
            source,
            key,
            format!(
                "`{model_key}` takes whole numbers; sampling integer keys is not supported                  (run one sweep per value instead)"
            ),
        ));
    }
    let (lo, hi) = dist.support();
    let bounded = lo.is_finite() && hi.is_finite();
    if !bounded {
        if dist.out_of_range().is_none() {
            return Err(InputError::new(
                source,
                key,
                format!(
                    "a {} distribution is unbounded but `{model_key}` is valid only in {}: \
                     use truncated_normal (lo, hi) or uniform, or set out_of_range = \"reject\" \
                     to count draws outside the range as failed scenarios (status \
                     input_rejected)",
                    dist.kind(),
                    range.describe()
                ),
            ));
        }
        return Ok(());
    }
    if let Dist::Discrete { values, .. } = dist {
        if let Some(v) = values.iter().find(|v| !range.contains(**v)) {
            return Err(InputError::new(
                source,
                format!("{key}.values"),
                format!(
                    "{v} is outside `{model_key}`'s valid range {}",
                    range.describe()
                ),
            ));
        }
    } else if !range.contains_interval(lo, hi) {
        return Err(InputError::new(
            source,
            key,
            format!(
                "the {} distribution's support [{lo}, {hi}] reaches outside `{model_key}`'s \
                 valid range {}",
                dist.kind(),
                range.describe()
            ),
        ));
    }
    Ok(())
}

impl LoadedSweep {
    /// The crash model of this sweep: the base config, its inputs in the file's order.
    pub fn model(&self) -> crate::eval::CrashModel<'_> {
        crate::eval::CrashModel {
            source: &self.source,
            base: &self.base,
            base_table: Some(&self.base_table),
            names: self.file.inputs.keys().map(String::as_str).collect(),
            columns: std::sync::OnceLock::new(),
            stop: None,
        }
    }

    /// A stable identity of the sweep (both configs' text and the crate version): shards of
    /// different configs or versions must not merge.
    pub fn identity(&self) -> String {
        let text = format!("{}{}", self.text, env!("CARGO_PKG_VERSION"));
        format!("{:016x}", fnv1a64(text.as_bytes()))
    }
}

/// FNV-1a, 64 bit: config identities and partial.json checksums.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}
