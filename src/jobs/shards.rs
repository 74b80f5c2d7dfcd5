//! What every merge does with its shards, whichever job wrote them: read each partial.json
//! (format, checksum), check it alone (index, range, counts) and against the first (version,
//! config), then the set (every index once, one backend and precision unless allowed); and,
//! after the merge, concatenate their streamed CSV files and report what they refused.

use super::outcome::report_rejected;
use crate::error::AppError;
use crate::io::output_dir::OutputDir;
use crate::io::sweep_files::{read_envelope, RunInfo};
use std::collections::BTreeMap;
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
    /// The partial.json field (identity, size, files asked for) that makes this a shard of
    /// another config than `first`'s; `None`: the same config.
    fn config_difference(&self, first: &Self) -> Option<String>;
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
            (d, p.version(), p.config_difference(first), p.count()),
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

/// A shard `(dir, version, config difference, count)` against the first `(dir, version, count)`:
/// the same crate version, and a shard of the same `what` config split as many ways.
fn check_same_run(
    what: &str,
    shard: (&PathBuf, &str, Option<String>, u64),
    first: (&PathBuf, &str, u64),
) -> Result<(), AppError> {
    let ((d, version, difference, count), (first_dir, first_version, first_count)) = (shard, first);
    if version != first_version {
        return Err(AppError::Refused(format!(
            "{}: crate version {version} differs from {first_version} in {}",
            d.display(),
            first_dir.display()
        )));
    }
    if count != first_count {
        return Err(AppError::Refused(format!(
            "{}: shard_count {count}, but {} is one of {first_count}: shards of one split \
             merge",
            d.display(),
            first_dir.display()
        )));
    }
    if let Some(field) = difference {
        return Err(AppError::Refused(format!(
            "{}: shard of a different {what} config than {}: its partial.json's {field} \
             differs",
            d.display(),
            first_dir.display()
        )));
    }
    Ok(())
}

/// The first place (a dotted path) where two shards' recorded configs differ, for a refusal to
/// name: the identity is a hash of them.
pub fn first_difference<T: serde::Serialize>(a: &T, b: &T) -> Option<String> {
    fn walk(a: &serde_json::Value, b: &serde_json::Value, at: String) -> Option<String> {
        use serde_json::Value::Object;
        match (a, b) {
            (serde_json::Value::Array(x), serde_json::Value::Array(y)) if x.len() == y.len() => x
                .iter()
                .zip(y)
                .enumerate()
                .find_map(|(i, (p, q))| walk(p, q, format!("{at}[{i}]"))),
            (Object(x), Object(y)) => x
                .keys()
                .chain(y.keys().filter(|k| !x.contains_key(*k)))
                .find_map(|k| {
                    let next = if at.is_empty() {
                        k.clone()
                    } else {
                        format!("{at}.{k}")
                    };
                    let null = serde_json::Value::Null;
                    walk(x.get(k).unwrap_or(&null), y.get(k).unwrap_or(&null), next)
                }),
            _ => (a != b).then_some(at),
        }
    }
    let (a, b) = (serde_json::to_value(a).ok()?, serde_json::to_value(b).ok()?);
    walk(&a, &b, String::new())
}

/// The words for a differing identity: where the recorded configs differ, if they do.
pub fn identity_difference(config: Option<String>) -> String {
    match config {
        Some(at) => format!("identity (its {at} differs)"),
        None => "identity (the config and its base)".into(),
    }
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
    // By index, not a slot per shard of the count: a damaged partial.json's count can be
    // anything up to u64::MAX.
    let mut seen: BTreeMap<u64, Vec<&PathBuf>> = BTreeMap::new();
    for (d, i) in parts {
        seen.entry(*i).or_default().push(d);
    }
    let dup: Vec<String> = seen
        .iter()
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
    let absent = count.saturating_sub(seen.len() as u64);
    if absent > 0 {
        let missing: Vec<String> = (0..count)
            .filter(|i| !seen.contains_key(i))
            .take(SHOWN)
            .map(|i| i.to_string())
            .collect();
        let more = match absent as usize - missing.len() {
            0 => String::new(),
            k => format!(" and {k} more"),
        };
        let given: Vec<String> = seen
            .iter()
            .take(SHOWN)
            .map(|(i, d)| format!("shard {i} in {}", d[0].display()))
            .collect();
        let given_more = match seen.len() - given.len() {
            0 => String::new(),
            k => format!(", and {k} more"),
        };
        return Err(AppError::Refused(format!(
            "merge: missing shards {}{more} of {count} (given: {}{given_more}); run each with \
             --shard I/{count} into its own directory and merge again",
            missing.join(", "),
            given.join(", "),
        )));
    }
    Ok(())
}

/// The most shards a refusal lists by name.
const SHOWN: usize = 10;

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
