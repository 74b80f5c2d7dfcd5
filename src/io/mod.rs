//! Input and output: configs, CSV files, output directories, console reports.

pub mod config;
pub mod csv;
pub mod error;
pub mod output_dir;
pub mod paper_table;
pub mod results;
pub mod sweep_files;
pub mod sweep_job;
