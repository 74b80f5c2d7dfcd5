//! Errors a user can act on: they name the file, the key and what is wrong.

use std::fmt;

/// Bad input (config, command line): exit code 2, nothing written.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file (or `--set`, `--case`, ... for command-line input).
    pub source: String,
    /// Dotted key, e.g. `vehicle.mass_kg`; empty when the whole file is at fault.
    pub key: String,
    pub message: String,
}

impl InputError {
    pub fn new(
        source: impl Into<String>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        // A user's value can be huge (a 200 kB string in a config): never echo it whole.
        Self {
            source: excerpt(&source.into(), 300),
            key: excerpt(&key.into(), 200),
            message: excerpt(&message.into(), 600),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}: {}", self.source, self.message)
        } else {
            write!(f, "{}: key `{}`: {}", self.source, self.key, self.message)
        }
    }
}

impl std::error::Error for InputError {}

/// Everything the CLI can fail with, and the exit code each maps to: bad input and refusals
/// exit 2 (nothing was written), failures while running exit 1.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    #[error(transparent)]
    Input(#[from] InputError),
    /// An output directory that exists or is held by another run, a damaged shard, an option
    /// the backend cannot honour: exit 2.
    #[error("{0}")]
    Refused(String),
    /// Reading or writing a file failed.
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    /// The backend failed (the GPU's `GpuError`, kept whole as the source).
    #[error(transparent)]
    Backend(Box<dyn std::error::Error + Send + Sync>),
    /// Any other failure while running.
    #[error("{0}")]
    Runtime(String),
}

impl AppError {
    pub fn exit_code(&self) -> i32 {
        match self {
            AppError::Input(_) | AppError::Refused(_) => 2,
            AppError::Io { .. } | AppError::Backend(_) | AppError::Runtime(_) => 1,
        }
    }

    /// An I/O failure on `path` while doing `doing` ("cannot write", "cannot rename into place").
    pub fn io(path: &std::path::Path, doing: &str, source: std::io::Error) -> Self {
        AppError::Io {
            what: format!("{}: {doing}", path.display()),
            source,
        }
    }
}

impl From<std::io::Error> for AppError {
    fn from(source: std::io::Error) -> Self {
        AppError::Io {
            what: "I/O".into(),
            source,
        }
    }
}

/// A long user-given text cut for an error message: its start, its end and its length.
pub fn excerpt(s: &str, max_chars: usize) -> String {
    let n = s.chars().count();
    if n <= max_chars {
        return s.to_string();
    }
    let head: String = s.chars().take(max_chars / 2).collect();
    let tail: String = s.chars().skip(n - max_chars / 4).collect();
    format!("{head}…{tail} ({n} characters)")
}

/// A file's text, or why it cannot be read: the OS's reason, or for bytes that are not UTF-8
/// the line and byte of the first one (std's own message names neither).
pub fn read_text(path: &std::path::Path) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        format!(
            "not UTF-8 text: byte {} (line {line}) is 0x{:02x}; save the file as UTF-8",
            at + 1,
            bytes[at]
        )
    })
}
