//! Heat maps: cells over named columns and rows with their values written in, a colour
//! scale beside them, sequential over a panel's own values or diverging around 0 on a range
//! the figure's panels share (S2), and cells greyed where not significant.

use super::chart::{padded, Panel, Rgb};
use super::render::{category_label, font, panel_chart, rgb, short, DrawResult};
use super::ticks::ticks;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A diverging map for values centred on 0, t in [0, 1] (0.5 is 0): blue, white, red
/// (ColorBrewer's RdBu ends).
pub fn diverging_colour(t: f64) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.5
    };
    let (end, f) = if t < 0.5 {
        ((33.0, 102.0, 172.0), 1.0 - 2.0 * t)
    } else {
        ((178.0, 24.0, 43.0), 2.0 * t - 1.0)
    };
    let mix = |e: f64| (247.0 + (e - 247.0) * f).round() as u8;
    Rgb(mix(end.0), mix(end.1), mix(end.2))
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

/// The colour scale's strip beside a heat map.
const COLOUR_BAR_PX: u32 = 110;

/// A vertical bar of the colour map from `lo` (bottom) to `hi`, with value ticks.
fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
    map_of: &dyn Fn(f64) -> Rgb,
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
        .y_label_formatter(&ticks(y0, y1))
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
        Rectangle::new([(0.0, a), (1.0, a + dy)], rgb(map_of(t)).filled())
    }))?;
    Ok(())
}

pub(super) fn draw_heatmap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    columns: &[String],
    rows: &[String],
    values: &[Vec<Option<f64>>],
    diverging: Option<f64>,
    muted: &[Vec<bool>],
) -> DrawResult<DB::ErrorType> {
    let all: Vec<f64> = values
        .iter()
        .flatten()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let (lo, hi) = match diverging {
        Some(m) => (-m, m),
        None => (
            all.iter().copied().fold(f64::INFINITY, f64::min),
            all.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ),
    };
    let map_of = move |t: f64| {
        if diverging.is_some() {
            diverging_colour(t)
        } else {
            sequential(t)
        }
    };
    let is_muted = |r: usize, c: usize| muted.get(r).and_then(|row| row.get(c)) == Some(&true);
    let (nc, nr) = (columns.len().max(1), rows.len().max(1));
    let x = -0.5..nc as f64 - 0.5;
    let y = -0.5..nr as f64 - 0.5;
    // The map, and its colour scale in a strip at the right.
    let (w, _) = area.dim_in_pixel();
    let (map, scale) = area.split_horizontally(w.saturating_sub(COLOUR_BAR_PX));
    if lo <= hi {
        draw_colour_bar(&scale, lo, hi, &map_of)?;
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
        let colour = map_of(t(v));
        let colour = if is_muted(r, c) {
            colour.lighter()
        } else {
            colour
        };
        let (c, r) = (c as f64, r as f64);
        Rectangle::new(
            [(c - 0.5, r - 0.5), (c + 0.5, r + 0.5)],
            rgb(colour).filled(),
        )
    }))?;
    let centred = Pos::new(HPos::Center, VPos::Center);
    chart.draw_series(cells.map(|(r, c, v)| {
        // Dark ink on light cells: the diverging map is light at 0, the sequential at its top.
        let light = if diverging.is_some() {
            (t(v) - 0.5).abs() < 0.3 || is_muted(r, c)
        } else {
            t(v) > 0.6
        };
        let ink: &'static RGBColor = if light { &BLACK } else { &WHITE };
        let text = if is_muted(r, c) {
            format!("({})", short(v))
        } else {
            short(v)
        };
        Text::new(text, (c as f64, r as f64), font(12).color(ink).pos(centred))
    }))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
