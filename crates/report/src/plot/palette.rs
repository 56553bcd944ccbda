//! The Okabe-Ito palette (Okabe and Ito 2008, "Color Universal Design"): eight colours that stay
//! distinguishable under the common colour-vision deficiencies. Index `i` means
//! `PALETTE[i % 8]`, in an order that puts the strongest colours on white first (yellow last).

use plotters::style::RGBColor;

/// The palette in index order: blue, vermillion, bluish green, reddish purple, orange,
/// sky blue, black, yellow.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0x00, 0x72, 0xB2),
    RGBColor(0xD5, 0x5E, 0x00),
    RGBColor(0x00, 0x9E, 0x73),
    RGBColor(0xCC, 0x79, 0xA7),
    RGBColor(0xE6, 0x9F, 0x00),
    RGBColor(0x56, 0xB4, 0xE9),
    RGBColor(0x00, 0x00, 0x00),
    RGBColor(0xF0, 0xE4, 0x42),
];

/// The colour for palette index `i` (wraps around after eight).
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Fill of category bars (sky blue, palette index 5).
pub(crate) const BAR: RGBColor = PALETTE[5];
/// Fill of accepted spans (bluish green, drawn translucent).
pub(crate) const SPAN_ACCEPTED: RGBColor = PALETTE[2];
/// Fill and hatching of rejected spans (vermillion, drawn translucent).
pub(crate) const SPAN_REJECTED: RGBColor = PALETTE[1];
/// Axis frame, ticks and text.
pub(crate) const INK: RGBColor = RGBColor(0x22, 0x22, 0x22);
/// Grid lines at major ticks.
pub(crate) const GRID: RGBColor = RGBColor(0xDD, 0xDD, 0xDD);
/// Grid lines at minor (log) ticks.
pub(crate) const GRID_MINOR: RGBColor = RGBColor(0xEE, 0xEE, 0xEE);
/// Secondary text ("no data").
pub(crate) const MUTED: RGBColor = RGBColor(0x77, 0x77, 0x77);

/// Marker shape for palette index `i`: shapes cycle with the colour so that series stay
/// distinguishable without colour (and in grey-scale print).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Marker {
    Circle,
    Square,
    Triangle,
    Diamond,
}

pub(crate) fn marker(i: usize) -> Marker {
    match i % 4 {
        0 => Marker::Circle,
        1 => Marker::Square,
        2 => Marker::Triangle,
        _ => Marker::Diamond,
    }
}
