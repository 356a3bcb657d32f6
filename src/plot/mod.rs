//! Figures. Text uses DejaVu Sans, embedded (`assets/fonts/`), so that no
//! system font library is needed.

pub mod angles;
pub mod fit;
pub mod poulaine;
pub mod profile;
pub mod sweep;
pub mod timing;
pub mod validation;
pub mod walk;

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

/// Why a figure could not be drawn: every variant names the file (the
/// figure, or the table or database it is drawn from) and says what went
/// wrong.
///
/// A cause (an I/O or plotters error) is part of the message and not a
/// [`std::error::Error::source`]: callers print these errors both alone
/// (`{e}`) and as a chain, and either way the cause shows once.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A table of an extract folder could not be read.
    #[error("{path}: {message}")]
    Read {
        /// The table's file.
        path: String,
        /// What failed, the cause's text included.
        message: String,
    },
    /// A table the figure is drawn from holds a value it cannot use.
    #[error("{path}: {error}")]
    Table {
        /// Where the table was read from (a database, an extract folder).
        path: String,
        /// Which table and column.
        error: crate::tables::ReadError,
    },
    /// Nothing to draw.
    #[error("{path}: {what}")]
    Nothing {
        /// The figure, or the table or database that has nothing.
        path: String,
        /// What is missing.
        what: String,
    },
    /// The figure's file name ends in neither `.svg` nor `.png`, the two
    /// formats it can be drawn in.
    #[error("{path}: the figure's name must end in .svg or .png")]
    Extension {
        /// The figure.
        path: String,
    },
    /// Drawing or writing the figure's temporary file failed.
    #[error("{path}: {cause}")]
    Draw {
        /// The figure.
        path: String,
        /// What plotters reported.
        cause: DrawError,
    },
    /// The drawn figure could not be renamed into place.
    #[error("{path}: cannot rename the drawn figure into place: {io}")]
    Rename {
        /// The figure.
        path: String,
        /// The rename's error.
        io: std::io::Error,
    },
}

impl PlotError {
    /// [`PlotError::Nothing`] for `path` (a figure, table or database).
    pub(crate) fn nothing(path: &Path, what: impl Into<String>) -> PlotError {
        PlotError::Nothing {
            path: path.display().to_string(),
            what: what.into(),
        }
    }
}

/// What plotters reported while a [`Figure`] was drawn, in its words (the
/// backend's I/O error included): the error of [`Figure::render`], which
/// does not know the file; [`save`] names it in [`PlotError::Draw`].
/// Plotters' errors are generic over the backend, so their text is kept.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct DrawError(pub String);

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for DrawError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> DrawError {
        DrawError(e.to_string())
    }
}

/// A figure that draws itself on any backend.
pub trait Figure {
    /// Draws on `root`.
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), DrawError>;
}

/// Draws `figure` (`size` pixels) into `path`, SVG or PNG by extension,
/// through a temporary file renamed into place (removed on failure). The
/// error names `path`.
pub fn save(path: &Path, size: (u32, u32), figure: &impl Figure) -> Result<(), PlotError> {
    register_fonts();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    // The temporary file keeps the extension: the PNG encoder reads it.
    let tmp = crate::atomic::temporary_path(path)
        .with_extension(format!("tmp.{}", ext.as_deref().unwrap_or("")));
    let drawn = match ext.as_deref() {
        Some("svg") => {
            let root = SVGBackend::new(&tmp, size).into_drawing_area();
            figure.render(&root).and_then(|()| Ok(root.present()?))
        }
        Some("png") => {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            figure.render(&root).and_then(|()| Ok(root.present()?))
        }
        _ => {
            return Err(PlotError::Extension {
                path: path.display().to_string(),
            });
        }
    };
    let result = match drawn {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|io| PlotError::Rename {
            path: path.display().to_string(),
            io,
        }),
        Err(cause) => Err(PlotError::Draw {
            path: path.display().to_string(),
            cause,
        }),
    };
    if result.is_err() {
        std::fs::remove_file(&tmp).ok();
    }
    result
}

/// `root` cleared to white with `title` on top (`size` pt): the area
/// below the title, where each figure draws.
pub(crate) fn titled_page<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    size: u32,
) -> Result<DrawingArea<DB, plotters::coord::Shift>, DrawError> {
    root.fill(&WHITE)?;
    Ok(root.titled(title, ("sans-serif", size))?)
}

/// Draws the series labels of `chart` in the figures' style (`size` pt).
pub(crate) fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    size: u32,
) -> Result<(), DrawError> {
    Ok(chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", size))
        .draw()?)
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
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, DrawError> {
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
        .build_cartesian_2d(range(0), range(axis))?;
    chart
        .configure_mesh()
        .x_desc("x (mm), direction of travel")
        .y_desc(y_desc)
        .label_style(("sans-serif", 14))
        .draw()?;
    Ok(chart)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A white page.
    struct Blank;

    impl Figure for Blank {
        fn render<DB: DrawingBackend>(
            &self,
            root: &DrawingArea<DB, plotters::coord::Shift>,
        ) -> Result<(), DrawError> {
            titled_page(root, "blank", 12).map(|_| ())
        }
    }

    /// `e` as `poulaine` prints it: its message, then each source's.
    fn chain(e: &dyn std::error::Error) -> String {
        let mut s = e.to_string();
        let mut next = e.source();
        while let Some(c) = next {
            s.push_str(&format!(": {c}"));
            next = c.source();
        }
        s
    }

    #[test]
    fn errors_name_the_figure_and_give_their_cause_once() {
        let dir = std::env::temp_dir().join(format!("poulaine-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pdf = dir.join("a.pdf");
        let e = save(&pdf, (50, 50), &Blank).unwrap_err();
        assert!(matches!(e, PlotError::Extension { .. }), "{e:?}");
        assert_eq!(
            chain(&e),
            format!(
                "{}: the figure's name must end in .svg or .png",
                pdf.display()
            )
        );
        assert!(!pdf.exists());

        // The folder is missing: drawing the temporary file fails.
        let lost = dir.join("missing").join("b.svg");
        let os = std::fs::write(&lost, b"").unwrap_err().to_string();
        let e = save(&lost, (50, 50), &Blank).unwrap_err();
        assert!(matches!(e, PlotError::Draw { .. }), "{e:?}");
        let text = chain(&e);
        assert!(text.starts_with(&format!("{}: ", lost.display())), "{text}");
        assert_eq!(text.matches(&os).count(), 1, "{text}");

        // A folder where the figure goes: drawn, but not renamed into place.
        let taken = dir.join("c.svg");
        std::fs::create_dir_all(taken.join("inside")).unwrap();
        let e = save(&taken, (50, 50), &Blank).unwrap_err();
        assert!(matches!(e, PlotError::Rename { .. }), "{e:?}");
        let text = chain(&e);
        assert!(
            text.starts_with(&format!("{}: cannot rename", taken.display())),
            "{text}"
        );
        assert_eq!(text.matches("os error").count(), 1, "{text}");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1, "the temporary file is removed: {left:?}");

        let ok = dir.join("d.png");
        save(&ok, (50, 50), &Blank).unwrap();
        assert!(ok.is_file());
        std::fs::remove_dir_all(&dir).ok();
    }
}
