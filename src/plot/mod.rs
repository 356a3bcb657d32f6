//! Figures. Text uses DejaVu Sans, embedded (`assets/fonts/`), so that no
//! system font library is needed.

pub mod angles;
pub mod fit;
pub mod poulaine;
pub mod profile;
pub mod sweep;
pub mod timing;

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::{
    BLACK, BitMapBackend, Cartesian2d, ChartBuilder, ChartContext, Color, DrawingArea,
    DrawingBackend, IntoDrawingArea, SVGBackend, WHITE,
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

/// `root` cleared to white with `title` on top (`size` pt): the area
/// below the title, where each figure draws.
pub(crate) fn titled_page<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    size: u32,
) -> Result<DrawingArea<DB, plotters::coord::Shift>, String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    root.titled(title, ("sans-serif", size))
        .map_err(|e| e.to_string())
}

/// The tables `names` of `version` (default: current) of the database
/// `db`, read and checked, and the version read; errors name the
/// database.
pub(crate) fn db_tables<const N: usize>(
    db: &crate::db::Db,
    version: Option<u32>,
    names: [&str; N],
) -> Result<(u32, [crate::tables::Frame; N]), poulaine::PlotError> {
    let read = |e: crate::db::DbError| poulaine::PlotError::Read {
        path: db.root.display().to_string(),
        message: e.to_string(),
    };
    let v = match version {
        Some(v) => v,
        None => db.current().map_err(read)?,
    };
    let m = db.manifest(v).map_err(read)?;
    let mut tables = Vec::with_capacity(N);
    for n in names {
        tables.push(crate::db::read_table(db, &m, n).map_err(read)?);
    }
    let tables: [crate::tables::Frame; N] = tables
        .try_into()
        .map_err(|_| poulaine::PlotError::Empty("a table was not read".into()))?;
    Ok((v, tables))
}

/// A table's column error in `db` as a figure's error naming it.
pub(crate) fn column_error(
    db: &crate::db::Db,
) -> impl Fn(crate::tables::ReadError) -> poulaine::PlotError + Copy + '_ {
    |e| poulaine::PlotError::Read {
        path: db.root.display().to_string(),
        message: e.to_string(),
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

/// The two planes of F a poulaine is drawn in: the ordinate's axis of F
/// and its label (the abscissa is x, the direction of travel).
pub(crate) const PLANES: [(usize, &str); 2] = [
    (2, "z (mm), sagittal plane"),
    (1, "y (mm), horizontal plane"),
];

/// A chart of the x–`axis` plane of F on `panel`, framing the finite
/// `points` with 8 % margins, its mesh drawn.
pub(crate) fn plane_chart<'a, DB: DrawingBackend + 'a>(
    panel: &'a DrawingArea<DB, plotters::coord::Shift>,
    points: &[[f64; 3]],
    axis: usize,
    y_desc: &str,
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, String> {
    let range = |k: usize| {
        let finite = points.iter().map(|p| p[k]).filter(|v| v.is_finite());
        let lo = finite.clone().fold(f64::INFINITY, f64::min);
        let hi = finite.fold(f64::NEG_INFINITY, f64::max);
        let pad = (hi - lo).max(1.0) * 0.08;
        (lo - pad)..(hi + pad)
    };
    let mut chart = ChartBuilder::on(panel)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(range(0), range(axis))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("x (mm), direction of travel")
        .y_desc(y_desc)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(chart)
}
