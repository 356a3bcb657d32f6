//! Errors and warnings of the C3D reader and writer.
//!
//! Every problem names the section of the file it was found in and, where it
//! has one, the byte offset, so that a user can open the file in a hex editor
//! and see it. The file path is attached by [`crate::c3d::read_file`] and
//! [`crate::c3d::write_file`]; the byte-level functions do not know it.

use std::fmt;
use std::path::PathBuf;

/// The part of a C3D file a problem was found in, mirroring the format's own
/// sections (header block, parameter section, data section).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Section {
    /// The file as a whole (empty file, I/O).
    File,
    /// The 512-byte header block.
    Header,
    /// The parameter section (groups and parameters).
    Parameters,
    /// The 3D point and analog data section.
    Data,
    /// The event list (EVENT group or header event block).
    Events,
}

impl fmt::Display for Section {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Section::File => "file",
            Section::Header => "header",
            Section::Parameters => "parameter section",
            Section::Data => "data section",
            Section::Events => "events",
        })
    }
}

/// A C3D file that cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub struct Error {
    /// The file, when known.
    pub path: Option<PathBuf>,
    /// Where in the file.
    pub section: Section,
    /// Byte offset from the start of the file, when the problem has one.
    pub offset: Option<u64>,
    /// What is wrong, in words.
    pub message: String,
    /// An underlying I/O error, if any. Its text is already in `message`
    /// (every caller prints it, some with the error chain, some without),
    /// so it is kept for its kind, not given as the error's source: a
    /// source would print the same cause twice.
    pub io: Option<std::io::Error>,
}

impl Error {
    /// A new error in `section` at byte `offset`.
    pub fn at(section: Section, offset: u64, message: impl Into<String>) -> Self {
        Error {
            path: None,
            section,
            offset: Some(offset),
            message: message.into(),
            io: None,
        }
    }

    /// A new error in `section` without a byte offset.
    pub fn in_section(section: Section, message: impl Into<String>) -> Self {
        Error {
            path: None,
            section,
            offset: None,
            message: message.into(),
            io: None,
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, what: &str, err: std::io::Error) -> Self {
        Error {
            path: Some(path.into()),
            section: Section::File,
            offset: None,
            message: format!("{what}: {err}"),
            io: Some(err),
        }
    }

    /// The same error, naming `path`.
    pub fn with_path(mut self, path: impl Into<PathBuf>) -> Self {
        self.path = Some(path.into());
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(p) = &self.path {
            write!(f, "{}: ", p.display())?;
        }
        write!(f, "{}", self.section)?;
        if let Some(o) = self.offset {
            write!(f, " at byte {o}")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Something imperfect in a file that was read anyway: the reader recovered
/// and says how.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    /// Where in the file.
    pub section: Section,
    /// Byte offset, when the problem has one.
    pub offset: Option<u64>,
    /// What was wrong and what the reader did about it.
    pub message: String,
}

impl Warning {
    /// A warning in `section`, at `offset` when given.
    pub fn new(section: Section, offset: Option<u64>, message: impl Into<String>) -> Self {
        Warning {
            section,
            offset,
            message: message.into(),
        }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.section)?;
        if let Some(o) = self.offset {
            write!(f, " at byte {o}")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Result type of the C3D module.
pub type Result<T> = std::result::Result<T, Error>;
