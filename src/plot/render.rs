//! Drawing a `Figure` with plotters, once for both backends: SVG (text left as text, for the
//! browser's fonts) and PNG (text rasterised from the embedded DejaVu Sans, so no system font
//! or external tool is needed anywhere).

use super::chart::{
    padded, BarGroup, Figure, LineStyle, Mark, Panel, Plot, Rgb, Series, Stroke, TITLE_HEIGHT_PX,
};
use super::legend::{self, Entry, Swatch};
use super::style::{ANNOTATION, MUTED};
use super::ticks::{integer_ticks, ticks, whole_numbers};
use crate::error::AppError;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The family every text asks for; the embedded font is registered under it.
const FAMILY: &str = "sans-serif";
static FONT: &[u8] = include_bytes!("font/DejaVuSans.ttf");

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are the file compiled in: a failure is a broken build, not bad input.
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the embedded DejaVu Sans does not parse"));
    });
}

pub(super) type DrawResult<E> = Result<(), DrawingAreaErrorKind<E>>;

pub(super) fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

pub(super) fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font())
}

fn style_of(s: &LineStyle) -> ShapeStyle {
    ShapeStyle {
        color: rgb(s.color).to_rgba(),
        filled: false,
        stroke_width: s.width,
    }
}

/// The figure as an SVG document.
pub fn to_svg(fig: &Figure) -> Result<String, AppError> {
    register_font();
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, fig.size()).into_drawing_area();
        draw_figure(&root, fig).map_err(|e| drawing_error(fig, e))?;
    }
    Ok(text)
}

/// The figure as a PNG file's bytes (8-bit RGB).
pub fn to_png(fig: &Figure) -> Result<Vec<u8>, AppError> {
    register_font();
    let (w, h) = fig.size();
    let mut pixels = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
        draw_figure(&root, fig).map_err(|e| drawing_error(fig, e))?;
    }
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // Line art: the best compression costs little here and makes the files 5-10 times smaller.
    encoder.set_compression(png::Compression::Best);
    encoder.set_filter(png::FilterType::Paeth);
    let encode = |e: png::EncodingError| {
        AppError::Runtime(format!("figure {}: cannot encode the PNG: {e}", fig.name))
    };
    let mut writer = encoder.write_header().map_err(encode)?;
    writer.write_image_data(&pixels).map_err(encode)?;
    writer.finish().map_err(encode)?;
    Ok(out)
}

fn drawing_error<E: std::error::Error + Send + Sync>(
    fig: &Figure,
    e: DrawingAreaErrorKind<E>,
) -> AppError {
    AppError::Runtime(format!("figure {}: cannot draw: {e}", fig.name))
}

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
) -> DrawResult<DB::ErrorType> {
    root.fill(&WHITE)?;
    let (title, body) = root.split_vertically(TITLE_HEIGHT_PX);
    title.draw_text(&fig.title, &font(22).color(&BLACK), (12, 9))?;
    let cols = fig.columns.clamp(1, fig.panels.len().max(1));
    let rows = fig.panels.len().div_ceil(cols).max(1);
    let areas = body.split_evenly((rows, cols));
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        draw_panel(area, panel)?;
    }
    root.present()
}

/// The x and y ranges: the axis's own, else the data's padded.
fn ranges(panel: &Panel, xs: &[f64], ys: &[f64]) -> ((f64, f64), (f64, f64)) {
    let x = panel
        .x
        .range
        .or_else(|| padded(xs.iter().copied()))
        .unwrap_or((0.0, 1.0));
    let y = panel
        .y
        .range
        .or_else(|| padded(ys.iter().copied()))
        .unwrap_or((0.0, 1.0));
    (x, y)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> DrawResult<DB::ErrorType> {
    match &panel.plot {
        Plot::Lines { series, marks } => draw_lines(area, panel, series, marks, Draw::Lines),
        Plot::Points { series, annotate } => {
            let how = if *annotate {
                Draw::NamedPoints
            } else {
                Draw::Points
            };
            draw_lines(area, panel, series, &[], how)
        }
        Plot::Bars { categories, groups } => draw_bars(area, panel, categories, groups),
        Plot::Heatmap {
            columns,
            rows,
            values,
            diverging,
            muted,
        } => super::heatmap::draw_heatmap(area, panel, columns, rows, values, *diverging, muted),
    }
}

pub(super) type PanelChart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A panel's chart: its title above, room for the tick labels and the axes' names.
pub(super) fn panel_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    panel: &Panel,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    y_label_px: u32,
) -> Result<PanelChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    ChartBuilder::on(area)
        .caption(&panel.title, font(17))
        .margin(12)
        .x_label_area_size(46)
        .y_label_area_size(y_label_px)
        .build_cartesian_2d(x, y)
}

/// Whether the segment p–q meets the open box [x0, x1] × [y0, y1] (Liang–Barsky clipping):
/// where a label may go, and what the figure tests check it against.
pub fn segment_meets(p: (f64, f64), q: (f64, f64), [x0, y0, x1, y1]: [f64; 4]) -> bool {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (step, room) in [
        (-dx, p.0 - x0),
        (dx, x1 - p.0),
        (-dy, p.1 - y0),
        (dy, y1 - p.1),
    ] {
        if step == 0.0 {
            if room <= 0.0 {
                return false;
            }
        } else {
            let t = room / step;
            if step < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    t0 < t1
}

/// Where a line's label goes: of the places along x (every 2 % of the plot's width), just
/// above the line or just below it, the one whose box (about 7 by 16 px a character, and 8 px
/// either side) the fewest curve segments cross, so the label sits where no curve runs; above
/// and to the left where that leaves a choice. Returns (x, above).
fn label_place(
    series: &[Series],
    label: &str,
    (x0, x1): (f64, f64),
    (y, y_span): (f64, f64),
    (w_px, h_px): (u32, u32),
) -> (f64, bool) {
    let width = (label.chars().count() as f64 * 7.0 / w_px as f64).min(0.9) * (x1 - x0);
    let height = 16.0 / h_px as f64 * y_span;
    // A curve just beside the text still reads as crossing it: 8 px of room on either side.
    let pad = 8.0 / w_px as f64 * (x1 - x0);
    let crossings = |at: f64, above: bool| {
        let (lo, hi) = if above {
            (y, y + height)
        } else {
            (y - height, y)
        };
        series
            .iter()
            .flat_map(|s| s.points.windows(2))
            .filter(|w| segment_meets(w[0], w[1], [at - pad, lo, at + width + pad, hi]))
            .count()
    };
    let mut best = (x0 + 0.01 * (x1 - x0), true);
    let mut fewest = usize::MAX;
    for above in [true, false] {
        for k in 0..50 {
            let at = x0 + (0.01 + 0.02 * k as f64) * (x1 - x0);
            if at + width > x1 && k > 0 {
                break;
            }
            let n = crossings(at, above);
            if n < fewest {
                (best, fewest) = ((at, above), n);
            }
        }
    }
    best
}

/// The legend entries of a panel of series: one per labelled series, and the stated values'
/// cross once.
fn series_entries(series: &[Series], marks: &[Mark], how: Draw) -> Vec<Entry> {
    let mut out = Vec::new();
    if how != Draw::NamedPoints {
        for s in series.iter().filter(|s| !s.label.is_empty()) {
            let swatch = match how {
                Draw::Points => Swatch::Dot(s.style.color),
                _ => Swatch::Line(s.style),
            };
            out.push(Entry {
                label: s.label.clone(),
                swatch,
            });
        }
    }
    if let Some(Mark::Point { label, .. }) = marks.iter().find(|m| matches!(m, Mark::Point { .. }))
    {
        out.push(Entry {
            label: label.clone(),
            swatch: Swatch::Cross,
        });
    }
    out
}

/// How a panel of series is drawn.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Draw {
    Lines,
    /// Small dots, a legend entry per series.
    Points,
    /// Large dots, each series' name beside its points, no legend.
    NamedPoints,
}

fn draw_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    series: &[Series],
    marks: &[Mark],
    how: Draw,
) -> DrawResult<DB::ErrorType> {
    let mut xs: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .collect();
    let mut ys: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .collect();
    for m in marks {
        match m {
            Mark::HLine { y, .. } => ys.push(*y),
            Mark::XBand { x0, x1, .. } => xs.extend([*x0, *x1]),
            Mark::Point { x, y, .. } => {
                xs.push(*x);
                ys.push(*y)
            }
        }
    }
    let ((x0, x1), (y0, y1)) = ranges(panel, &xs, &ys);
    let entries = series_entries(series, marks, how);
    let (plot_area, strip) = legend::split(area, &entries);
    // The plot's own pixels (less the tick labels' room and the margins), for placing labels.
    let plot_px = {
        let (w, h) = plot_area.dim_in_pixel();
        (
            w.saturating_sub(78 + 24).max(1),
            h.saturating_sub(46 + 60).max(1),
        )
    };
    let mut chart = panel_chart(&plot_area, panel, x0..x1, y0..y1, 78)?;
    let (plain_x, plain_y) = (ticks(x0, x1), ticks(y0, y1));
    let (whole_x, whole_y) = (integer_ticks(x0, x1), integer_ticks(y0, y1));
    let (int_x, int_y) = (whole_numbers(&xs), whole_numbers(&ys));
    let mut mesh = chart.configure_mesh();
    if int_x {
        mesh.x_labels(whole_x.0).x_label_formatter(&whole_x.1);
    } else {
        mesh.x_label_formatter(&plain_x);
    }
    if int_y {
        mesh.y_labels(whole_y.0).y_label_formatter(&whole_y.1);
    } else {
        mesh.y_label_formatter(&plain_y);
    }
    mesh.x_desc(panel.x.label.as_str())
        .y_desc(panel.y.label.as_str())
        .label_style(font(13))
        .axis_desc_style(font(15))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()?;
    // Mark labels sit just above their point or line.
    let above_style = font(12)
        .color(&GREY_TEXT)
        .pos(Pos::new(HPos::Left, VPos::Bottom));
    let text = |s: &str, at: (f64, f64)| Text::new(s.to_string(), at, above_style.clone());
    for m in marks {
        if let Mark::XBand {
            x0: a,
            x1: b,
            label,
        } = m
        {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(*a, y0), (*b, y1)],
                RGBColor(120, 120, 200).mix(0.15).filled(),
            )))?;
            chart.draw_series(std::iter::once(text(label, (*a, y1 - 0.02 * (y1 - y0)))))?;
        }
    }
    for s in series {
        let style = style_of(&s.style);
        let pts = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        if how == Draw::Points {
            let fill = rgb(s.style.color).mix(0.75).filled();
            chart.draw_series(pts.map(|p| Circle::new(p, 2, fill)))?;
            continue;
        }
        if how == Draw::NamedPoints {
            let fill = rgb(s.style.color).filled();
            let pts: Vec<(f64, f64)> = pts.collect();
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 5, fill)))?;
            let named = font(12)
                .color(&GREY_TEXT)
                .pos(Pos::new(HPos::Left, VPos::Bottom));
            chart.draw_series(
                pts.iter()
                    .map(|&(x, y)| Text::new(format!(" {}", s.label), (x, y), named.clone())),
            )?;
            continue;
        }
        match s.style.stroke {
            Stroke::Solid => chart.draw_series(LineSeries::new(pts, style))?,
            Stroke::Dashed => {
                let pts: Vec<(f64, f64)> = pts.collect();
                chart.draw_series(DashedLineSeries::new(pts, 9, 5, style))?
            }
        };
    }
    for m in marks {
        match m {
            Mark::HLine { y, label, color } => {
                let style = rgb(*color).stroke_width(1);
                chart.draw_series(DashedLineSeries::new(vec![(x0, *y), (x1, *y)], 4, 4, style))?;
                let (at, above) = label_place(series, label, (x0, x1), (*y, y1 - y0), plot_px);
                let side = if above { VPos::Bottom } else { VPos::Top };
                let style = above_style.clone().pos(Pos::new(HPos::Left, side));
                let t = Text::new(label.to_string(), (at, *y), style);
                chart.draw_series(std::iter::once(t))?;
            }
            Mark::Point { x, y, color, .. } => {
                let style = rgb(*color).stroke_width(2);
                chart.draw_series(std::iter::once(Cross::new((*x, *y), 7, style)))?;
            }
            Mark::XBand { .. } => {}
        }
    }
    if let Some(strip) = strip {
        legend::draw(&strip, &entries, &font(12))?;
    }
    Ok(())
}

const GREY_TEXT: RGBColor = RGBColor(ANNOTATION.0, ANNOTATION.1, ANNOTATION.2);

/// Category `i` sits at x = i; asking for as many labels as categories makes plotters put
/// its ticks on the whole numbers (a step of 1 is the finest that fits), named here.
pub(super) fn category_label(names: &[String], v: f64) -> String {
    let i = v.round();
    if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
        names[i as usize].clone()
    } else {
        String::new()
    }
}

fn draw_bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    categories: &[String],
    groups: &[BarGroup],
) -> DrawResult<DB::ErrorType> {
    let n = categories.len().max(1);
    let mut ys = vec![0.0];
    for b in groups.iter().flat_map(|g| g.bars.iter().flatten()) {
        ys.push(b.value);
        if let Some((lo, hi)) = b.interval {
            ys.extend([lo, hi]);
        }
    }
    let (y0, y1) = panel.y.range.or_else(|| padded(ys)).unwrap_or((0.0, 1.0));
    // A log axis draws log10 of the values from its range's low end (the floor: a bar of 0 is
    // a bar of no height there, its interval's upper end still drawn).
    let log = panel.y.log && y0 > 0.0;
    let t = move |v: f64| if log { v.max(y0).log10() } else { v };
    let (y0, y1) = (t(y0), t(y1));
    let x = -0.5..n as f64 - 0.5;
    let entries: Vec<Entry> = if groups.len() > 1 || groups.iter().any(|g| !g.label.is_empty()) {
        groups
            .iter()
            .map(|g| Entry {
                label: g.label.clone(),
                swatch: Swatch::Block(g.color),
            })
            .collect()
    } else {
        Vec::new()
    };
    let (plot_area, strip) = legend::split(area, &entries);
    let mut chart = panel_chart(&plot_area, panel, x, y0..y1, 78)?;
    let names = categories.to_vec();
    let label = move |v: &f64| category_label(&names, *v);
    let decade = |v: &f64| {
        let k = v.round() as i32;
        match k {
            _ if (v - v.round()).abs() > 1e-9 => String::new(),
            0.. => format!("{}", 10f64.powi(k)),
            -4..=-1 => format!("{:.*}", (-k) as usize, 10f64.powi(k)),
            _ => format!("1e{k}"),
        }
    };
    let linear = ticks(y0, y1);
    let y_ticks: &dyn Fn(&f64) -> String = if log { &decade } else { &linear };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc(panel.x.label.as_str())
        .y_desc(panel.y.label.as_str())
        .x_labels(n)
        .x_label_formatter(&label)
        .y_labels(if log {
            (y1 - y0).round() as usize + 1
        } else {
            10
        })
        .y_label_formatter(y_ticks)
        .label_style(font(13))
        .axis_desc_style(font(15))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()?;
    let width = 0.8 / groups.len().max(1) as f64;
    for (g, group) in groups.iter().enumerate() {
        let color = rgb(group.color);
        let left = |i: usize| i as f64 - 0.4 + g as f64 * width;
        let bars = group
            .bars
            .iter()
            .enumerate()
            .filter_map(|(i, b)| b.as_ref().map(|b| (i, b)));
        chart.draw_series(bars.clone().map(|(i, b)| {
            let fill = if b.muted {
                rgb(MUTED).filled()
            } else {
                color.mix(0.8).filled()
            };
            Rectangle::new(
                [
                    (left(i), y0.max(t(0.0))),
                    (left(i) + 0.9 * width, t(b.value)),
                ],
                fill,
            )
        }))?;
        chart.draw_series(bars.filter_map(|(i, b)| {
            let (lo, hi) = b.interval?;
            let mid = left(i) + 0.45 * width;
            Some(ErrorBar::new_vertical(
                mid,
                t(lo),
                t(b.value),
                t(hi),
                BLACK.stroke_width(1),
                6,
            ))
        }))?;
    }
    if !log {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(-0.5, 0.0), (n as f64 - 0.5, 0.0)],
            BLACK.stroke_width(1),
        )))?;
    }
    if let Some(strip) = strip {
        legend::draw(&strip, &entries, &font(12))?;
    }
    Ok(())
}

/// A value in three significant digits, as a cell shows it.
pub fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.2e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_values_keep_three_significant_digits() {
        assert_eq!(short(0.0), "0");
        assert_eq!(short(0.123456), "0.123");
        assert_eq!(short(12.3456), "12.3");
        assert_eq!(short(-1234.4), "-1234");
        assert_eq!(short(1.5e-5), "1.50e-5");
    }
}
