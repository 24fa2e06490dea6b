//! temper-plot: the look every SVG figure of temper shares, the reports' (`temper run`,
//! `temper report`) and the latency bench's alike.
//!
//! - **The font**: DejaVu Sans (free licence, `assets/DejaVuSans.LICENSE`), bundled and
//!   registered as plotters' `sans-serif`, so a figure needs no system fonts.
//! - **The palette**: one list of series colours, taken in order and cycled.
//! - **The legend line**: the short stroke a line series shows in its legend.

#![warn(missing_docs)]

use std::sync::Once;

use plotters::element::PathElement;
use plotters::style::{Color, FontStyle, RGBColor};

/// The font family every figure writes its text in (the bundled font is registered as it).
pub const FONT_FAMILY: &str = "sans-serif";

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers the bundled font as [`FONT_FAMILY`]; call before drawing (once is enough, more
/// calls do nothing).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is bundled and known to be valid; plotters then needs no system fonts.
        let _ = plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT);
    });
}

/// The series colours, in the order series take them.
pub const PALETTE: [RGBColor; 13] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 0),
    RGBColor(0, 90, 50),
    RGBColor(150, 0, 90),
];

/// The colour of a reference that is no series of the data (a baseline's bar).
pub const REFERENCE: RGBColor = RGBColor(120, 120, 120);

/// The colour of series number `i` (the palette, cycled).
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The legend entry of a line series drawn in `c`: a short stroke of its width.
pub fn legend_line(c: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_palette_cycles_and_its_colours_differ() {
        assert_eq!(colour(0), colour(PALETTE.len()));
        for (i, a) in PALETTE.iter().enumerate() {
            assert!(PALETTE[i + 1..].iter().all(|b| b != a), "colour {i} twice");
            assert_ne!(*a, REFERENCE);
        }
    }

    #[test]
    fn the_bundled_font_is_a_truetype_font() {
        // The sfnt version 1.0 tag every TrueType font starts with.
        assert_eq!(&FONT[..4], &[0, 1, 0, 0]);
        register_font();
        register_font();
    }
}
