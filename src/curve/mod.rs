//! Curves of the model: cubic Hermite (Coons) segments and the poulaine's
//! four-segment loop, its fit to captured samples, and Chebyshev
//! polynomials for the speed profile (DESIGN.md, "fit").

pub mod chebyshev;
pub mod closure;
pub mod fit;
pub mod hermite;

pub use closure::{ClosedCycle, close_cycle};
pub use fit::{CoonsFit, FitError, excursion, fit_coons, fit_coons_by_search, symmetric_rms};
pub use hermite::HermiteLoop;
