//! Figures of a sensitivity study: S1 and ST with their intervals per output, the S2 matrix as
//! a heat map, the indices' convergence with N (Sobol); the μ*–σ plane (Morris); the outputs
//! over one grid input as lines, or over two as heat maps (grid). One panel per analysis group
//! (`all`, or each case with `by_case`).

use super::chart::*;
use super::labels::column_label;
use super::render::short;
use super::style::{case_label, case_line, palette, MUTED};
use super::{chosen, file_stem, Outputs};
use crate::error::AppError;
use crate::io::tables::Table;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Clone)]
pub enum StudyData {
    Sobol {
        first_total: Table,
        second: Option<Table>,
        convergence: Option<Table>,
    },
    Morris(Table),
    Grid(Table),
}

impl StudyData {
    pub fn load(dir: &Path, method: &str) -> Result<Self, AppError> {
        let optional = |name: &str| -> Result<Option<Table>, AppError> {
            let p = dir.join(name);
            if p.exists() {
                Table::read(&p).map(Some)
            } else {
                Ok(None)
            }
        };
        match method {
            "sobol" => Ok(StudyData::Sobol {
                first_total: Table::read(&dir.join("sobol.csv"))?,
                second: optional("sobol2.csv")?,
                convergence: optional("convergence.csv")?,
            }),
            "morris" => Ok(StudyData::Morris(Table::read(&dir.join("morris.csv"))?)),
            "grid" => Ok(StudyData::Grid(Table::read(&dir.join("grid.csv"))?)),
            other => Err(AppError::Refused(format!(
                "{}: `method` is `{other}`: plot knows sobol, morris and grid",
                dir.join("manifest.json").display()
            ))),
        }
    }
}

/// Rows of (group, output) → their row indices.
fn by_group_output(t: &Table) -> Result<BTreeMap<(String, String), Vec<usize>>, AppError> {
    let (g, o) = (t.require("group")?, t.require("output")?);
    let mut out: BTreeMap<(String, String), Vec<usize>> = BTreeMap::new();
    for r in 0..t.rows.len() {
        out.entry((t.text(r, g).into(), t.text(r, o).into()))
            .or_default()
            .push(r);
    }
    Ok(out)
}

fn group_title(group: &str) -> String {
    match group.strip_prefix("case") {
        Some(id) => id
            .parse()
            .map(case_label)
            .unwrap_or_else(|_| format!("case {id}")),
        None => "all runs".into(),
    }
}

/// What the `flag` column's verdicts mean, in words: the figures' captions and the report's
/// fact both say it so.
pub const FLAG_MEANING: &str = "`rare_output`, the output varies in too few runs for this N \
     (a rare exceedance needs a larger N); `unreliable`, an interval too wide to read at this N \
     or an index outside what an index can be";

/// What a grey bar or point means, in a caption (empty where nothing is flagged).
fn flagged_caption(any_flagged: bool) -> String {
    if any_flagged {
        format!(" Grey: flagged in the file's `flag` column, not to be read as an effect: {FLAG_MEANING}.")
    } else {
        String::new()
    }
}

fn indices(t: &Table, which: Outputs) -> Result<Vec<Figure>, AppError> {
    let (p, s1, s1c) = (
        t.require("parameter")?,
        t.require("S1")?,
        t.require("S1_conf")?,
    );
    let (st, stc) = (t.require("ST")?, t.require("ST_conf")?);
    let rows = by_group_output(t)?;
    let groups = t.distinct(t.require("group")?);
    let outputs = t.distinct(t.require("output")?);
    // Files written before the flag column have none: nothing is greyed there.
    let flag = t.column("flag");
    let flagged = |r: usize| flag.is_some_and(|c| t.text(r, c) != "ok");
    let bar = |r: usize, v: usize, c: usize| {
        let value = t.num(r, v)?;
        let half = t.num(r, c).unwrap_or(0.0);
        Some(Bar {
            value,
            interval: Some((value - half, value + half)),
            muted: flagged(r),
        })
    };
    let mut out = Vec::new();
    for output in chosen(&outputs, which) {
        let panels = groups
            .iter()
            .filter_map(|g| rows.get(&(g.clone(), output.to_string())).map(|rs| (g, rs)))
            .map(|(g, rs)| Panel {
                title: group_title(g),
                x: Axis::new("input"),
                y: Axis::new("Sobol index"),
                plot: Plot::Bars {
                    categories: rs.iter().map(|&r| t.text(r, p).to_string()).collect(),
                    groups: vec![
                        BarGroup {
                            label: "S1 (first order)".into(),
                            color: palette(0),
                            bars: rs.iter().map(|&r| bar(r, s1, s1c)).collect(),
                        },
                        BarGroup {
                            label: "ST (total)".into(),
                            color: palette(3),
                            bars: rs.iter().map(|&r| bar(r, st, stc)).collect(),
                        },
                    ],
                },
            })
            .collect::<Vec<_>>();
        let any_flagged = groups
            .iter()
            .filter_map(|g| rows.get(&(g.clone(), output.to_string())))
            .flatten()
            .any(|&r| flagged(r));
        out.push(Figure {
            name: format!("sobol_{}", file_stem(output)),
            title: format!("Sobol indices of {output}"),
            caption: format!(
                "First-order (S1) and total (ST) Sobol indices of {output} per input, with the \
                 bootstrap confidence intervals of sobol.csv (S1_conf, ST_conf). ST − S1 is the \
                 share through interactions.{}",
                flagged_caption(any_flagged)
            ),
            columns: panels.len().min(2),
            panels,
            panel_size: (760, 460),
        });
    }
    Ok(out)
}

fn second_order(t: &Table, which: Outputs) -> Result<Vec<Figure>, AppError> {
    let (p1, p2, s2) = (
        t.require("parameter_1")?,
        t.require("parameter_2")?,
        t.require("S2")?,
    );
    let conf = t.column("S2_conf");
    let rows = by_group_output(t)?;
    let groups = t.distinct(t.require("group")?);
    let outputs = t.distinct(t.require("output")?);
    let mut out = Vec::new();
    for output in chosen(&outputs, which) {
        let mut panels = Vec::new();
        for g in &groups {
            let Some(rs) = rows.get(&(g.clone(), output.to_string())) else {
                continue;
            };
            let mut names: Vec<String> = Vec::new();
            for &r in rs {
                for c in [p1, p2] {
                    if !names.contains(&t.rows[r][c]) {
                        names.push(t.rows[r][c].clone());
                    }
                }
            }
            let at = |n: &str| names.iter().position(|x| x == n).unwrap_or(0);
            let mut values = vec![vec![None; names.len()]; names.len()];
            let mut muted = vec![vec![false; names.len()]; names.len()];
            for &r in rs {
                // Row i (y) the first input, column j (x) the second: the upper triangle.
                let (i, j) = (at(&t.rows[r][p1]), at(&t.rows[r][p2]));
                values[i][j] = t.num(r, s2);
                // Not significant: the interval reaches 0 (or there is none).
                let half = conf.and_then(|c| t.num(r, c));
                muted[i][j] = match (t.num(r, s2), half) {
                    (Some(v), Some(h)) => v.abs() <= h,
                    _ => conf.is_some(),
                };
            }
            panels.push(Panel {
                title: group_title(g),
                x: Axis::new("second input"),
                y: Axis::new("first input"),
                plot: Plot::Heatmap {
                    columns: names.clone(),
                    rows: names,
                    values,
                    diverging: None,
                    muted,
                },
            });
        }
        // One colour scale for every panel, centred on 0: ±0.05 of noise is pale in every case.
        let m = panels
            .iter()
            .filter_map(|p| match &p.plot {
                Plot::Heatmap { values, .. } => Some(values.iter().flatten().flatten()),
                _ => None,
            })
            .flatten()
            .filter(|v| v.is_finite())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for p in &mut panels {
            if let Plot::Heatmap { diverging, .. } = &mut p.plot {
                *diverging = Some(if m > 0.0 { m } else { 1.0 });
            }
        }
        out.push(Figure {
            name: format!("sobol2_{}", file_stem(output)),
            title: format!("Second-order Sobol indices of {output}"),
            caption: format!(
                "S2 of {output} for each pair of inputs (sobol2.csv), the value in each cell, \
                 on one colour scale centred on 0 for every panel (blue below, red above); a \
                 cell whose interval (S2_conf) includes 0 is not significant: pale, its value \
                 in parentheses. The lower half is the upper's mirror and left blank."
            ),
            columns: panels.len().min(2),
            panels,
            panel_size: (860, 540),
        });
    }
    Ok(out)
}

fn convergence(t: &Table, which: Outputs) -> Result<Vec<Figure>, AppError> {
    let (p, n) = (t.require("parameter")?, t.require("n")?);
    let (s1, st) = (t.require("S1")?, t.require("ST")?);
    let rows = by_group_output(t)?;
    let outputs = t.distinct(t.require("output")?);
    let groups = t.distinct(t.require("group")?);
    let mut out = Vec::new();
    for output in chosen(&outputs, which) {
        // The first group only: convergence is a property of the design's size.
        let Some(rs) = groups
            .first()
            .and_then(|g| rows.get(&(g.clone(), output.to_string())))
        else {
            continue;
        };
        let params = t.distinct_in(rs.iter().copied(), p);
        let points = |name: &str, col: usize| -> Vec<(f64, f64)> {
            rs.iter()
                .filter(|&&r| t.rows[r][p] == name)
                .filter_map(|&r| Some((t.num(r, n)?.log2(), t.num(r, col)?)))
                .collect()
        };
        // Scaled to the converged half (N from √N_max up): the first estimates, from one or
        // two rows, swing by several units and would flatten everything after them. They are
        // drawn dimmed and clipped to the range.
        let panel = |title: &str, col: usize| {
            let all: Vec<Vec<(f64, f64)>> = params.iter().map(|q| points(q, col)).collect();
            let k_max = all.iter().flatten().map(|p| p.0).fold(0.0, f64::max);
            let half = k_max / 2.0;
            let (lo, hi) = padded(all.iter().flatten().filter(|p| p.0 >= half).map(|p| p.1))
                .unwrap_or((0.0, 1.0));
            let mut series = Vec::new();
            for (k, (name, pts)) in params.iter().zip(&all).enumerate() {
                let colour = palette(k);
                series.push(Series {
                    label: String::new(),
                    style: LineStyle {
                        color: colour.lighter(),
                        stroke: Stroke::Solid,
                        width: 1,
                    },
                    points: pts
                        .iter()
                        .filter(|p| p.0 <= half)
                        .map(|&(x, y)| (x, y.clamp(lo, hi)))
                        .collect(),
                });
                series.push(Series {
                    label: name.clone(),
                    style: LineStyle {
                        color: colour,
                        stroke: Stroke::Solid,
                        width: 2,
                    },
                    points: pts.iter().copied().filter(|p| p.0 >= half).collect(),
                });
            }
            Panel {
                title: title.into(),
                x: Axis::new("log₂ N (base rows)").range(-0.2, k_max + 0.2),
                y: Axis::new("index").range(lo, hi),
                plot: Plot::Lines {
                    series,
                    marks: vec![],
                },
            }
        };
        out.push(Figure {
            name: format!("convergence_{}", file_stem(output)),
            title: format!("Convergence of the Sobol indices of {output}"),
            caption: format!(
                "S1 and ST of {output} ({}) estimated from the first N base rows \
                 (convergence.csv): flat curves at the right mean N is large enough. The y \
                 axis spans the converged half (N ≥ √N_max); the noisy start is dimmed and \
                 clipped to it.",
                group_title(&groups[0])
            ),
            panels: vec![panel("S1", s1), panel("ST", st)],
            columns: 2,
            panel_size: (700, 440),
        });
    }
    Ok(out)
}

fn morris(t: &Table, which: Outputs) -> Result<Vec<Figure>, AppError> {
    let (p, mu_star, sigma) = (
        t.require("parameter")?,
        t.require("mu_star")?,
        t.require("sigma")?,
    );
    let rows = by_group_output(t)?;
    let groups = t.distinct(t.require("group")?);
    let outputs = t.distinct(t.require("output")?);
    let flag = t.column("flag");
    let flag_of = |r: usize| flag.map(|c| t.text(r, c)).filter(|f| *f != "ok");
    let mut out = Vec::new();
    for output in chosen(&outputs, which) {
        let mut any_flagged = false;
        let panels: Vec<Panel> = groups
            .iter()
            .filter_map(|g| rows.get(&(g.clone(), output.to_string())).map(|rs| (g, rs)))
            .map(|(g, rs)| {
                // Both are non-negative: the plane from its origin, room for the names.
                let top = |c: usize| {
                    rs.iter()
                        .filter_map(|&r| t.num(r, c))
                        .fold(0.0, f64::max)
                        .max(f64::MIN_POSITIVE)
                        * 1.4
                };
                Panel {
                    title: group_title(g),
                    x: Axis::new(format!("μ* ({})", column_label(output, None)))
                        .range(0.0, top(mu_star)),
                    y: Axis::new("σ").range(0.0, top(sigma)),
                    plot: Plot::Points {
                        annotate: true,
                        series: rs
                            .iter()
                            .enumerate()
                            .map(|(k, &r)| Series {
                                label: match flag_of(r) {
                                    Some(f) => {
                                        any_flagged = true;
                                        format!("{} ({f})", t.text(r, p))
                                    }
                                    None => t.text(r, p).to_string(),
                                },
                                style: LineStyle {
                                    color: if flag_of(r).is_some() {
                                        MUTED
                                    } else {
                                        palette(k)
                                    },
                                    stroke: Stroke::Solid,
                                    width: 1,
                                },
                                points: t
                                    .num(r, mu_star)
                                    .zip(t.num(r, sigma))
                                    .into_iter()
                                    .collect(),
                            })
                            .collect(),
                    },
                }
            })
            .collect();
        out.push(Figure {
            name: format!("morris_{}", file_stem(output)),
            title: format!("Morris screening of {output}"),
            caption: format!(
                "Each input's mean absolute elementary effect μ* against their spread σ for \
                 {output} (morris.csv): far right matters, high σ means non-linear or \
                 interacting.{}",
                flagged_caption(any_flagged)
            ),
            columns: panels.len().min(3),
            panels,
            panel_size: (560, 420),
        });
    }
    Ok(out)
}

fn grid(t: &Table, which: Outputs) -> Result<Vec<Figure>, AppError> {
    let case = t.require("case")?;
    let status = t.column("status");
    let inputs: Vec<(usize, String)> = t
        .header
        .iter()
        .enumerate()
        .filter_map(|(i, h)| h.strip_prefix("input_").map(|n| (i, n.to_string())))
        .collect();
    let first_output = inputs.last().map(|(i, _)| i + 1).unwrap_or(case + 1);
    let outputs: Vec<String> = t.header[first_output..]
        .iter()
        .filter(|h| h.as_str() != "status")
        .cloned()
        .collect();
    let cases = t.distinct(case);
    let ok = |r: usize| status.is_none_or(|s| t.text(r, s) == "ok");
    let mut out = Vec::new();
    for output in chosen(&outputs, which) {
        let o = t.require(output)?;
        let label = column_label(output, None);
        let fig = match inputs.as_slice() {
            [(x, xname)] => Figure::single(
                &format!("grid_{}", file_stem(output)),
                &format!("{output} over {xname}"),
                &format!("{output} at each grid point of {xname}, one line per case (grid.csv)."),
                Panel {
                    title: String::new(),
                    x: Axis::new(column_label(xname, None)),
                    y: Axis::new(label),
                    plot: Plot::Lines {
                        series: cases
                            .iter()
                            .map(|c| {
                                let id: u32 = c.parse().unwrap_or(1);
                                Series {
                                    label: case_label(id),
                                    style: case_line(id),
                                    points: (0..t.rows.len())
                                        .filter(|&r| &t.rows[r][case] == c && ok(r))
                                        .filter_map(|r| Some((t.num(r, *x)?, t.num(r, o)?)))
                                        .collect(),
                                }
                            })
                            .collect(),
                        marks: vec![],
                    },
                },
            ),
            [(x, xname), (y, yname)] => {
                let xs = t.distinct(*x);
                let ys = t.distinct(*y);
                let panels: Vec<Panel> = cases
                    .iter()
                    .map(|c| {
                        let mut values = vec![vec![None; xs.len()]; ys.len()];
                        for r in (0..t.rows.len()).filter(|&r| &t.rows[r][case] == c && ok(r)) {
                            let i = ys.iter().position(|v| v == &t.rows[r][*y]).unwrap_or(0);
                            let j = xs.iter().position(|v| v == &t.rows[r][*x]).unwrap_or(0);
                            values[i][j] = t.num(r, o);
                        }
                        Panel {
                            title: case_label(c.parse().unwrap_or(1)),
                            x: Axis::new(column_label(xname, None)),
                            y: Axis::new(column_label(yname, None)),
                            plot: Plot::Heatmap {
                                columns: xs.iter().map(|v| short_label(v)).collect(),
                                rows: ys.iter().map(|v| short_label(v)).collect(),
                                values,
                                diverging: None,
                                muted: Vec::new(),
                            },
                        }
                    })
                    .collect();
                Figure {
                    name: format!("grid_{}", file_stem(output)),
                    title: format!("{output} over {xname} and {yname}"),
                    caption: format!(
                        "{label} at each grid point (grid.csv), one map per case; the value in \
                         each cell, blank where a run failed."
                    ),
                    columns: panels.len().min(2),
                    panels,
                    panel_size: (700, 500),
                }
            }
            // Three or more axes: a table's job, not a figure's.
            _ => continue,
        };
        out.push(fig);
    }
    Ok(out)
}

/// A grid value as a tick shows it.
fn short_label(v: &str) -> String {
    v.parse::<f64>()
        .map(short)
        .unwrap_or_else(|_| v.to_string())
}

pub fn figures(data: &StudyData, which: Outputs) -> Result<Vec<Figure>, AppError> {
    match data {
        StudyData::Sobol {
            first_total,
            second,
            convergence: conv,
        } => {
            let mut out = indices(first_total, which)?;
            if let Some(s2) = second {
                out.extend(second_order(s2, which)?);
            }
            if let Some(c) = conv {
                out.extend(convergence(c, which)?);
            }
            Ok(out)
        }
        StudyData::Morris(t) => morris(t, which),
        StudyData::Grid(t) => grid(t, which),
    }
}
