//! Legends beside the data, never on it: a panel with a legend is cut into the plot and a
//! strip at its right, where the entries are drawn in a box (as matplotlib's
//! `bbox_to_anchor=(1, 1)` and LS-PrePost's curve lists do). The box's border colour,
//! `LEGEND_BORDER`, is what tests look for in an SVG to prove that no data point lies in it.

use super::chart::{LineStyle, Rgb, Stroke};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The legend box's border.
pub const LEGEND_BORDER: Rgb = Rgb(180, 180, 180);

/// How an entry's swatch is drawn.
#[derive(Debug, Clone, Copy)]
pub enum Swatch {
    Line(LineStyle),
    Dot(Rgb),
    Block(Rgb),
    /// A stated value (a cross).
    Cross,
}

#[derive(Debug, Clone)]
pub struct Entry {
    pub label: String,
    pub swatch: Swatch,
}

/// Pixels of one entry's row, and of the strip's top margin (the panel title's height, so that
/// the box starts level with the plot).
const ROW_PX: i32 = 20;
const TOP_PX: i32 = 44;

/// The strip's width: room for the longest label at 12 px (about 7 px a character).
fn strip_px(entries: &[Entry]) -> u32 {
    let chars = entries
        .iter()
        .map(|e| e.label.chars().count())
        .max()
        .unwrap_or(0) as u32;
    (chars * 7 + 52).clamp(110, 320)
}

/// Panels narrower than this get their legend below the plot, in two columns: beside it,
/// the plot would keep too little width for its ticks.
const NARROW_PX: u32 = 600;

/// Rows of the legend below a narrow panel.
fn rows_below(entries: &[Entry]) -> i32 {
    entries.len().div_ceil(2) as i32
}

/// `area` cut into the plot's area and, when there are entries, the legend's strip: at the
/// right, or below a narrow panel.
pub fn split<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> (DrawingArea<DB, Shift>, Option<DrawingArea<DB, Shift>>) {
    if entries.is_empty() {
        return (area.clone(), None);
    }
    let (w, h) = area.dim_in_pixel();
    if w < NARROW_PX {
        let px = (ROW_PX * rows_below(entries) + 16) as u32;
        let (plot, strip) = area.split_vertically(h.saturating_sub(px.min(h / 2)));
        return (plot, Some(strip));
    }
    let px = strip_px(entries).min(w / 2);
    let (plot, strip) = area.split_horizontally(w - px);
    (plot, Some(strip))
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// The entries in a box at the strip's top.
pub fn draw<DB: DrawingBackend>(
    strip: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    font: &TextStyle<'static>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, h) = strip.dim_in_pixel();
    // Below a narrow panel: two columns from the strip's top; beside a wide one: one column.
    let below = h < w;
    let (top, per_column) = if below {
        (10, rows_below(entries))
    } else {
        (TOP_PX, entries.len() as i32)
    };
    let column_px = if below { (w as i32 - 10) / 2 } else { 0 };
    let bottom = top + ROW_PX * per_column + 6;
    strip.draw(&Rectangle::new(
        [(2, top - 8), (w as i32 - 8, bottom)],
        ShapeStyle {
            color: rgb(LEGEND_BORDER).to_rgba(),
            filled: false,
            stroke_width: 1,
        },
    ))?;
    let text = font.pos(Pos::new(HPos::Left, VPos::Center));
    for (k, e) in entries.iter().enumerate() {
        let (col, row) = (k as i32 / per_column, k as i32 % per_column);
        let (dx, y) = (col * column_px, top + ROW_PX * row + 4);
        match e.swatch {
            Swatch::Line(s) => {
                let style = ShapeStyle {
                    color: rgb(s.color).to_rgba(),
                    filled: false,
                    stroke_width: s.width,
                };
                if s.stroke == Stroke::Dashed {
                    strip.draw(&PathElement::new(vec![(dx + 10, y), (dx + 18, y)], style))?;
                    strip.draw(&PathElement::new(vec![(dx + 24, y), (dx + 34, y)], style))?;
                } else {
                    strip.draw(&PathElement::new(vec![(dx + 10, y), (dx + 34, y)], style))?;
                }
            }
            Swatch::Dot(c) => strip.draw(&Circle::new((dx + 22, y), 4, rgb(c).filled()))?,
            Swatch::Block(c) => strip.draw(&Rectangle::new(
                [(dx + 12, y - 5), (dx + 32, y + 5)],
                rgb(c).filled(),
            ))?,
            Swatch::Cross => strip.draw(&Cross::new((dx + 22, y), 5, BLACK.stroke_width(2)))?,
        }
        strip.draw(&Text::new(e.label.clone(), (dx + 42, y), text.clone()))?;
    }
    Ok(())
}
