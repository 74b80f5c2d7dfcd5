//! How cases look on every figure, after the paper's two sets of results: the colour is the
//! VDCS (free rolling, ABS, ABS + UPC), the line is the bumper (solid without the extendable
//! bumper, cases 1–3; dashed with it, cases 4–6). A case id beyond six takes the colours again.

use super::chart::{LineStyle, Rgb, Stroke, BLACK};

/// Free rolling, ABS, ABS + UPC.
const VDCS_COLOURS: [Rgb; 3] = [Rgb(31, 90, 180), Rgb(214, 39, 40), Rgb(30, 150, 60)];

/// A value not to be read (a flagged index): light grey, apart from every palette colour.
pub const MUTED: Rgb = Rgb(190, 190, 190);

/// Beyond the six cases: more colours for other groups (parameters, indices).
pub const PALETTE: [Rgb; 8] = [
    Rgb(31, 90, 180),
    Rgb(214, 39, 40),
    Rgb(30, 150, 60),
    Rgb(255, 127, 14),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(23, 190, 207),
];

pub fn case_colour(case_id: u32) -> Rgb {
    VDCS_COLOURS[(case_id.max(1) as usize - 1) % 3]
}

/// With the extendable bumper: cases 4–6 of each six.
pub fn case_has_bumper(case_id: u32) -> bool {
    (case_id.max(1) - 1) % 6 >= 3
}

pub fn case_line(case_id: u32) -> LineStyle {
    LineStyle {
        color: case_colour(case_id),
        stroke: if case_has_bumper(case_id) {
            Stroke::Dashed
        } else {
            Stroke::Solid
        },
        width: 2,
    }
}

/// The whole sample, drawn over the cases.
pub const ALL_LINE: LineStyle = LineStyle {
    color: BLACK,
    stroke: Stroke::Solid,
    width: 3,
};

/// A group of a sweep or study (`all`, `case3`): its line.
pub fn group_line(group: &str) -> LineStyle {
    match group.strip_prefix("case").and_then(|c| c.parse().ok()) {
        Some(id) => case_line(id),
        None => ALL_LINE,
    }
}

pub fn palette(i: usize) -> Rgb {
    PALETTE[i % PALETTE.len()]
}

/// The caption's sentence on the line styles.
pub const CASE_STYLE_NOTE: &str =
    "Colour: the VDCS (blue free rolling, red ABS, green ABS + UPC); \
     solid without the extendable bumper (cases 1–3), dashed with it (cases 4–6).";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_pair_by_vdcs_and_split_by_bumper() {
        for id in 1..=3 {
            assert_eq!(case_colour(id), case_colour(id + 3));
            assert_eq!(case_line(id).stroke, Stroke::Solid);
            assert_eq!(case_line(id + 3).stroke, Stroke::Dashed);
        }
        assert_ne!(case_colour(1), case_colour(2));
        assert_eq!(group_line("all"), ALL_LINE);
        assert_eq!(group_line("case5"), case_line(5));
    }
}
