//! Interrupted runs leave nothing behind: on SIGINT, SIGTERM or SIGHUP the paths registered
//! here (staging directories, output locks) are removed and the process exits with 128 + the
//! signal number, as a shell reports it. A staging directory that holds a checkpoint is kept
//! for `--resume` (the next run without it removes it).

use std::path::PathBuf;
use std::sync::Mutex;

/// The registered paths, each with whether an interruption reports its removal (a staging
/// directory: yes; the private runtime directory, which is no result of the run: no).
static CLEANUP: Mutex<Vec<(PathBuf, bool)>> = Mutex::new(Vec::new());

/// Remove `path` (file or directory) if the process is interrupted before `unregister`; a
/// directory's removal is reported.
pub fn register(path: PathBuf) {
    CLEANUP
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push((path, true));
}

/// `register`, removed without a word (the private runtime directory).
fn register_quiet(path: PathBuf) {
    CLEANUP
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push((path, false));
}

pub fn unregister(path: &std::path::Path) {
    CLEANUP
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|(p, _)| p != path);
}

fn remove(path: &std::path::Path) {
    // Files may still be appearing in a staging directory: a few tries.
    for _ in 0..5 {
        let gone = if path.is_dir() {
            std::fs::remove_dir_all(path).is_ok()
        } else {
            std::fs::remove_file(path).is_ok()
        };
        if gone || !path.exists() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Remove every registered path now (normal exit: the private runtime directory).
pub fn cleanup_now() {
    let paths = std::mem::take(&mut *CLEANUP.lock().unwrap_or_else(|e| e.into_inner()));
    for (p, _) in paths.iter().rev() {
        remove(p);
    }
}

/// Start the signal thread (once, at program start).
#[cfg(unix)]
pub fn install() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            let paths = std::mem::take(&mut *CLEANUP.lock().unwrap_or_else(|e| e.into_inner()));
            for (p, announce) in paths.iter().rev() {
                let staging = *announce && p.is_dir();
                // SIGTERM is how Slurm and Kubernetes pre-empt (and requeue): what a run's
                // checkpoint holds is kept for `--resume`.
                if staging && super::checkpoint::has_checkpoint(p) {
                    eprintln!(
                        "interrupted: kept the staging directory {} for its checkpoint; the same \
                         command with --resume continues from it (without, the next run \
                         removes it)",
                        p.display()
                    );
                    continue;
                }
                remove(p);
                if staging {
                    eprintln!("interrupted: removed the staging directory {}", p.display());
                }
            }
            std::process::exit(128 + sig);
        }
    });
}

#[cfg(not(unix))]
pub fn install() {}

/// Mesa's Vulkan drivers print "XDG_RUNTIME_DIR is invalid or not set" on every start when it
/// is missing (CI, containers, cron), which reads like a failure: give them a private one.
pub fn private_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir()) {
        return;
    }
    remove_dead_runtime_dirs(&std::env::temp_dir());
    let dir = std::env::temp_dir().join(format!("{RUNTIME_PREFIX}{}", std::process::id()));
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
        register_quiet(dir);
    }
}

const RUNTIME_PREFIX: &str = "crashsweep-runtime-";

/// The private runtime directories of runs that were killed (SIGKILL leaves no chance to clean
/// up): those whose process no longer exists. Only where /proc tells (Linux); elsewhere they
/// stay.
fn remove_dead_runtime_dirs(tmp: &std::path::Path) {
    let proc = std::path::Path::new("/proc");
    if !proc.join("self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(tmp) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        let Some(pid) = name.strip_prefix(RUNTIME_PREFIX) else {
            continue;
        };
        if pid.parse::<u32>().is_ok() && !proc.join(pid).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}
