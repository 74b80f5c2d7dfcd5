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

/// Everything the CLI can fail with, and the exit code each maps to.
#[derive(Debug)]
pub enum AppError {
    Input(InputError),
    /// Output directory exists, or other refusals to act: exit 2.
    Refused(String),
    /// I/O or runtime failure: exit 1.
    Runtime(String),
}

impl AppError {
    pub fn exit_code(&self) -> i32 {
        match self {
            AppError::Input(_) | AppError::Refused(_) => 2,
            AppError::Runtime(_) => 1,
        }
    }
}

impl fmt::Display for AppError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AppError::Input(e) => write!(f, "{e}"),
            AppError::Refused(m) | AppError::Runtime(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for AppError {}

impl From<InputError> for AppError {
    fn from(e: InputError) -> Self {
        AppError::Input(e)
    }
}

impl From<std::io::Error> for AppError {
    fn from(e: std::io::Error) -> Self {
        AppError::Runtime(e.to_string())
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
