//! Figures. Text uses DejaVu Sans, embedded (`assets/fonts/`), so that no
//! system font library is needed.

pub mod angles;
pub mod fit;
pub mod poulaine;
pub mod profile;
pub mod sweep;

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::{
    BLACK, BitMapBackend, Cartesian2d, ChartContext, Color, DrawingArea, DrawingBackend,
    IntoDrawingArea, SVGBackend, WHITE,
};

/// DejaVu Sans (Bitstream Vera license, `assets/fonts/DejaVuSans-LICENSE.txt`).
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font as "sans-serif" (once).
pub fn register_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // A font that does not parse leaves text undrawn, not the figure.
        let _ =
            plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT);
    });
}

/// A figure that draws itself on any backend.
pub trait Figure {
    /// Draws on `root`.
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>;
}

/// Draws `figure` (`size` pixels) into `path`, SVG or PNG by extension,
/// through a temporary file renamed into place.
pub fn save(path: &Path, size: (u32, u32), figure: &impl Figure) -> Result<(), String> {
    register_fonts();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    // The temporary file keeps the extension: the PNG encoder reads it.
    let tmp = crate::atomic::temporary_path(path)
        .with_extension(format!("tmp.{}", ext.as_deref().unwrap_or("")));
    let result = match ext.as_deref() {
        Some("svg") => {
            let root = SVGBackend::new(&tmp, size).into_drawing_area();
            figure
                .render(&root)
                .and_then(|()| root.present().map_err(|e| e.to_string()))
        }
        Some("png") => {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            figure
                .render(&root)
                .and_then(|()| root.present().map_err(|e| e.to_string()))
        }
        _ => return Err("the figure's name must end in .svg or .png".into()),
    };
    match result.and_then(|()| std::fs::rename(&tmp, path).map_err(|e| e.to_string())) {
        Ok(()) => Ok(()),
        Err(m) => {
            std::fs::remove_file(&tmp).ok();
            Err(m)
        }
    }
}

/// Draws the series labels of `chart` in the figures' style (`size` pt).
pub(crate) fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    size: u32,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", size))
        .draw()
        .map_err(|e| e.to_string())
}
