//! Fuzz target: any bytes through the STEP reader (Part 21 parser, faces, trims, assembly,
//! colours) and the conversion. It may refuse the input with an error; it must never panic,
//! hang or exhaust memory.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = import::step::parse_step(data, std::path::Path::new("fuzz.stp"), &import::iges::Options::default());
});
