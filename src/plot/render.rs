//! Drawing a `Figure` with plotters, once for both backends: SVG (text left as text, for the
//! browser's fonts) and PNG (text rasterised from the embedded DejaVu Sans, so no system font
//! or external tool is needed anywhere).

use super::chart::{
    padded, BarGroup, Figure, LineStyle, Mark, Panel, Plot, Rgb, Series, Stroke, TITLE_HEIGHT_PX,
};
use super::style::MUTED;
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

type DrawResult<E> = Result<(), DrawingAreaErrorKind<E>>;

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn font(size: u32) -> TextStyle<'static> {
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
        } => draw_heatmap(area, panel, columns, rows, values),
    }
}

type PanelChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A panel's chart: its title above, room for the tick labels and the axes' names.
fn panel_chart<'a, DB: DrawingBackend>(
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

/// The legend, in the panel's upper right corner, over a veil of white.
fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut PanelChart<'a, DB>,
) -> DrawResult<DB::ErrorType> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(font(12))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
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
    let mut chart = panel_chart(area, panel, x0..x1, y0..y1, 78)?;
    chart
        .configure_mesh()
        .x_desc(panel.x.label.as_str())
        .y_desc(panel.y.label.as_str())
        .label_style(font(13))
        .axis_desc_style(font(15))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()?;
    // Mark labels sit just above their point or line.
    let above = font(12)
        .color(&GREY_TEXT)
        .pos(Pos::new(HPos::Left, VPos::Bottom));
    let text = |s: &str, at: (f64, f64)| Text::new(s.to_string(), at, above.clone());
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
            chart
                .draw_series(pts.map(|p| Circle::new(p, 2, fill)))?
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, fill));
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
        let drawn = match s.style.stroke {
            Stroke::Solid => chart.draw_series(LineSeries::new(pts, style))?,
            Stroke::Dashed => {
                let pts: Vec<(f64, f64)> = pts.collect();
                chart.draw_series(DashedLineSeries::new(pts, 9, 5, style))?
            }
        };
        if !s.label.is_empty() {
            let dashed = s.style.stroke == Stroke::Dashed;
            drawn.label(s.label.as_str()).legend(move |(x, y)| {
                let gap = if dashed { 8 } else { 12 };
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (gap, 0)], style)
                    + PathElement::new(vec![(12, 0), (24, 0)], style)
            });
        }
    }
    let mut stated_labelled = false;
    for m in marks {
        match m {
            Mark::HLine { y, label, color } => {
                let style = rgb(*color).stroke_width(1);
                chart.draw_series(DashedLineSeries::new(vec![(x0, *y), (x1, *y)], 4, 4, style))?;
                chart.draw_series(std::iter::once(text(label, (x0 + 0.01 * (x1 - x0), *y))))?;
            }
            Mark::Point { x, y, label, color } => {
                let style = rgb(*color).stroke_width(2);
                let drawn = chart.draw_series(std::iter::once(Cross::new((*x, *y), 7, style)))?;
                if !stated_labelled {
                    stated_labelled = true;
                    drawn
                        .label(label.as_str())
                        .legend(|(x, y)| Cross::new((x + 10, y), 5, BLACK.stroke_width(2)));
                }
            }
            Mark::XBand { .. } => {}
        }
    }
    let legend = how != Draw::NamedPoints && series.iter().any(|s| !s.label.is_empty());
    if legend || stated_labelled {
        draw_legend(&mut chart)?;
    }
    Ok(())
}

const GREY_TEXT: RGBColor = RGBColor(70, 70, 70);

/// Category `i` sits at x = i; asking for as many labels as categories makes plotters put
/// its ticks on the whole numbers (a step of 1 is the finest that fits), named here.
fn category_label(names: &[String], v: f64) -> String {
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
    // A third more above the tallest bar: the legend's room.
    let (y0, y1) = panel
        .y
        .range
        .or_else(|| padded(ys).map(|(lo, hi)| (lo, hi + 0.3 * (hi - lo))))
        .unwrap_or((0.0, 1.0));
    let x = -0.5..n as f64 - 0.5;
    let mut chart = panel_chart(area, panel, x, y0..y1, 78)?;
    let names = categories.to_vec();
    let label = move |v: &f64| category_label(&names, *v);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc(panel.x.label.as_str())
        .y_desc(panel.y.label.as_str())
        .x_labels(n)
        .x_label_formatter(&label)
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
        chart
            .draw_series(bars.clone().map(|(i, b)| {
                let fill = if b.muted {
                    rgb(MUTED).filled()
                } else {
                    color.mix(0.8).filled()
                };
                Rectangle::new([(left(i), 0.0), (left(i) + 0.9 * width, b.value)], fill)
            }))?
            .label(group.label.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled()));
        chart.draw_series(bars.filter_map(|(i, b)| {
            let (lo, hi) = b.interval?;
            let mid = left(i) + 0.45 * width;
            Some(ErrorBar::new_vertical(
                mid,
                lo,
                b.value,
                hi,
                BLACK.stroke_width(1),
                6,
            ))
        }))?;
    }
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(-0.5, 0.0), (n as f64 - 0.5, 0.0)],
        BLACK.stroke_width(1),
    )))?;
    if groups.len() > 1 || groups.iter().any(|g| !g.label.is_empty()) {
        draw_legend(&mut chart)?;
    }
    Ok(())
}

/// A perceptual sequential map (viridis' ends and middle), t in [0, 1].
pub fn sequential(t: f64) -> Rgb {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (STOPS.len() - 1) as f64;
    let i = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - i as f64;
    let mix = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    Rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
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

/// The colour scale's strip beside a heat map.
const COLOUR_BAR_PX: u32 = 110;

/// A vertical bar of the colour map from `lo` (bottom) to `hi`, with value ticks.
fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
) -> DrawResult<DB::ErrorType> {
    let (y0, y1) = if hi > lo {
        (lo, hi)
    } else {
        padded([lo]).unwrap_or((lo - 1.0, lo + 1.0))
    };
    let mut bar = ChartBuilder::on(area)
        .margin_top(46)
        .margin_bottom(58)
        .margin_right(14)
        .y_label_area_size(66)
        .build_cartesian_2d(0.0..1.0, y0..y1)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(5)
        .y_label_formatter(&|v: &f64| short(*v))
        .set_all_tick_mark_size(3)
        .label_style(font(11))
        .draw()?;
    const STEPS: usize = 64;
    let dy = (y1 - y0) / STEPS as f64;
    bar.draw_series((0..STEPS).map(|i| {
        let a = y0 + i as f64 * dy;
        let t = if hi > lo {
            (a + 0.5 * dy - lo) / (hi - lo)
        } else {
            0.5
        };
        Rectangle::new([(0.0, a), (1.0, a + dy)], rgb(sequential(t)).filled())
    }))?;
    Ok(())
}

fn draw_heatmap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    columns: &[String],
    rows: &[String],
    values: &[Vec<Option<f64>>],
) -> DrawResult<DB::ErrorType> {
    let all: Vec<f64> = values
        .iter()
        .flatten()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (nc, nr) = (columns.len().max(1), rows.len().max(1));
    let x = -0.5..nc as f64 - 0.5;
    let y = -0.5..nr as f64 - 0.5;
    // The map, and its colour scale in a strip at the right.
    let (w, _) = area.dim_in_pixel();
    let (map, scale) = area.split_horizontally(w.saturating_sub(COLOUR_BAR_PX));
    if lo <= hi {
        draw_colour_bar(&scale, lo, hi)?;
    }
    let mut chart = panel_chart(&map, panel, x, y, 150)?;
    let (cn, rn) = (columns.to_vec(), rows.to_vec());
    let xl = move |v: &f64| category_label(&cn, *v);
    let yl = move |v: &f64| category_label(&rn, *v);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(panel.x.label.as_str())
        .y_desc(panel.y.label.as_str())
        .x_labels(nc)
        .y_labels(nr)
        .x_label_formatter(&xl)
        .y_label_formatter(&yl)
        .label_style(font(12))
        .axis_desc_style(font(15))
        .draw()?;
    let t = |v: f64| if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
    let cells = values.iter().enumerate().flat_map(|(r, row)| {
        row.iter()
            .enumerate()
            .filter_map(move |(c, v)| v.filter(|v| v.is_finite()).map(|v| (r, c, v)))
    });
    chart.draw_series(cells.clone().map(|(r, c, v)| {
        let (c, r) = (c as f64, r as f64);
        Rectangle::new(
            [(c - 0.5, r - 0.5), (c + 0.5, r + 0.5)],
            rgb(sequential(t(v))).filled(),
        )
    }))?;
    let centred = Pos::new(HPos::Center, VPos::Center);
    chart.draw_series(cells.map(|(r, c, v)| {
        let ink: &'static RGBColor = if t(v) > 0.6 { &BLACK } else { &WHITE };
        Text::new(
            short(v),
            (c as f64, r as f64),
            font(12).color(ink).pos(centred),
        )
    }))?;
    Ok(())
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

    #[test]
    fn the_colour_map_runs_from_dark_to_light() {
        assert_eq!(sequential(0.0), Rgb(68, 1, 84));
        assert_eq!(sequential(1.0), Rgb(253, 231, 37));
        assert_eq!(sequential(f64::NAN), Rgb(68, 1, 84));
        let lum = |c: Rgb| 0.3 * c.0 as f64 + 0.59 * c.1 as f64 + 0.11 * c.2 as f64;
        let l: Vec<f64> = (0..=10).map(|k| lum(sequential(k as f64 / 10.0))).collect();
        assert!(l.windows(2).all(|w| w[1] > w[0]), "{l:?}");
    }
}
