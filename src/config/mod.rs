//! Model configs (TOML): the schema, reading with `--set` overrides, validation against the
//! declared valid ranges, and resolution into the flat `Params` the integrators consume.
//! One job a file: `schema`, `load`, `ranges`, `checks`, `resolve`.

pub mod checks;
pub mod load;
pub mod ranges;
pub mod resolve;
pub mod schema;

pub use checks::{validate, validate_scenario};
pub use load::{apply_set, load_config, parse_config, toml_error, toml_error_in};
pub use schema::*;

/// The paper's model config as shipped (configs/paper.toml), built into the library: what the
/// Python package's `Model(config=None)` and `devices --calibrate` run.
pub const PAPER_TOML: &str = include_str!("../../configs/paper.toml");

/// A config as read, with the name it is reported under.
#[derive(Debug, Clone)]
pub struct LoadedConfig {
    pub source: String,
    pub config: Config,
}
