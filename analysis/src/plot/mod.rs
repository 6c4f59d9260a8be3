//! PNG figures drawn with plotters. Fonts are the embedded DejaVu faces (no system fontconfig).

pub mod converge;
pub mod disc;
pub mod image;
pub mod phase;
pub mod profile;
pub mod series;

use std::sync::Once;

/// The font family every figure uses.
pub const FONT: &str = "sans-serif";

/// Registers the embedded DejaVu Sans as [`FONT`], once per process.
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        use plotters::style::FontStyle;
        // The embedded font is valid by construction; a failure here is a packaging bug.
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans is not a valid font"));
        plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans Bold is not a valid font"));
    });
}

/// Errors drawing a figure; they name the output file.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct PlotError {
    pub path: String,
    pub message: String,
}

impl PlotError {
    pub(crate) fn at(path: &std::path::Path) -> impl Fn(String) -> PlotError + '_ {
        move |message| PlotError {
            path: path.display().to_string(),
            message,
        }
    }
}
