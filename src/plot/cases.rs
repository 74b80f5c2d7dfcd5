//! Figures of `paper` and `run`: the paper's Figures 7–15 with every case of the directory
//! overlaid, plus the rail forces and the bumper stroke; the paper's stated figures (MODEL.md
//! section 9) marked where it states them.

use super::chart::*;
use super::labels::with_unit;
use super::style::{case_colour, case_line, CASE_STYLE_NOTE};
use crate::error::AppError;
use crate::io::paper_table::{PAPER_BUMPER_BOTTOM_S, PAPER_CASES, PAPER_PEAK_PITCH_ACC_DEGPS2};
use crate::io::tables::Table;
use std::path::Path;

/// One case of the directory: its summary row and its history.
#[derive(Debug, Clone)]
pub struct CaseData {
    pub id: u32,
    pub name: String,
    pub summary_row: usize,
    pub history: Table,
}

#[derive(Debug, Clone)]
pub struct CasesData {
    pub summary: Table,
    pub cases: Vec<CaseData>,
}

impl CasesData {
    pub fn load(dir: &Path) -> Result<Self, AppError> {
        let summary = Table::read(&dir.join("summary.csv"))?;
        let (ci, ni) = (summary.require("case")?, summary.require("name")?);
        let mut cases = Vec::new();
        for row in 0..summary.rows.len() {
            let id: u32 = summary.text(row, ci).parse().map_err(|_| {
                AppError::Refused(format!(
                    "{}: row {}: `case` is not a case id: `{}`",
                    summary.path.display(),
                    row + 2,
                    summary.text(row, ci)
                ))
            })?;
            let history = Table::read(&dir.join(format!("histories/case{id}.csv")))?;
            history.require("t_s")?;
            cases.push(CaseData {
                id,
                name: summary.text(row, ni).to_string(),
                summary_row: row,
                history,
            });
        }
        Ok(Self { summary, cases })
    }

    /// A summary value of one case.
    fn summary_value(&self, case: &CaseData, name: &str) -> Option<f64> {
        let col = self.summary.column(name)?;
        self.summary.num(case.summary_row, col)
    }
}

/// One figure of a history channel over time.
struct Channel {
    name: &'static str,
    title: &'static str,
    column: &'static str,
    quantity: &'static str,
    unit: &'static str,
    /// Seconds after contact shown.
    window_s: (f64, f64),
    /// Factor from the file's unit to the axis's (N to kN).
    scale: f64,
}

const fn channel(
    name: &'static str,
    title: &'static str,
    column: &'static str,
    quantity: &'static str,
    unit: &'static str,
    window_s: (f64, f64),
) -> Channel {
    Channel {
        name,
        title,
        column,
        quantity,
        unit,
        window_s,
        scale: 1.0,
    }
}

/// The crash pulse; the pitch and its acceleration run on after it.
const CRASH_S: (f64, f64) = (0.0, 0.15);
const OCCUPANT_S: (f64, f64) = (0.0, 0.3);
const PITCH_S: (f64, f64) = (-0.5, 1.5);

const CHANNELS: [Channel; 12] = [
    channel(
        "fig07_deformation",
        "Fig. 7: front-end deformation",
        "x_m",
        "front-end deformation",
        "m",
        CRASH_S,
    ),
    channel(
        "fig08_deceleration",
        "Fig. 8: vehicle body deceleration",
        "decel_g",
        "deceleration",
        "g",
        CRASH_S,
    ),
    channel(
        "fig09_pitch_angle",
        "Fig. 9: vehicle body pitch angle",
        "pitch_deg",
        "pitch angle",
        "deg",
        PITCH_S,
    ),
    channel(
        "fig10_pitch_acceleration",
        "Fig. 10: vehicle body pitch acceleration",
        "pitch_acc_degps2",
        "pitch acceleration",
        "deg/s^2",
        (0.0, 1.0),
    ),
    channel(
        "fig11_pelvis_displacement",
        "Fig. 11: pelvis displacement",
        "pelvis_disp_m",
        "pelvis displacement",
        "m",
        OCCUPANT_S,
    ),
    channel(
        "fig12_pelvis_deceleration",
        "Fig. 12: pelvis deceleration",
        "pelvis_decel_g",
        "pelvis deceleration",
        "g",
        OCCUPANT_S,
    ),
    channel(
        "fig13a_chest_angle",
        "Fig. 13a: chest rotation about y",
        "chest_angle_deg",
        "chest angle",
        "deg",
        OCCUPANT_S,
    ),
    channel(
        "fig13b_chest_angular_acceleration",
        "Fig. 13b: chest rotational acceleration",
        "chest_acc_degps2",
        "chest angular acceleration",
        "deg/s^2",
        OCCUPANT_S,
    ),
    channel(
        "fig14_head_angle",
        "Fig. 14: head rotation about y (relative to the chest)",
        "head_angle_deg",
        "head angle",
        "deg",
        OCCUPANT_S,
    ),
    channel(
        "fig15_head_angular_acceleration",
        "Fig. 15: head rotational acceleration (relative)",
        "head_acc_degps2",
        "head angular acceleration",
        "deg/s^2",
        OCCUPANT_S,
    ),
    channel(
        "bumper_stroke",
        "Extendable bumper stroke",
        "bumper_stroke_m",
        "bumper stroke",
        "m",
        CRASH_S,
    ),
    Channel {
        scale: 1e-3,
        ..channel(
            "rail_upper_force",
            "Upper rail force",
            "rail_upper_force_n",
            "upper rail force",
            "kN",
            CRASH_S,
        )
    },
];

/// The lower rail's force, drawn beside the upper one's.
const RAIL_LOWER: Channel = Channel {
    scale: 1e-3,
    ..channel(
        "rail_lower_force",
        "Lower rail force",
        "rail_lower_force_n",
        "lower rail force",
        "kN",
        CRASH_S,
    )
};

/// A case's curve of one history column inside a time window.
pub fn case_series(
    case: &CaseData,
    column: &str,
    window_s: (f64, f64),
    scale: f64,
) -> Result<Series, AppError> {
    let t = case.history.require("t_s")?;
    let c = case.history.require(column)?;
    let points = (0..case.history.rows.len())
        .filter_map(|r| Some((case.history.num(r, t)?, case.history.num(r, c)? * scale)))
        .filter(|(t, _)| *t >= window_s.0 && *t <= window_s.1)
        .collect();
    Ok(Series {
        label: format!("{} {}", case.id, case.name),
        style: case_line(case.id),
        points,
    })
}

fn panel_of(data: &CasesData, ch: &Channel, title: &str) -> Result<Panel, AppError> {
    let series = data
        .cases
        .iter()
        .map(|c| case_series(c, ch.column, ch.window_s, ch.scale))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Panel {
        title: title.into(),
        x: Axis::new("time after contact (s)").range(ch.window_s.0, ch.window_s.1),
        y: Axis::new(with_unit(ch.quantity, Some(ch.unit))),
        plot: Plot::Lines {
            series,
            marks: marks(data, ch.column),
        },
    })
}

/// The paper's figures where it states them for this channel, for the paper's case ids.
fn marks(data: &CasesData, column: &str) -> Vec<Mark> {
    let paper = |id: u32| PAPER_CASES.get((id as usize).wrapping_sub(1));
    let ids: Vec<u32> = data
        .cases
        .iter()
        .map(|c| c.id)
        .filter(|id| paper(*id).is_some())
        .collect();
    let mut marks = Vec::new();
    match column {
        "x_m" if ids.iter().any(|id| *id >= 4) => marks.push(Mark::XBand {
            x0: PAPER_BUMPER_BOTTOM_S.0,
            x1: PAPER_BUMPER_BOTTOM_S.1,
            label: "paper: bumper bottoms (EB)".into(),
        }),
        "decel_g" => {
            let mut seen = Vec::new();
            for id in &ids {
                let g = paper(*id).map(|p| p.peak_decel_g).unwrap_or_default();
                if !seen.contains(&g) {
                    seen.push(g);
                    let which = if *id <= 3 {
                        "cases 1–3"
                    } else {
                        "cases 4–6"
                    };
                    marks.push(Mark::HLine {
                        y: g,
                        label: format!("paper: peak ≈ {g} g ({which})"),
                        color: GREY,
                    });
                }
            }
        }
        "pitch_deg" => {
            for c in data.cases.iter().filter(|c| paper(c.id).is_some()) {
                // The paper gives the value, not the time: marked at this run's time of it.
                if let Some(t) = data.summary_value(c, "t_max_pitch_s") {
                    marks.push(Mark::Point {
                        x: t,
                        y: paper(c.id).map(|p| p.max_pitch_deg).unwrap_or_default(),
                        label: "paper: max pitch (at this run's time of it)".into(),
                        color: case_colour(c.id),
                    });
                }
            }
        }
        "pitch_acc_degps2" if !ids.is_empty() => {
            for (which, v) in PAPER_PEAK_PITCH_ACC_DEGPS2 {
                marks.push(Mark::HLine {
                    y: v,
                    label: format!("paper: peak ≈ {v} °/s² ({which})"),
                    color: GREY,
                });
            }
        }
        _ => {}
    }
    marks
}

/// Every figure of a cases directory, in the paper's order.
pub fn figures(data: &CasesData) -> Result<Vec<Figure>, AppError> {
    let mut out = Vec::new();
    let marked = "Marked: the paper's stated figures (MODEL.md section 9).";
    for ch in &CHANNELS {
        let mut fig = Figure::single(
            ch.name,
            ch.title,
            &format!("{} {CASE_STYLE_NOTE} {marked}", ch.title),
            panel_of(data, ch, "")?,
        );
        if ch.column == "rail_upper_force_n" {
            fig.name = "rail_forces".into();
            fig.title = "Rail forces (upper and lower members)".into();
            fig.caption =
                format!("Front-end rail forces, upper and lower members. {CASE_STYLE_NOTE}");
            fig.panels = vec![
                panel_of(data, ch, "upper")?,
                panel_of(data, &RAIL_LOWER, "lower")?,
            ];
            fig.columns = 2;
            fig.panel_size = (700, 480);
        }
        out.push(fig);
    }
    Ok(out)
}
