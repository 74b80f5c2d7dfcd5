//! Output directories that never hold a half-written result and never have two writers.
//!
//! - A run owns its target: an exclusive lock (`.NAME.lock` beside it, `flock`) is taken before
//!   any work; a second run is refused (exit 2) naming the holder, with or without `--force`.
//!   The kernel drops the lock when a process dies, so a crash leaves no stale lock.
//! - Everything is written into a staging directory beside the target (`.NAME.partial-PID`)
//!   and moved into place only when complete; an existing directory is replaced only with
//!   `--force`, and only if the same command wrote it (`OutputCommand`, recorded in
//!   `.crashsweep-output`): a plot never replaces results, a sweep never replaces a
//!   sensitivity study. A directory that holds another command's output is refused with or
//!   without `--force`.
//! - Interrupted runs remove their staging directory (`signals`), unless it holds a checkpoint
//!   (`checkpoint`: SIGTERM is how Slurm pre-empts and requeues); whatever an earlier run left
//!   (a killed process, a power cut) is removed by the next run that holds the lock, which says
//!   so: holding the lock proves that no live run owns those names. A run with `--resume`
//!   takes the newest leftover with a checkpoint over as its own staging directory instead.

use crate::error::AppError;
use std::fs;
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// Files by which a directory written before outputs named their command is recognised as a
/// run's results, and as a `plot`'s figures.
const RESULT_MARKERS: [&str; 3] = ["manifest.json", "summary.csv", "partial.json"];
const FIGURES_MARKER: &str = "report.html";

/// The command that writes an output directory: `--force` replaces only what the same command
/// wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputCommand {
    Paper,
    Run,
    Sweep,
    Sensitivity,
    Merge,
    Plot,
    Calibrate,
}

impl OutputCommand {
    const ALL: [OutputCommand; 7] = [
        OutputCommand::Paper,
        OutputCommand::Run,
        OutputCommand::Sweep,
        OutputCommand::Sensitivity,
        OutputCommand::Merge,
        OutputCommand::Plot,
        OutputCommand::Calibrate,
    ];

    /// The command's name, as `.crashsweep-output` records it.
    pub fn name(self) -> &'static str {
        match self {
            OutputCommand::Paper => "paper",
            OutputCommand::Run => "run",
            OutputCommand::Sweep => "sweep",
            OutputCommand::Sensitivity => "sensitivity",
            OutputCommand::Merge => "merge",
            OutputCommand::Plot => "plot",
            OutputCommand::Calibrate => "calibrate",
        }
    }

    fn parse(text: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == text.trim())
    }
}

/// The file in every output directory that names the command that wrote it.
pub const KIND_FILE: &str = ".crashsweep-output";

/// What an existing directory holds, as far as `--force` is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Holds {
    Output(OutputCommand),
    /// Written before outputs recorded their command: results (manifest.json, summary.csv or
    /// partial.json), or figures (report.html alone).
    OlderResults,
    OlderFigures,
    /// Nothing crashsweep recognises.
    Unknown,
    Empty,
}

fn holds(target: &Path) -> Result<Holds, AppError> {
    if fs::read_dir(target)?.next().is_none() {
        return Ok(Holds::Empty);
    }
    if let Ok(text) = fs::read_to_string(target.join(KIND_FILE)) {
        if let Some(k) = OutputCommand::parse(&text) {
            return Ok(Holds::Output(k));
        }
    }
    let has = |m: &str| target.join(m).is_file();
    Ok(if RESULT_MARKERS.iter().any(|m| has(m)) {
        Holds::OlderResults
    } else if has(FIGURES_MARKER) {
        Holds::OlderFigures
    } else {
        Holds::Unknown
    })
}

/// Reads and checks the checkpoint of an interrupted run's staging directory (`None`: it
/// holds none).
pub type LoadCheckpoint<'a, T> = dyn FnMut(&Path) -> Result<Option<T>, AppError> + 'a;

pub struct OutputDir {
    target: PathBuf,
    staging: PathBuf,
    /// Held for the directory's lifetime: dropping it releases the output's lock.
    _lock: OutputLock,
    committed: bool,
}

/// The exclusive lock on one output name.
struct OutputLock {
    path: PathBuf,
    file: fs::File,
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Remove the name while still holding the lock: a run that opened the old file and
        // gets the lock after us sees that its file is no longer at the path, and retries.
        let _ = fs::remove_file(&self.path);
        super::signals::unregister(&self.path);
        let _ = self.file.unlock();
    }
}

fn refused(msg: String) -> AppError {
    AppError::Refused(msg)
}

/// The lock file's content: who holds it.
fn holder_text(target: &Path) -> String {
    let args: Vec<String> = std::env::args().collect();
    let host = fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "this host".into());
    let since = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    format!(
        "pid {} on {host}, since {}, writing {}: {}",
        std::process::id(),
        utc_text(since),
        target.display(),
        crate::error::excerpt(&args.join(" "), 200)
    )
}

/// Seconds since the Unix epoch as `YYYY-MM-DD hh:mm:ss UTC` (the proleptic Gregorian
/// calendar, by Hinnant's days-to-civil).
fn utc_text(secs: u64) -> String {
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + (month <= 2) as i64;
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(unix)]
fn same_file(a: &fs::File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (a.metadata(), fs::metadata(path)) {
        (Ok(x), Ok(y)) => x.ino() == y.ino() && x.dev() == y.dev(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &fs::File, path: &Path) -> bool {
    path.exists()
}

impl OutputLock {
    fn take(target: &Path, path: PathBuf) -> Result<Self, AppError> {
        for _ in 0..10 {
            let mut file = fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| {
                    refused(format!(
                        "{}: cannot be written: {} takes no new files ({e})",
                        target.display(),
                        path.parent().unwrap_or(Path::new(".")).display()
                    ))
                })?;
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => {
                    let mut who = String::new();
                    let _ = file.read_to_string(&mut who);
                    return Err(refused(format!(
                        "{}: another crashsweep run is writing this output ({}); wait for it \
                         to finish or choose another --out",
                        target.display(),
                        if who.trim().is_empty() {
                            "holder unknown".to_string()
                        } else {
                            who.trim().to_string()
                        }
                    )));
                }
                Err(fs::TryLockError::Error(e)) => {
                    return Err(AppError::io(&path, "cannot lock", e))
                }
            }
            if !same_file(&file, &path) {
                // The holder we waited on removed this name as it finished: take the new one.
                continue;
            }
            file.set_len(0)?;
            file.rewind()?;
            file.write_all(holder_text(target).as_bytes())?;
            file.flush()?;
            super::signals::register(path.clone());
            return Ok(Self { path, file });
        }
        Err(AppError::Runtime(format!(
            "{}: the lock kept changing hands; try again",
            path.display()
        )))
    }
}

impl OutputDir {
    /// Take the target's lock, refuse an existing `target` unless `force` (and then only a
    /// crashsweep output), clear what interrupted runs left, create the staging directory.
    pub fn prepare(target: &Path, force: bool, kind: OutputCommand) -> Result<Self, AppError> {
        Ok(Self::open::<()>(target, force, kind, None)?.0)
    }

    /// `prepare` for `--resume`: under the lock, the staging directory that an interrupted
    /// run of this output left with a checkpoint (the newest, if several) is handed to `load`,
    /// which reads and checks its checkpoint. When it gives one back, that directory becomes
    /// this run's staging directory (its streamed files and checkpoints kept), and the other
    /// leftovers are removed as `prepare` removes them; when `load` refuses, nothing is
    /// removed or written (the checkpoint stays for a resume that fits it). With no
    /// checkpoint left, this is `prepare`.
    pub fn prepare_resuming<T>(
        target: &Path,
        force: bool,
        kind: OutputCommand,
        load: &mut LoadCheckpoint<T>,
    ) -> Result<(Self, Option<T>), AppError> {
        Self::open(target, force, kind, Some(load))
    }

    fn open<T>(
        target: &Path,
        force: bool,
        kind: OutputCommand,
        resume: Option<&mut LoadCheckpoint<T>>,
    ) -> Result<(Self, Option<T>), AppError> {
        let name = target
            .file_name()
            .filter(|n| *n != "." && *n != "..")
            .ok_or_else(|| {
                refused(format!(
                    "{}: --out needs a directory name (not `.`, `..` or a root)",
                    target.display()
                ))
            })?
            .to_string_lossy()
            .to_string();
        check_target(target, force, kind)?;
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        // The first ancestor that exists must be a directory crashsweep may write in: a bad
        // --out is refused (exit 2) naming what is in the way, before anything is made.
        if let Some(blocker) = parent.ancestors().find(|a| a.exists()) {
            if !blocker.is_dir() {
                return Err(refused(format!(
                    "{}: cannot be created: {} is a file, not a directory",
                    target.display(),
                    blocker.display()
                )));
            }
        }
        fs::create_dir_all(parent).map_err(|e| AppError::io(parent, "cannot create", e))?;
        let lock = OutputLock::take(target, parent.join(format!(".{name}.lock")))?;
        // Checked again under the lock: a run that held it may have just committed.
        check_target(target, force, kind)?;
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        let mut resumed = None;
        if let Some(load) = resume {
            if let Some(left) = newest_checkpointed(parent, &name, kind) {
                if let Some(t) = load(&left)? {
                    fs::rename(&left, &staging)
                        .map_err(|e| AppError::io(&left, "cannot take over", e))?;
                    resumed = Some(t);
                }
            }
        }
        remove_leftovers(parent, &name, &staging);
        fs::create_dir_all(&staging).map_err(|e| AppError::io(&staging, "cannot create", e))?;
        super::signals::register(staging.clone());
        fs::write(staging.join(KIND_FILE), format!("{}\n", kind.name()))
            .map_err(|e| AppError::io(&staging, "cannot write", e))?;
        Ok((
            Self {
                target: target.to_path_buf(),
                staging,
                _lock: lock,
                committed: false,
            },
            resumed,
        ))
    }

    /// Write one file (relative path) into the staging directory, itself via a temporary name.
    pub fn write(&self, rel: &str, contents: &str) -> Result<(), AppError> {
        self.write_bytes(rel, contents.as_bytes())
    }

    /// Write one binary file (an image), as `write` does.
    pub fn write_bytes(&self, rel: &str, contents: &[u8]) -> Result<(), AppError> {
        let path = self.staging.join(rel);
        if let Some(dir) = path.parent() {
            fs::create_dir_all(dir)?;
        }
        write_atomic(&path, contents)
    }

    /// A path inside the staging directory, for files streamed rather than written whole (the
    /// staging directory is itself the temporary name).
    pub fn staging_path(&self, rel: &str) -> PathBuf {
        self.staging.join(rel)
    }

    /// The staging directory (checkpoints go in it).
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// Move the finished directory into place (replacing the old one, which `prepare` allowed).
    pub fn commit(mut self) -> Result<PathBuf, AppError> {
        let old = self.target.with_file_name(format!(
            ".{}.old-{}",
            self.target
                .file_name()
                .unwrap_or_default()
                .to_string_lossy(),
            std::process::id()
        ));
        let replacing = self.target.exists();
        if replacing {
            fs::rename(&self.target, &old)
                .map_err(|e| AppError::io(&self.target, "cannot move aside", e))?;
            super::signals::register(old.clone());
        }
        fs::rename(&self.staging, &self.target)
            .map_err(|e| AppError::io(&self.target, "cannot move into place", e))?;
        self.committed = true;
        super::signals::unregister(&self.staging);
        if replacing {
            let _ = fs::remove_dir_all(&old);
            super::signals::unregister(&old);
        }
        if !self.target.is_dir() {
            return Err(AppError::Runtime(format!(
                "{}: the results are not in place after the move",
                self.target.display()
            )));
        }
        Ok(self.target.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            // A run that failed after a checkpoint (a lost device, a full disk) can be resumed
            // once the cause is fixed; the next run without --resume removes it.
            if super::checkpoint::has_checkpoint(&self.staging) {
                eprintln!(
                    "kept {} for its checkpoint: the same command with --resume continues from it",
                    self.staging.display()
                );
            } else {
                let _ = fs::remove_dir_all(&self.staging);
            }
            super::signals::unregister(&self.staging);
        }
    }
}

/// Whether `target` may be written by `kind`: absent, or (with `force`) what the same command
/// wrote. Another command's output is refused with or without `force`.
fn check_target(target: &Path, force: bool, kind: OutputCommand) -> Result<(), AppError> {
    let Ok(meta) = fs::symlink_metadata(target) else {
        return Ok(());
    };
    if !meta.is_dir() {
        return Err(refused(format!(
            "{}: exists and is {}, not an output directory; remove it or choose another --out \
             (--force replaces only a crashsweep output directory)",
            target.display(),
            if meta.file_type().is_symlink() {
                "a symbolic link"
            } else {
                "a regular file"
            }
        )));
    }
    let held = holds(target)?;
    let other = match held {
        Holds::Output(k) if k != kind => Some(format!("the output of `crashsweep {}`", k.name())),
        Holds::OlderResults if kind == OutputCommand::Plot => Some("a run's results".to_string()),
        Holds::OlderFigures if kind != OutputCommand::Plot => Some("figures".to_string()),
        _ => None,
    };
    if let Some(other) = other {
        return Err(refused(format!(
            "{}: holds {other}; `crashsweep {}` does not replace it, with or without --force: \
             choose another --out",
            target.display(),
            kind.name()
        )));
    }
    if !force {
        return Err(refused(format!(
            "{}: output directory exists; pass --force to replace it",
            target.display()
        )));
    }
    if held == Holds::Unknown {
        return Err(refused(format!(
            "{}: --force replaces only a crashsweep output directory, and this one has none of \
             {}, {FIGURES_MARKER}; remove it yourself if it is meant to go",
            target.display(),
            RESULT_MARKERS.join(", ")
        )));
    }
    Ok(())
}

/// The staging directory an interrupted run of `kind` left for NAME with a checkpoint, the
/// most recently written if several (the caller holds the lock on NAME).
fn newest_checkpointed(parent: &Path, name: &str, kind: OutputCommand) -> Option<PathBuf> {
    let prefix = format!(".{name}.partial-");
    fs::read_dir(parent)
        .ok()?
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .map(|e| e.path())
        .filter(|p| super::checkpoint::has_checkpoint(p))
        .filter(|p| {
            fs::read_to_string(p.join(KIND_FILE))
                .ok()
                .and_then(|t| OutputCommand::parse(&t))
                == Some(kind)
        })
        .max_by_key(|p| {
            fs::metadata(p.join(super::checkpoint::CHECKPOINT_DIR))
                .and_then(|m| m.modified())
                .ok()
        })
}

/// Remove `.NAME.partial-*` and `.NAME.old-*` beside the target but `ours` (a resumed run's
/// staging directory): the caller holds the lock on NAME, so no live run owns them.
fn remove_leftovers(parent: &Path, name: &str, ours: &Path) {
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    let prefixes = [format!(".{name}.partial-"), format!(".{name}.old-")];
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().to_string();
        if prefixes.iter().any(|p| file.starts_with(p.as_str())) && e.path() != ours {
            let path = e.path();
            let checkpointed = super::checkpoint::has_checkpoint(&path);
            let removed = if path.is_dir() {
                fs::remove_dir_all(&path)
            } else {
                fs::remove_file(&path)
            };
            match removed {
                Ok(()) => eprintln!(
                    "removed {}, left by an interrupted run{}",
                    path.display(),
                    if checkpointed {
                        " (it held a checkpoint: --resume would have continued it)"
                    } else {
                        ""
                    }
                ),
                Err(err) => eprintln!(
                    "warning: cannot remove {}, left by an interrupted run: {err}",
                    path.display()
                ),
            }
        }
    }
}

/// Write to a temporary file beside `path` (tempfile: a unique name, removed if anything
/// fails), flush it to disk, then rename it over `path`.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), AppError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let prefix = format!(
        ".{}.tmp-",
        path.file_name().unwrap_or_default().to_string_lossy()
    );
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix);
    // Results are for sharing: the umask decides, as for any file (tempfile's default is 0600).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder
        .tempfile_in(dir)
        .map_err(|e| AppError::io(dir, "cannot create a temporary file", e))?;
    tmp.write_all(contents)
        .and_then(|_| tmp.as_file().sync_all())
        .map_err(|e| AppError::io(tmp.path(), "cannot write", e))?;
    tmp.persist(path)
        .map_err(|e| AppError::io(path, "cannot rename into place", e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_text_names_the_calendar_date() {
        assert_eq!(super::utc_text(0), "1970-01-01 00:00:00 UTC");
        // The lock time seen in the field report, and a leap day.
        assert_eq!(super::utc_text(1_797_897_685), "2026-12-22 00:01:25 UTC");
        assert_eq!(super::utc_text(951_782_400), "2000-02-29 00:00:00 UTC");
    }
}
