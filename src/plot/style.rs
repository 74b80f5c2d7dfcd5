//! How cases look on every figure. Each of the paper's six cases has its own colour: a hue per
//! VDCS (blue free rolling, red ABS, green ABS + UPC), dark without the extendable bumper
//! (cases 1–3) and light with it (cases 4–6), so the paper's key comparison, with and without
//! the bumper, reads from a bar or a dot as well as from a line; lines are also dashed with the
//! bumper. Every legend names the VDCS and the bumper. A case id beyond six takes the colours
//! again.

use super::chart::{LineStyle, Rgb, Stroke, BLACK};

/// Cases 1–6: free rolling, ABS, ABS + UPC without the bumper (dark), then with it (light).
pub const CASE_COLOURS: [Rgb; 6] = [
    Rgb(31, 90, 180),
    Rgb(214, 39, 40),
    Rgb(30, 150, 60),
    Rgb(110, 180, 240),
    Rgb(250, 150, 40),
    Rgb(160, 210, 60),
];

/// The VDCS of cases 1–3 (and 4–6).
const VDCS_NAMES: [&str; 3] = ["free rolling", "ABS", "ABS + UPC"];

/// A value not to be read (a flagged index): light grey, apart from every palette colour.
pub const MUTED: Rgb = Rgb(190, 190, 190);

/// The text of annotations (a stated value's label, a named point's name): dark grey, so that
/// it reads as a note, not as data (and the figure tests find it).
pub const ANNOTATION: Rgb = Rgb(70, 70, 70);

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
    CASE_COLOURS[(case_id.max(1) as usize - 1) % 6]
}

/// A case as legends name it: `case 5: ABS, bumper`.
pub fn case_label(case_id: u32) -> String {
    let vdcs = VDCS_NAMES[(case_id.max(1) as usize - 1) % 3];
    let bumper = if case_has_bumper(case_id) {
        ", bumper"
    } else {
        ""
    };
    format!("case {case_id}: {vdcs}{bumper}")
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
    "Colour: the VDCS (blue free rolling, red ABS, green ABS + UPC), dark and solid without \
     the extendable bumper (cases 1–3), light and dashed with it (cases 4–6).";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_distinct_colours_and_the_bumper_in_every_label() {
        let d = |a: Rgb, b: Rgb| {
            let sq = |x: u8, y: u8| (x as i32 - y as i32).pow(2);
            ((sq(a.0, b.0) + sq(a.1, b.1) + sq(a.2, b.2)) as f64).sqrt()
        };
        for a in 1..=6 {
            for b in a + 1..=6 {
                assert!(
                    d(case_colour(a), case_colour(b)) > 60.0,
                    "cases {a} and {b}"
                );
            }
        }
        for id in 1..=3 {
            assert_eq!(case_line(id).stroke, Stroke::Solid);
            assert_eq!(case_line(id + 3).stroke, Stroke::Dashed);
        }
        assert_eq!(case_label(2), "case 2: ABS");
        assert_eq!(case_label(6), "case 6: ABS + UPC, bumper");
        assert_eq!(group_line("all"), ALL_LINE);
        assert_eq!(group_line("case5"), case_line(5));
    }
}
