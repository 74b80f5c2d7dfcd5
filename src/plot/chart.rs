//! What a figure shows, apart from how it is drawn: panels of lines, points, bars with
//! intervals or a heat map, in data coordinates. The figure builders (`cases`, `sweep`,
//! `sensitivity`) fill these from the run's files; `render` draws them, the same for PNG and
//! SVG. Tests read the data here to check a plotted curve against the file it came from.

/// An RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Two thirds of the way to white: the same hue, dimmed (a convergence plot's noisy start).
    pub fn lighter(self) -> Rgb {
        let f = |c: u8| c + ((255 - c) as f64 * 2.0 / 3.0).round() as u8;
        Rgb(f(self.0), f(self.1), f(self.2))
    }
}

pub const BLACK: Rgb = Rgb(0, 0, 0);
pub const GREY: Rgb = Rgb(110, 110, 110);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    Solid,
    Dashed,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineStyle {
    pub color: Rgb,
    pub stroke: Stroke,
    /// Pixels.
    pub width: u32,
}

/// One curve (or point cloud) and its legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub style: LineStyle,
    /// (x, y) in the axes' units, in the order drawn.
    pub points: Vec<(f64, f64)>,
}

/// What the paper or a limit states, drawn over the data.
#[derive(Debug, Clone, PartialEq)]
pub enum Mark {
    /// A value of y (a limit, a stated peak), across the panel.
    HLine { y: f64, label: String, color: Rgb },
    /// An interval of x (a stated time window), shaded.
    XBand { x0: f64, x1: f64, label: String },
    /// One stated point (a case's stated peak), a cross in its colour.
    Point {
        x: f64,
        y: f64,
        label: String,
        color: Rgb,
    },
}

/// One bar with its interval, in one group of a category.
#[derive(Debug, Clone, PartialEq)]
pub struct Bar {
    pub value: f64,
    /// The interval's ends, when there is one.
    pub interval: Option<(f64, f64)>,
    /// Drawn grey: a value not to be read as an effect (sobol.csv's `flag` is not `ok`).
    pub muted: bool,
}

/// Bars of one kind (a case, an index) across the categories.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    pub label: String,
    pub color: Rgb,
    /// One per category, `None` where there is nothing to show.
    pub bars: Vec<Option<Bar>>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Plot {
    Lines {
        series: Vec<Series>,
        marks: Vec<Mark>,
    },
    /// Points only (scatter plots, Morris' plane); each series one colour. `annotate`: few
    /// points, each named beside it instead of a legend (Morris' inputs).
    Points { series: Vec<Series>, annotate: bool },
    /// Grouped bars over named categories (x), intervals as error bars.
    Bars {
        categories: Vec<String>,
        groups: Vec<BarGroup>,
    },
    /// Cells over named columns (x) and rows (y), each value written in its cell; `None` is
    /// left blank (no value: a failed run, the matrix's lower half).
    Heatmap {
        columns: Vec<String>,
        rows: Vec<String>,
        values: Vec<Vec<Option<f64>>>,
        /// `Some(m)`: a diverging scale on [−m, m], centred on 0 and shared by the figure's
        /// panels (S2); `None`: a sequential scale over the panel's own values.
        diverging: Option<f64>,
        /// Cells to grey out (an S2 whose interval includes 0); empty for none.
        muted: Vec<Vec<bool>>,
    },
}

/// An axis: its label with the unit, and the range when the data's own is not wanted.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub label: String,
    pub range: Option<(f64, f64)>,
    /// A log10 axis (bars: from the range's low end, which must be above 0).
    pub log: bool,
}

impl Axis {
    pub fn new(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            range: None,
            log: false,
        }
    }

    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }

    /// A probability: on [0, 1], or on a log axis from a decade below the smallest positive
    /// value when any value or interval end lies below 1 % (an exceedance of 6 in 10,000 is
    /// invisible beside 100 % on a linear axis).
    pub fn probability(mut self, values: impl IntoIterator<Item = f64>) -> Self {
        let smallest = values
            .into_iter()
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold(f64::INFINITY, f64::min);
        if smallest < 0.01 {
            let floor = 10f64.powf(smallest.log10().floor()).max(1e-6);
            self.range = Some((floor, 1.0));
            self.log = true;
        } else {
            self.range = Some((0.0, 1.0));
        }
        self
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub plot: Plot,
}

/// One image file: a title over one or more panels in a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The file stem (`fig08_deceleration`): PNG and SVG get it, the report its anchor.
    pub name: String,
    pub title: String,
    /// One or two sentences under it in the report: what is shown and what is marked.
    pub caption: String,
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Pixels of one panel.
    pub panel_size: (u32, u32),
}

impl Figure {
    pub fn single(name: &str, title: &str, caption: &str, panel: Panel) -> Self {
        Self {
            name: name.into(),
            title: title.into(),
            caption: caption.into(),
            panels: vec![panel],
            columns: 1,
            panel_size: (900, 520),
        }
    }

    /// The whole image's size: the panels in their grid under the title.
    pub fn size(&self) -> (u32, u32) {
        let cols = self.columns.clamp(1, self.panels.len().max(1));
        let rows = self.panels.len().div_ceil(cols).max(1);
        (
            self.panel_size.0 * cols as u32,
            self.panel_size.1 * rows as u32 + TITLE_HEIGHT_PX,
        )
    }
}

/// The figure title's band.
pub const TITLE_HEIGHT_PX: u32 = 40;

/// The data range of what a panel shows, padded by 5 % (a flat range gets ±1 or ±5 %).
pub fn padded(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()) {
        let d = if hi == 0.0 { 1.0 } else { 0.05 * hi.abs() };
        return Some((lo - d, hi + d));
    }
    let d = 0.05 * (hi - lo);
    Some((lo - d, hi + d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_widens_flat_and_empty_ranges() {
        assert_eq!(padded([]), None);
        assert_eq!(padded([f64::NAN]), None);
        assert_eq!(padded([0.0, 0.0]), Some((-1.0, 1.0)));
        let (lo, hi) = padded([2.0, 2.0]).unwrap();
        assert!(lo < 2.0 && hi > 2.0);
        assert_eq!(padded([0.0, 10.0]), Some((-0.5, 10.5)));
    }

    #[test]
    fn a_grid_of_panels_sizes_the_image() {
        let p = Panel {
            title: String::new(),
            x: Axis::new("x"),
            y: Axis::new("y"),
            plot: Plot::Points {
                series: vec![],
                annotate: false,
            },
        };
        let mut f = Figure::single("a", "b", "c", p.clone());
        f.panels = vec![p; 5];
        f.columns = 2;
        assert_eq!(f.size(), (1800, 3 * 520 + TITLE_HEIGHT_PX));
    }
}
