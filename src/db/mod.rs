//! The versioned walk database (DESIGN.md, "database"): immutable
//! versions, content-addressed Parquet objects shared between versions,
//! manifests with provenance, `CURRENT` replaced atomically, an advisory
//! lock for writers, and the sha256 of every object checked on read.
//!
//! ```text
//! DB/CURRENT                  the current version's name ("v0003")
//! DB/versions/v0003.json      its manifest
//! DB/objects/<sha256>.parquet the tables' parts
//! DB/LOCK                     held by a writer
//! ```
//!
//! Per-walk tables (`trials`, `walks`, `poulaines`, `models`) are split
//! in one part per subject and commit, so adding a subject writes only
//! its parts and the two tables over all walks (`subjects`,
//! `speed_profile`); earlier versions keep referring to the objects they
//! had.

pub mod commit;
pub mod manifest;
pub mod read;
pub mod repair;
pub mod store;
pub mod verify;

pub use commit::{CommitOutcome, Extracted, commit};
pub use manifest::{Manifest, TABLES};
pub use read::{export, init, log, read_rows, read_table, render_show, show};
pub use store::Db;
pub use verify::{Report, verify};

/// What went wrong with a database.
#[derive(Debug, thiserror::Error)]
pub enum DbError {
    /// The folder, a manifest or `CURRENT`.
    #[error("{db}: {message}")]
    Store {
        /// The database.
        db: String,
        /// What is wrong.
        message: String,
    },
    /// An object is missing, unreadable or corrupted.
    #[error("{db}: object {object}: {message}")]
    Object {
        /// The database.
        db: String,
        /// The object's sha256.
        object: String,
        /// What is wrong.
        message: String,
    },
    /// A table does not match its schema.
    #[error("{db}: version {version}, table {table}: {message}")]
    Table {
        /// The database.
        db: String,
        /// The version.
        version: u32,
        /// The table.
        table: String,
        /// What is wrong.
        message: String,
    },
    /// The rows to commit.
    #[error("{0}")]
    Input(String),
}
