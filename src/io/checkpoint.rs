//! Checkpoints of a running sweep's or study's mergeable state, so that a killed run (a
//! pre-empted node, SIGKILL, a power cut) continues where it stood (`--resume`).
//!
//! What the most trusted tools do, done here: like LS-DYNA's restart dumps, a checkpoint is
//! the whole state a run needs to go on (its aggregate or estimates, its failures, how far its
//! streamed CSV file is good), written at the end of a chunk, never inside one; like SQLite's
//! commit, a checkpoint is written to a temporary name, flushed to disk, then renamed into
//! place, and the one before it is kept until the next is in place, so that at every instant
//! at least one whole checkpoint is on disk; each carries the checksum of its body, so a torn
//! or damaged file (a disk that lied about its flush) is detected and the one before it used.
//!
//! Cost: checkpoints are written after a chunk when at least the policy's interval (60 s by
//! default) has passed since the last one, and never sooner than 50 times the last write's
//! own time after it, so writing them takes at most 2 % of the run. An interval of zero asks
//! for one after every chunk, whatever it costs.

use super::output_dir::write_atomic;
use super::sweep_files::{compact_envelope_json, parse_envelope};
use crate::error::AppError;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The staging directory's folder of checkpoints.
pub const CHECKPOINT_DIR: &str = "checkpoint";

/// The least time between checkpoints by default (`--checkpoint-interval`).
pub const DEFAULT_INTERVAL_S: f64 = 60.0;

/// The most of a run's time its checkpoints may take.
pub const COST_SHARE: f64 = 0.02;

/// How many checkpoints stay on disk: the newest and the one before it.
const KEPT: usize = 2;

/// When checkpoints are written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckpointPolicy {
    /// The least time between two checkpoints; zero: after every chunk, whatever it costs
    /// (tests, and chunks so slow that each is worth keeping).
    pub interval: Duration,
}

impl Default for CheckpointPolicy {
    fn default() -> Self {
        Self {
            interval: Duration::from_secs_f64(DEFAULT_INTERVAL_S),
        }
    }
}

/// Writes a run's checkpoints into `STAGING/checkpoint/`, numbered `00000001.json`, ….
pub struct Checkpointer {
    dir: PathBuf,
    policy: CheckpointPolicy,
    /// When the last checkpoint was written (or the run started).
    since: Instant,
    /// How long the last write took.
    last_cost: Duration,
    /// The next checkpoint's number.
    next: u64,
    /// Checkpoints written by this process, and the seconds they took.
    pub written: u64,
    pub seconds: f64,
}

impl Checkpointer {
    /// Checkpoints into `staging`; `after` is the number of the checkpoint a resumed run
    /// continued from (0: none).
    pub fn new(staging: &Path, policy: CheckpointPolicy, after: u64) -> Self {
        Self {
            dir: staging.join(CHECKPOINT_DIR),
            policy,
            since: Instant::now(),
            last_cost: Duration::ZERO,
            next: after + 1,
            written: 0,
            seconds: 0.0,
        }
    }

    /// Whether a checkpoint is due now, at the end of a chunk.
    pub fn due(&self) -> bool {
        if self.policy.interval.is_zero() {
            return true;
        }
        let wait = self
            .policy
            .interval
            .max(self.last_cost.mul_f64(1.0 / COST_SHARE));
        self.since.elapsed() >= wait
    }

    /// Write checkpoint `body` (tagged `format`) atomically, then drop all but the newest
    /// `KEPT`. `body` is built only here: a run pays for serialising only when one is due.
    pub fn write<T: Serialize>(&mut self, format: &str, body: &T) -> Result<(), AppError> {
        let t0 = Instant::now();
        std::fs::create_dir_all(&self.dir)
            .map_err(|e| AppError::io(&self.dir, "cannot create", e))?;
        let text = compact_envelope_json(format, body)?;
        write_atomic(&self.dir.join(file_name(self.next)), text.as_bytes())?;
        // The directory entry itself must reach the disk before the older checkpoint goes.
        if let Ok(d) = std::fs::File::open(&self.dir) {
            let _ = d.sync_all();
        }
        for (_, old) in numbered(&self.dir).into_iter().skip(KEPT) {
            let _ = std::fs::remove_file(old);
        }
        self.next += 1;
        self.written += 1;
        self.last_cost = t0.elapsed();
        self.seconds += self.last_cost.as_secs_f64();
        self.since = Instant::now();
        Ok(())
    }
}

fn file_name(number: u64) -> String {
    format!("{number:08}.json")
}

/// The checkpoint files of `dir`, newest first (temporary files of a write that was cut off
/// are not among them).
fn numbered(dir: &Path) -> Vec<(u64, PathBuf)> {
    let mut found: Vec<(u64, PathBuf)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            let number = name.strip_suffix(".json")?.parse().ok()?;
            Some((number, e.path()))
        })
        .collect();
    found.sort_by_key(|f| std::cmp::Reverse(f.0));
    found
}

/// Whether `staging` holds a checkpoint file (a whole one or not).
pub fn has_checkpoint(staging: &Path) -> bool {
    !numbered(&staging.join(CHECKPOINT_DIR)).is_empty()
}

/// A checkpoint read back.
#[derive(Debug)]
pub struct Loaded<T> {
    pub body: T,
    /// Its number (the next one written is one more).
    pub number: u64,
    pub path: PathBuf,
    /// Newer checkpoint files that were damaged or torn, and why: skipped.
    pub skipped: Vec<String>,
}

/// The newest whole checkpoint in `staging` (tag `format`): a damaged or torn newer one is
/// skipped, and said so. None when there is no checkpoint file at all; an error when every
/// one is damaged.
pub fn read_latest<T: DeserializeOwned>(
    staging: &Path,
    format: &str,
) -> Result<Option<Loaded<T>>, AppError> {
    let files = numbered(&staging.join(CHECKPOINT_DIR));
    if files.is_empty() {
        return Ok(None);
    }
    let mut skipped = Vec::new();
    for (number, path) in files {
        let text = match crate::error::read_text(&path) {
            Ok(t) => t,
            Err(e) => {
                skipped.push(format!("{}: {e}", path.display()));
                continue;
            }
        };
        match parse_envelope(&path, &text, format) {
            Ok(body) => {
                return Ok(Some(Loaded {
                    body,
                    number,
                    path,
                    skipped,
                }))
            }
            Err(e) => skipped.push(e.to_string()),
        }
    }
    Err(AppError::Refused(format!(
        "{}: no whole checkpoint to resume from ({}); run without --resume to start again",
        staging.display(),
        skipped.join("; ")
    )))
}

/// What a run's manifest says of its checkpoints (over every process of a resumed run).
#[derive(Debug, Clone, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct CheckpointInfo {
    pub written: u64,
    /// The time they took, and as a share of the run's wall time.
    pub seconds: f64,
    pub share_of_run: f64,
    /// How often the run was resumed, and where the last resume began (scenario or design
    /// unit index).
    pub resumes: u64,
    pub resumed_at: Option<u64>,
}

impl CheckpointInfo {
    /// These counts with `checkpointer`'s writes added.
    pub fn plus(&self, checkpointer: &Checkpointer) -> Self {
        Self {
            written: self.written + checkpointer.written,
            seconds: self.seconds + checkpointer.seconds,
            ..self.clone()
        }
    }

    /// The info of a run of `wall_s` seconds, or none when it neither wrote nor resumed one.
    pub fn of(self, wall_s: f64) -> Option<Self> {
        (self.written > 0 || self.resumes > 0).then(|| Self {
            share_of_run: self.seconds / wall_s.max(1e-9),
            ..self
        })
    }
}

/// The running executable's identity: FNV-1a 64 of its bytes (a rebuilt binary of the same
/// version differs), computed once.
pub fn executable_hash() -> String {
    static HASH: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HASH.get_or_init(|| match std::env::current_exe().and_then(std::fs::read) {
        Ok(bytes) => format!("fnv1a64:{:016x}", crate::sweep::config::fnv1a64(&bytes)),
        Err(e) => format!("unknown ({e})"),
    })
    .clone()
}

/// What a checkpoint says of the run that wrote it, checked before a resume: the same
/// binary, the same config, the same shard and backend, or the resume is refused naming what
/// changed.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct RunIdentity {
    pub version: String,
    pub executable: String,
    /// The config's identity (its text and the crate version).
    pub identity: String,
    pub shard_index: u64,
    pub shard_count: u64,
    pub backend: String,
    pub precision: String,
}

impl RunIdentity {
    /// This process's run.
    pub fn current(
        identity: String,
        shard: crate::sweep::run::Shard,
        backend: &str,
        precision: &str,
    ) -> Self {
        Self {
            version: env!("CARGO_PKG_VERSION").into(),
            executable: executable_hash(),
            identity,
            shard_index: shard.index,
            shard_count: shard.count,
            backend: backend.into(),
            precision: precision.into(),
        }
    }

    /// Why a checkpoint of `was` cannot be resumed by this run, if it cannot; `config_change`
    /// says what differs in the configs when their identities differ.
    pub fn refusal(&self, was: &RunIdentity, config_change: Option<String>) -> Option<String> {
        if was.version != self.version || was.executable != self.executable {
            return Some(format!(
                "it was written by another crashsweep binary (version {}, executable {}; this \
                 is version {}, executable {}): a resumed run must be computed by the binary \
                 that began it",
                was.version, was.executable, self.version, self.executable
            ));
        }
        if was.identity != self.identity {
            return Some(format!(
                "the config changed since: {}",
                config_change.unwrap_or_else(|| "its text differs".into())
            ));
        }
        if (was.shard_index, was.shard_count) != (self.shard_index, self.shard_count) {
            return Some(format!(
                "it is shard {}/{}, this run is shard {}/{}",
                was.shard_index, was.shard_count, self.shard_index, self.shard_count
            ));
        }
        if (was.backend.as_str(), was.precision.as_str())
            != (self.backend.as_str(), self.precision.as_str())
        {
            return Some(format!(
                "it ran on the {} backend in {}, this run is on {} in {}: resume it on the same \
                 backend and precision",
                was.backend, was.precision, self.backend, self.precision
            ));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_torn_newest_checkpoint_is_skipped_for_the_one_before() {
        let dir = tempfile::tempdir().unwrap();
        let policy = CheckpointPolicy {
            interval: Duration::ZERO,
        };
        let mut c = Checkpointer::new(dir.path(), policy, 0);
        for k in 1..=3u64 {
            c.write("test-1", &vec![k; 100]).unwrap();
        }
        // Only the newest two are kept.
        let files = numbered(&dir.path().join(CHECKPOINT_DIR));
        assert_eq!(files.iter().map(|f| f.0).collect::<Vec<_>>(), [3, 2]);
        let got: Loaded<Vec<u64>> = read_latest(dir.path(), "test-1").unwrap().unwrap();
        assert_eq!((got.number, got.body[0], got.skipped.len()), (3, 3, 0));
        // Tear the newest: cut it in half.
        let text = std::fs::read(&files[0].1).unwrap();
        std::fs::write(&files[0].1, &text[..text.len() / 2]).unwrap();
        let got: Loaded<Vec<u64>> = read_latest(dir.path(), "test-1").unwrap().unwrap();
        assert_eq!((got.number, got.body[0]), (2, 2));
        assert!(
            got.skipped[0].contains("00000003.json"),
            "{:?}",
            got.skipped
        );
        // Both damaged: refused, naming the directory.
        std::fs::write(&files[1].1, b"{").unwrap();
        let e = read_latest::<Vec<u64>>(dir.path(), "test-1").unwrap_err();
        assert!(e.to_string().contains("no whole checkpoint"), "{e}");
        // Another format's checkpoint is not taken for this one.
        let dir2 = tempfile::tempdir().unwrap();
        Checkpointer::new(dir2.path(), policy, 0)
            .write("other-1", &1u8)
            .unwrap();
        assert!(read_latest::<u8>(dir2.path(), "test-1").is_err());
    }

    #[test]
    fn the_cost_rule_spaces_checkpoints_by_fifty_times_their_write() {
        let dir = tempfile::tempdir().unwrap();
        let mut c = Checkpointer::new(
            dir.path(),
            CheckpointPolicy {
                interval: Duration::from_millis(1),
            },
            0,
        );
        std::thread::sleep(Duration::from_millis(2));
        assert!(c.due());
        c.last_cost = Duration::from_secs(1);
        c.since = Instant::now();
        assert!(!c.due(), "a 1 s write waits 50 s");
        c.since = Instant::now() - Duration::from_secs(51);
        assert!(c.due());
    }
}
