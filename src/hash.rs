//! Content hashes: the sha256 that names a capture (its trial id), a
//! database object, a table's schema and a sealed folder's files. A module
//! of its own so that every stage hashes one way without importing
//! another stage.

use sha2::{Digest, Sha256};

/// The hex sha256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
