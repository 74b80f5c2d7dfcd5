//! What every merge does with its shards, whichever job wrote them: read each partial.json
//! (format, checksum), check it alone (index, range, counts) and against the first (version,
//! config), then the set (every index once, one backend and precision unless allowed); and,
//! after the merge, concatenate their streamed CSV files and report what they refused.

use super::outcome::report_rejected;
use crate::error::AppError;
use crate::io::output_dir::OutputDir;
use crate::io::sweep_files::{read_envelope, RunInfo};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

/// What a merge needs of a shard's partial.json body.
pub trait ShardPartial: serde::de::DeserializeOwned {
    /// partial.json's format tag.
    const FORMAT: &'static str;
    /// What the shards are of, in messages (`sweep`, `sensitivity`).
    const WHAT: &'static str;
    fn index(&self) -> u64;
    fn count(&self) -> u64;
    fn version(&self) -> &str;
    fn run(&self) -> &RunInfo;
    /// Its invariants besides the index (its range, its counts), the first broken in words.
    fn check(&self) -> Result<(), String>;
    /// A shard of the same config as `first` (identity, size, files asked for).
    fn same_config(&self, first: &Self) -> bool;
    /// What else differs from `first` that a merge refuses, in words ("X but Y"; `None`: nothing).
    fn differs(&self, _first: &Self) -> Option<String> {
        None
    }
}

/// `ShardPartial`'s accessors of a partial.json body with the fields `shard_index`,
/// `shard_count`, `version` and `run`, as every job's has.
macro_rules! shard_fields {
    () => {
        fn index(&self) -> u64 {
            self.shard_index
        }

        fn count(&self) -> u64 {
            self.shard_count
        }

        fn version(&self) -> &str {
            &self.version
        }

        fn run(&self) -> &RunInfo {
            &self.run
        }
    };
}
pub(super) use shard_fields;

/// Read and check every shard before anything is written (the caller takes the output's lock
/// after this), sorted by index.
pub fn read_shards<P: ShardPartial>(
    shard_dirs: &[PathBuf],
    allow_mixed: bool,
) -> Result<Vec<(PathBuf, P)>, AppError> {
    if shard_dirs.is_empty() {
        return Err(AppError::Refused(
            "merge: name at least one shard directory".into(),
        ));
    }
    let mut parts: Vec<(PathBuf, P)> = Vec::new();
    for d in shard_dirs {
        let p: P = read_envelope(d, P::FORMAT)?;
        let partial = d.join("partial.json");
        check_index(&partial, p.index(), p.count())?;
        p.check().map_err(|what| {
            AppError::Refused(format!(
                "{}: inconsistent partial.json: {what}",
                partial.display()
            ))
        })?;
        parts.push((d.clone(), p));
    }
    let (first_dir, first) = &parts[0];
    for (d, p) in &parts[1..] {
        check_same_run(
            P::WHAT,
            (d, p.version(), p.same_config(first), p.count()),
            (first_dir, first.version(), first.count()),
        )?;
        if let Some(why) = p.differs(first) {
            return Err(AppError::Refused(format!(
                "{}: {why} in {}",
                d.display(),
                first_dir.display()
            )));
        }
    }
    let shards: Vec<(&PathBuf, u64, &RunInfo)> =
        parts.iter().map(|(d, p)| (d, p.index(), p.run())).collect();
    check_shard_set_and_mix(&shards, first.count(), allow_mixed)?;
    parts.sort_by_key(|(_, p)| p.index());
    Ok(parts)
}

/// The merged shards' runs and (directory, index), in shard order, as the manifest lists them.
pub fn shard_runs<P: ShardPartial>(parts: &[(PathBuf, P)]) -> (Vec<RunInfo>, Vec<(PathBuf, u64)>) {
    parts
        .iter()
        .map(|(d, p)| (p.run().clone(), (d.clone(), p.index())))
        .unzip()
}

/// Report the inputs every shard refused, added up.
pub fn report_rejected_runs(runs: &[RunInfo]) {
    let rejected: u64 = runs.iter().map(|r| r.rejected).sum();
    let examples: Vec<String> = runs
        .iter()
        .flat_map(|r| r.rejected_examples.clone())
        .collect();
    report_rejected(rejected, &examples);
}

/// What every merge checks of its set of shards `(dir, index, run)`: every index of `count`
/// exactly once, and one backend and precision unless a mix is allowed.
fn check_shard_set_and_mix(
    shards: &[(&PathBuf, u64, &RunInfo)],
    count: u64,
    allow_mixed: bool,
) -> Result<(), AppError> {
    let indexed: Vec<(&PathBuf, u64)> = shards.iter().map(|(d, i, _)| (*d, *i)).collect();
    check_shard_set(&indexed, count)?;
    let mut kinds: Vec<(&PathBuf, u64, String)> = shards
        .iter()
        .map(|(d, i, r)| (*d, *i, format!("{} {}", r.backend, r.precision)))
        .collect();
    // Listed in shard order, as the merged manifest lists them.
    kinds.sort_by_key(|(_, i, _)| *i);
    let kinds: Vec<(&PathBuf, String)> = kinds.into_iter().map(|(d, _, k)| (d, k)).collect();
    check_mix(&kinds, allow_mixed)
}

/// A shard `(dir, version, same config, count)` against the first `(dir, version, count)`:
/// the same crate version, and a shard of the same `what` config split as many ways.
fn check_same_run(
    what: &str,
    shard: (&PathBuf, &str, bool, u64),
    first: (&PathBuf, &str, u64),
) -> Result<(), AppError> {
    let ((d, version, same_config, count), (first_dir, first_version, first_count)) =
        (shard, first);
    if version != first_version {
        return Err(AppError::Refused(format!(
            "{}: crate version {version} differs from {first_version} in {}",
            d.display(),
            first_dir.display()
        )));
    }
    if !same_config || count != first_count {
        return Err(AppError::Refused(format!(
            "{}: shard of a different {what} config than {}",
            d.display(),
            first_dir.display()
        )));
    }
    Ok(())
}

/// A shard's index must be below its count.
fn check_index(partial: &Path, index: u64, count: u64) -> Result<(), AppError> {
    if count == 0 || index >= count {
        return Err(AppError::Refused(format!(
            "{}: inconsistent partial.json: shard index {index} is not below its count {count}",
            partial.display()
        )));
    }
    Ok(())
}

/// Every shard index of `count` exactly once.
fn check_shard_set(parts: &[(&PathBuf, u64)], count: u64) -> Result<(), AppError> {
    let mut seen: Vec<Vec<&PathBuf>> = vec![Vec::new(); count as usize];
    for (d, i) in parts {
        seen[*i as usize].push(d);
    }
    let dup: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, v)| v.len() > 1)
        .map(|(i, v)| {
            format!(
                "{i} ({})",
                v.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    if !dup.is_empty() {
        return Err(AppError::Refused(format!(
            "merge: duplicated shards: {}",
            dup.join("; ")
        )));
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_empty())
        .map(|(i, _)| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(AppError::Refused(format!(
            "merge: missing shards {} of {count}",
            missing.join(", "),
        )));
    }
    Ok(())
}

/// Shards of one backend and precision, unless a mix is allowed (then warned about).
fn check_mix(kinds: &[(&PathBuf, String)], allow_mixed: bool) -> Result<(), AppError> {
    if kinds.iter().all(|(_, k)| *k == kinds[0].1) {
        return Ok(());
    }
    let list: Vec<String> = kinds
        .iter()
        .map(|(d, k)| format!("{} ({k})", d.display()))
        .collect();
    if !allow_mixed {
        return Err(AppError::Refused(format!(
            "merge: the shards ran on different backends or precisions: {}; pass \
             --allow-mixed to merge them anyway (the manifest records the mix)",
            list.join(", ")
        )));
    }
    eprintln!(
        "warning: merging shards of different backends or precisions: {}",
        list.join(", ")
    );
    Ok(())
}

/// Concatenate the CSV file `name` of every shard directory, in the order given, into the
/// merged directory: the same header in each, `rows` rows each, every row passing `check`
/// (shard position, row number from 0, the line; `Some(why)` refuses).
pub fn concat_csv(
    dir: &OutputDir,
    name: &str,
    files: &[(PathBuf, u64)],
    check: &dyn Fn(usize, u64, &str) -> Option<String>,
) -> Result<(), AppError> {
    let out = std::fs::File::create(dir.staging_path(name))?;
    let mut out = std::io::BufWriter::new(out);
    let mut header: Option<String> = None;
    for (part, (d, rows)) in files.iter().enumerate() {
        let path = d.join(name);
        let f = std::fs::File::open(&path)
            .map_err(|e| AppError::Refused(format!("{}: cannot read: {e}", path.display())))?;
        let mut lines = std::io::BufReader::new(f).lines();
        let h = lines
            .next()
            .transpose()?
            .ok_or_else(|| AppError::Refused(format!("{}: empty file", path.display())))?;
        match &header {
            None => {
                writeln!(out, "{h}")?;
                header = Some(h);
            }
            Some(first) if *first != h => {
                return Err(AppError::Refused(format!(
                    "{}: header differs from the first shard's",
                    path.display()
                )))
            }
            Some(_) => {}
        }
        let mut k = 0u64;
        for line in lines {
            let line = line?;
            let why = if k >= *rows {
                Some(format!("more than the shard's {rows} rows"))
            } else {
                check(part, k, &line)
            };
            if let Some(why) = why {
                return Err(AppError::Refused(format!("{}: {why}", path.display())));
            }
            writeln!(out, "{line}")?;
            k += 1;
        }
        if k != *rows {
            return Err(AppError::Refused(format!(
                "{}: {k} rows, the shard holds {rows}",
                path.display()
            )));
        }
    }
    out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    Ok(())
}
