//! Output directories that never hold a half-written result: everything is written into a
//! staging directory beside the target and moved into place only when complete. An existing
//! directory is replaced only with `--force`.

use super::error::AppError;
use std::fs;
use std::path::{Path, PathBuf};

pub struct OutputDir {
    target: PathBuf,
    staging: PathBuf,
    force: bool,
    committed: bool,
}

impl OutputDir {
    /// Refuse an existing `target` unless `force`; create the staging directory.
    pub fn prepare(target: &Path, force: bool) -> Result<Self, AppError> {
        if target.exists() && !force {
            return Err(AppError::Refused(format!(
                "{}: output directory exists; pass --force to replace it",
                target.display()
            )));
        }
        let name = target
            .file_name()
            .ok_or_else(|| {
                AppError::Refused(format!("{}: not a directory name", target.display()))
            })?
            .to_string_lossy()
            .to_string();
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        fs::create_dir_all(parent)
            .map_err(|e| AppError::Runtime(format!("{}: cannot create: {e}", parent.display())))?;
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging)?;
        }
        fs::create_dir_all(&staging)
            .map_err(|e| AppError::Runtime(format!("{}: cannot create: {e}", staging.display())))?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
            force,
            committed: false,
        })
    }

    /// Write one file (relative path) into the staging directory, itself via a temporary name.
    pub fn write(&self, rel: &str, contents: &str) -> Result<(), AppError> {
        let path = self.staging.join(rel);
        if let Some(dir) = path.parent() {
            fs::create_dir_all(dir)?;
        }
        write_atomic(&path, contents.as_bytes())
    }

    /// A path inside the staging directory, for files streamed rather than written whole (the
    /// staging directory is itself the temporary name).
    pub fn staging_path(&self, rel: &str) -> PathBuf {
        self.staging.join(rel)
    }

    /// Move the finished directory into place.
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
            debug_assert!(self.force);
            fs::rename(&self.target, &old).map_err(|e| {
                AppError::Runtime(format!("{}: cannot move aside: {e}", self.target.display()))
            })?;
        }
        fs::rename(&self.staging, &self.target).map_err(|e| {
            AppError::Runtime(format!(
                "{}: cannot move into place: {e}",
                self.target.display()
            ))
        })?;
        self.committed = true;
        if replacing {
            let _ = fs::remove_dir_all(&old);
        }
        Ok(self.target.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

/// Write to `path.tmp-PID`, then rename over `path`.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), AppError> {
    let tmp = path.with_file_name(format!(
        ".{}.tmp-{}",
        path.file_name().unwrap_or_default().to_string_lossy(),
        std::process::id()
    ));
    fs::write(&tmp, contents)
        .map_err(|e| AppError::Runtime(format!("{}: cannot write: {e}", tmp.display())))?;
    fs::rename(&tmp, path).map_err(|e| {
        AppError::Runtime(format!("{}: cannot rename into place: {e}", path.display()))
    })
}
