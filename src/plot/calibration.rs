//! Figures of a calibration: the best objective against evaluations (how the search went), each
//! target's residual at the base and at the fit, the objective profiled along each parameter
//! (which the targets pin), and each curve target's measured curve beside the base's and the
//! fit's.

use super::chart::*;
use super::file_stem;
use super::style::palette;
use crate::error::AppError;
use crate::io::tables::Table;
use std::path::Path;

#[derive(Debug, Clone)]
pub struct CalibrationData {
    pub candidates: Table,
    pub fit: Table,
    pub profiles: Table,
    pub identifiability: Table,
    pub curves: Option<Table>,
}

impl CalibrationData {
    pub fn load(dir: &Path) -> Result<Self, AppError> {
        let curves = dir.join("curves.csv");
        Ok(Self {
            candidates: Table::read(&dir.join("candidates.csv"))?,
            fit: Table::read(&dir.join("fit.csv"))?,
            profiles: Table::read(&dir.join("profiles.csv"))?,
            identifiability: Table::read(&dir.join("identifiability.csv"))?,
            curves: if curves.exists() {
                Some(Table::read(&curves)?)
            } else {
                None
            },
        })
    }
}

fn line(k: usize, stroke: Stroke) -> LineStyle {
    LineStyle {
        color: palette(k),
        stroke,
        width: 2,
    }
}

/// The best objective so far against the search's evaluations (global stage and CMA-ES).
fn progress(t: &Table) -> Result<Figure, AppError> {
    let (stage, objective, status) = (
        t.require("stage")?,
        t.require("objective")?,
        t.require("status")?,
    );
    let mut best = f64::INFINITY;
    let mut points = Vec::new();
    let mut global_end = None;
    let mut evaluations = 0.0;
    for r in 0..t.rows.len() {
        let s = t.text(r, stage);
        if s != "global" && s != "cmaes" {
            continue;
        }
        evaluations += 1.0;
        if s == "global" {
            global_end = Some(evaluations);
        }
        if t.text(r, status) == "ok" {
            if let Some(v) = t.num(r, objective) {
                best = best.min(v);
            }
        }
        if best.is_finite() {
            points.push((evaluations, best.max(1e-300).log10()));
        }
    }
    let marks = global_end
        .map(|x| Mark::XBand {
            x0: 0.0,
            x1: x,
            label: "global stage".into(),
        })
        .into_iter()
        .collect();
    Ok(Figure::single(
        "calibration_progress",
        "Calibration: the best objective found",
        "The lowest objective (Σ weight · residual², residuals in tolerances) after each \
         evaluation, log₁₀: the shaded band is the global Sobol stage, the rest IPOP-CMA-ES \
         (candidates.csv).",
        Panel {
            title: "best objective".into(),
            x: Axis::new("evaluations (candidates)"),
            y: Axis::new("log₁₀ objective"),
            plot: Plot::Lines {
                series: vec![Series {
                    label: "best so far".into(),
                    style: line(0, Stroke::Solid),
                    points,
                }],
                marks,
            },
        },
    ))
}

/// Each target's residual at the base and at the fit.
fn residuals(t: &Table) -> Result<Figure, AppError> {
    let (name, base, fit) = (
        t.require("target")?,
        t.require("base_residual")?,
        t.require("calibrated_residual")?,
    );
    let categories: Vec<String> = (0..t.rows.len())
        .map(|r| t.text(r, name).to_string())
        .collect();
    let group = |label: &str, col: usize, k: usize| BarGroup {
        label: label.into(),
        color: palette(k),
        bars: (0..t.rows.len())
            .map(|r| {
                t.num(r, col).map(|v| Bar {
                    value: v,
                    interval: None,
                    muted: false,
                })
            })
            .collect(),
    };
    let width = (categories.len() as u32 * 40).clamp(900, 2400);
    Ok(Figure {
        name: "calibration_residuals".into(),
        title: "Calibration: every target's residual, base and fit".into(),
        caption: "Residuals in tolerances (fit.csv): signed for values, the shortfall for \
                  orderings, 1 for a wrong flag, (1 − rating)/tolerance for an ISO/TS 18571 \
                  curve. Within ±1: within the target's tolerance."
            .into(),
        panels: vec![Panel {
            title: "residual".into(),
            x: Axis::new("target"),
            y: Axis::new("residual (tolerances)"),
            plot: Plot::Bars {
                categories,
                groups: vec![group("base", base, 1), group("calibrated", fit, 2)],
            },
        }],
        columns: 1,
        panel_size: (width, 560),
    })
}

/// The objective along each parameter through the optimum.
fn profiles(t: &Table, id: &Table, best: f64) -> Result<Option<Figure>, AppError> {
    let (p, value, objective, status) = (
        t.require("parameter")?,
        t.require("value")?,
        t.require("objective")?,
        t.require("status")?,
    );
    let (ip, fitted, verdict) = (
        id.require("parameter")?,
        id.require("calibrated_value")?,
        id.require("verdict")?,
    );
    let names = t.distinct(p);
    if names.is_empty() {
        return Ok(None);
    }
    let panels: Vec<Panel> = names
        .iter()
        .enumerate()
        .map(|(k, n)| {
            let points = (0..t.rows.len())
                .filter(|&r| t.text(r, p) == n && t.text(r, status) == "ok")
                .filter_map(|r| Some((t.num(r, value)?, t.num(r, objective)?.max(1e-300).log10())))
                .collect();
            let row = (0..id.rows.len()).find(|&r| id.text(r, ip) == n);
            let marks = row
                .and_then(|r| Some((id.num(r, fitted)?, id.text(r, verdict).to_string())))
                .map(|(x, v)| Mark::Point {
                    x,
                    y: best.max(1e-300).log10(),
                    label: format!("fit ({v})"),
                    color: BLACK,
                })
                .into_iter()
                .collect();
            Panel {
                title: n.clone(),
                x: Axis::new(n.clone()),
                y: Axis::new("log₁₀ objective"),
                plot: Plot::Lines {
                    series: vec![Series {
                        label: "profile".into(),
                        style: line(k, Stroke::Solid),
                        points,
                    }],
                    marks,
                },
            }
        })
        .collect();
    Ok(Some(Figure {
        name: "calibration_profiles".into(),
        title: "Calibration: the objective along each parameter through the fit".into(),
        caption: "Each parameter swept over its range with the others at the fit \
                  (profiles.csv). A deep narrow valley: the targets pin it; flat: they leave it \
                  free; identifiability.csv adds the correlations of CMA-ES's final covariance \
                  (two parameters seen only as a ratio show up there near ±1)."
            .into(),
        columns: panels.len().min(3),
        panels,
        panel_size: (560, 380),
    }))
}

/// Each curve target: measured, base and calibrated.
fn curves(t: &Table) -> Result<Vec<Figure>, AppError> {
    let (name, ts, m, b, f) = (
        t.require("target")?,
        t.require("t_s")?,
        t.require("measured")?,
        t.require("base")?,
        t.require("calibrated")?,
    );
    let mut out = Vec::new();
    for target in t.distinct(name) {
        let rows: Vec<usize> = (0..t.rows.len())
            .filter(|&r| t.text(r, name) == target)
            .collect();
        let series = |label: &str, col: usize, k: usize, stroke| Series {
            label: label.into(),
            style: line(k, stroke),
            points: rows
                .iter()
                .filter_map(|&r| Some((t.num(r, ts)?, t.num(r, col)?)))
                .collect(),
        };
        out.push(Figure::single(
            &format!("calibration_curve_{}", file_stem(&target)),
            &format!("Calibration: curve target {target}"),
            "The measured curve (curves.csv, at 10 kHz over the target's window) beside the \
             model's at the base and at the fit: what ISO/TS 18571 (or L2) rated.",
            Panel {
                title: target.clone(),
                x: Axis::new("time from contact (s)"),
                y: Axis::new(target.clone()),
                plot: Plot::Lines {
                    series: vec![
                        series("measured", m, 7, Stroke::Solid),
                        series("base", b, 1, Stroke::Dashed),
                        series("calibrated", f, 2, Stroke::Solid),
                    ],
                    marks: vec![],
                },
            },
        ));
    }
    Ok(out)
}

/// Every figure of a calibration directory.
pub fn figures(data: &CalibrationData) -> Result<Vec<Figure>, AppError> {
    let mut out = vec![progress(&data.candidates)?, residuals(&data.fit)?];
    // The fit's objective: the sum of its targets' costs.
    let cost = data.fit.require("calibrated_cost")?;
    let best: f64 = (0..data.fit.rows.len())
        .filter_map(|r| data.fit.num(r, cost))
        .sum();
    out.extend(profiles(&data.profiles, &data.identifiability, best)?);
    if let Some(c) = &data.curves {
        out.extend(curves(c)?);
    }
    Ok(out)
}
