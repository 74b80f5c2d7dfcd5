//! File formats and terminal output: CSV files, the sweep files, output directories that are
//! locked and written whole, progress, signals, the paper table; reading the files back.

pub mod checkpoint;
pub mod csv;
pub mod curve;
pub mod output_dir;
pub mod paper_table;
pub mod progress;
pub mod results;
pub mod sensitivity_files;
pub mod signals;
pub mod sweep_files;
pub mod tables;
