//! Fuzz target: any bytes given to the C3D reader return Ok or Err, never a
//! panic or a hang; what reads is written back and read again.
#![no_main]

use libfuzzer_sys::fuzz_target;
use poulaine::c3d::{self, Storage};

fuzz_target!(|data: &[u8]| {
    if let Ok(c) = c3d::read_bytes(data) {
        let _ = poulaine::inspect::summarise(&c);
        if let Ok(bytes) = c3d::write_bytes(&c, Storage::Float) {
            // Our own output must always read back.
            let back = c3d::read_bytes(&bytes).expect("written file reads back");
            assert_eq!(back.points.frames, c.points.frames);
            assert_eq!(back.points.count, c.points.count);
        }
        let _ = c3d::write_bytes(&c, Storage::Int);
    }
});
