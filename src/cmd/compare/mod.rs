//! `omis compare`: error against run time. Every method renders for the same
//! time budget (and, with `--spp`, to the same sample count) against a
//! reference; after every iteration the errors are recorded. Outputs (README
//! "omis compare"): errors.csv, summary.csv, error_vs_time.png,
//! error_vs_spp.png, per-method EXR/PNG/error images, index.html.

mod command;
pub mod engine;
pub mod plot;
pub mod report;
pub mod spec;

pub use command::{run, CompareArgs};
