//! Figures of a run's files: what `crashsweep plot` draws and `report.html` shows.
//!
//! `chart` is what a figure shows (panels of series, bars, cells, in data units); `cases`,
//! `sweep`, `sensitivity` and `calibration` build those from the files of each kind of output directory;
//! `render` draws a figure to PNG and SVG with plotters (pure Rust, the font compiled in);
//! `report` puts the tables, the manifest and the figures into one self-contained HTML page.

pub mod calibration;
pub mod cases;
pub mod chart;
pub mod heatmap;
pub mod labels;
pub mod legend;
pub mod render;
pub mod report;
pub mod sensitivity;
pub mod style;
pub mod sweep;
pub mod ticks;

/// Which image files `plot` writes; the report inlines the SVG in every case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ImageFormat {
    /// PNG images (for slides and documents).
    Png,
    /// SVG images (scalable, for the web and editing).
    Svg,
    /// Both.
    #[default]
    Both,
}

impl ImageFormat {
    pub fn png(self) -> bool {
        matches!(self, ImageFormat::Png | ImageFormat::Both)
    }
    pub fn svg(self) -> bool {
        matches!(self, ImageFormat::Svg | ImageFormat::Both)
    }
}

/// Which outputs get figures: the injury criteria and the headline metrics (`Key`), or every
/// output the files hold (`All`, `--all`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Outputs {
    #[default]
    Key,
    All,
}

/// The outputs drawn by default: the injury criteria first, then the vehicle's and the
/// occupant's headline peaks.
pub const KEY_OUTPUTS: [&str; 11] = [
    "hic15",
    "bric",
    "chest_clip3ms_g",
    "asi",
    "peak_head_acc_radps2",
    "peak_decel_g",
    "max_deformation_m",
    "max_pitch_deg",
    "max_pelvis_disp_m",
    "max_chest_angle_deg",
    "max_head_angle_deg",
];

/// The outputs to draw among `available`, in the order `available` gives them (`All`) or
/// KEY_OUTPUTS' order (`Key`); a file without any key output (an analytic test model) falls
/// back to its first three.
pub fn chosen(available: &[String], which: Outputs) -> Vec<&str> {
    if which == Outputs::All {
        return available.iter().map(String::as_str).collect();
    }
    let key: Vec<&str> = KEY_OUTPUTS
        .iter()
        .filter_map(|k| available.iter().find(|a| a == k).map(String::as_str))
        .collect();
    if key.is_empty() {
        available.iter().take(3).map(String::as_str).collect()
    } else {
        key
    }
}

/// A name usable as a file stem: letters, digits, `_` and `-` kept, anything else `_`.
pub fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_outputs_come_first_and_analytic_models_fall_back() {
        let have: Vec<String> = ["v0_kmh", "bric", "hic15"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(chosen(&have, Outputs::Key), vec!["hic15", "bric"]);
        assert_eq!(chosen(&have, Outputs::All), vec!["v0_kmh", "bric", "hic15"]);
        let analytic: Vec<String> = ["y"].iter().map(|s| s.to_string()).collect();
        assert_eq!(chosen(&analytic, Outputs::Key), vec!["y"]);
        assert_eq!(file_stem("restraints.belt/x"), "restraints_belt_x");
    }
}
