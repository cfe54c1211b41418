//! Fuzz target: Any bytes as an OBJ mesh (and the MTL reader, on the same text). It may refuse the input with an error; it must never
//! panic, hang or exhaust memory.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = import::obj::parse_obj(&text, Path::new("fuzz.obj"));
    let _ = import::mtl::parse_mtl(&text, Path::new("fuzz.mtl"), &mut Vec::new());
});
