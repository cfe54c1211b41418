//! Fuzz target: Any bytes as a Bézier patch text file (Newell and DEC 1990 formats). It may refuse the input with an error; it must never
//! panic, hang or exhaust memory.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = import::bezier_text::parse_bezier_text(&text, Path::new("fuzz.txt"));
});
