//! Input and output: configs, CSV files, output directories, console reports.

pub mod csv;
pub mod output_dir;
pub mod paper_table;
pub mod progress;
pub mod results;
pub mod signals;
pub mod sweep_files;
pub mod sweep_job;
