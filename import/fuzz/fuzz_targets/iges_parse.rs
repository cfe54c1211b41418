//! Fuzz target: any bytes through the IGES reader and the conversion. It may refuse the
//! input with an error; it must never panic, hang or exhaust memory.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = import::iges::parse_iges(data, std::path::Path::new("fuzz.igs"), &import::iges::Options::default());
});
