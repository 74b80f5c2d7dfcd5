//! What the sweep and sensitivity jobs share to checkpoint and resume (`io::checkpoint`): the
//! options, the checks a checkpoint passes before a run takes it over, and what is said.

use crate::error::AppError;
use crate::io::checkpoint::{read_latest, CheckpointInfo, CheckpointPolicy, Loaded, RunIdentity};
use crate::io::output_dir::{OutputCommand, OutputDir};
use serde::de::DeserializeOwned;
use std::path::Path;

/// How a sweep or study checkpoints, and the checkpoint it resumes from.
pub struct Resume<C> {
    pub policy: CheckpointPolicy,
    /// Design units or scenarios per chunk (checkpoints go by chunks).
    pub chunk: u64,
    pub from: Option<Loaded<C>>,
}

/// Most runs per chunk (`--chunk`): a chunk's inputs and outputs are held in memory.
pub const MAX_CHUNK: u64 = 1 << 22;

impl<C> Resume<C> {
    /// `--checkpoint-interval` and `--chunk`, checked.
    pub fn from_options(interval_s: f64, chunk: u64) -> Result<Self, AppError> {
        if !(interval_s.is_finite() && interval_s >= 0.0) {
            return Err(AppError::Refused(format!(
                "--checkpoint-interval: must be a number of seconds, 0 or more (got {interval_s})"
            )));
        }
        if !(1..=MAX_CHUNK).contains(&chunk) {
            return Err(AppError::Refused(format!(
                "--chunk: must be between 1 and {MAX_CHUNK} runs (got {chunk})"
            )));
        }
        Ok(Self {
            policy: CheckpointPolicy {
                interval: std::time::Duration::from_secs_f64(interval_s.min(1e9)),
            },
            chunk,
            from: None,
        })
    }
}

/// Take `out` (`kind`'s) and open the backend (`open`), for a fresh run or, with `resume`,
/// one that continues the checkpoint an interrupted run left (`load` checks it against the
/// backend, so the backend is opened first then; a fresh run takes its output first, so a
/// refused --out costs no backend).
pub fn prepare_run<R, C>(
    out: &Path,
    force: bool,
    kind: OutputCommand,
    resume: bool,
    open: impl FnOnce() -> Result<R, AppError>,
    mut load: impl FnMut(&R, &Path) -> Result<Option<Loaded<C>>, AppError>,
) -> Result<(OutputDir, R, Option<Loaded<C>>), AppError> {
    if !resume {
        let dir = OutputDir::prepare(out, force, kind)?;
        return Ok((dir, open()?, None));
    }
    let runner = open()?;
    let (dir, from) =
        OutputDir::prepare_resuming(out, force, kind, &mut |staging| load(&runner, staging))?;
    if from.is_none() {
        eprintln!(
            "--resume: no checkpoint of an interrupted run of {} found; starting from the \
             beginning",
            out.display()
        );
    }
    Ok((dir, runner, from))
}

/// A checkpoint body's identity and configs, for the checks before a resume.
pub trait CheckpointBody: DeserializeOwned {
    fn run(&self) -> &RunIdentity;
    /// The configs as recorded (the sweep or study config and its base), to name what changed.
    fn configs(&self) -> serde_json::Value;
    /// Scenarios or design units done, and of how many (the shard's).
    fn done_of(&self) -> (u64, u64);
    fn unit(&self) -> &'static str;
}

/// Read the newest whole checkpoint of `staging` (tag `format`) and check that this run may
/// continue it: the same binary, config, shard, backend and precision (`now`, `configs`), or
/// the resume is refused naming what changed and nothing is touched.
pub fn load_checked<C: CheckpointBody>(
    staging: &Path,
    format: &str,
    now: &RunIdentity,
    configs: &serde_json::Value,
) -> Result<Option<Loaded<C>>, AppError> {
    let Some(loaded) = read_latest::<C>(staging, format)? else {
        return Ok(None);
    };
    let change = super::shards::first_difference(&loaded.body.configs(), configs)
        .map(|at| format!("its {at} differs"));
    if let Some(why) = now.refusal(loaded.body.run(), change) {
        return Err(AppError::Refused(format!(
            "--resume: the checkpoint {} cannot be continued by this run: {why}. Run the \
             command that began it, or run without --resume to start again (that removes the \
             checkpoint)",
            loaded.path.display()
        )));
    }
    for s in &loaded.skipped {
        eprintln!("warning: skipped a damaged checkpoint: {s}");
    }
    let (done, of) = loaded.body.done_of();
    eprintln!(
        "resuming from {}: {done} of {of} {}s done, {} to go",
        loaded.path.display(),
        loaded.body.unit(),
        of - done
    );
    Ok(Some(loaded))
}

/// A run's checkpoint counts as it begins: those of the run it resumes (`from`, at `at`), one
/// resume more.
pub fn resumed_base(from: Option<(&CheckpointInfo, u64)>) -> CheckpointInfo {
    match from {
        None => CheckpointInfo::default(),
        Some((before, at)) => CheckpointInfo {
            resumes: before.resumes + 1,
            resumed_at: Some(at),
            ..before.clone()
        },
    }
}
