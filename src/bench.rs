//! `poulaine bench read`: C3D read throughput, measured in-process.
//!
//! Each file is read from disk and decoded repeatedly (at least 3 times and
//! for at least `min_seconds`); the figure is bytes of file per second of
//! wall time, file read included, as a lab's pipeline experiences it.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::c3d;

/// Throughput of one file.
#[derive(Debug, Clone, Serialize)]
pub struct FileThroughput {
    /// The file.
    pub path: PathBuf,
    /// Its size in bytes.
    pub bytes: u64,
    /// Megabytes (10^6 bytes) read and decoded per second.
    pub mb_s: f64,
    /// Number of reads timed.
    pub iterations: u64,
}

/// Throughput of a set of files.
#[derive(Debug, Clone, Serialize)]
pub struct ReadBenchmark {
    /// Per file.
    pub files: Vec<FileThroughput>,
    /// Total bytes over total time, every file weighted by its reads.
    pub aggregate_mb_s: f64,
}

/// Reads and decodes every file repeatedly. A file that does not read is an
/// error naming it.
pub fn bench_read(paths: &[&Path], min_seconds: f64) -> c3d::Result<ReadBenchmark> {
    let min = Duration::from_secs_f64(min_seconds.max(0.0));
    let mut files = Vec::new();
    let mut total_bytes = 0u64;
    let mut total_time = 0.0f64;
    for &path in paths {
        // Warm up (and fail early on a bad file).
        let first = c3d::read_file(path)?;
        drop(first);
        let bytes = std::fs::metadata(path)
            .map_err(|e| c3d::Error::io(path, "cannot stat", e))?
            .len();
        let start = Instant::now();
        let mut n = 0u64;
        while n < 3 || start.elapsed() < min {
            let c = c3d::read_file(path)?;
            std::hint::black_box(&c);
            n += 1;
        }
        let t = start.elapsed().as_secs_f64();
        total_bytes += bytes * n;
        total_time += t;
        files.push(FileThroughput {
            path: path.to_path_buf(),
            bytes,
            mb_s: bytes as f64 * n as f64 / t / 1e6,
            iterations: n,
        });
    }
    Ok(ReadBenchmark {
        files,
        aggregate_mb_s: if total_time > 0.0 {
            total_bytes as f64 / total_time / 1e6
        } else {
            0.0
        },
    })
}
