//! Fuzz target: Any bytes as an environment map: the first byte picks Radiance HDR or OpenEXR, the rest
//! is the file (written to a temporary file: the readers take paths). It may refuse the input with an error; it must never
//! panic, hang or exhaust memory.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&kind, body)) = data.split_first() else { return };
    let ext = if kind % 2 == 0 { "hdr" } else { "exr" };
    let path = std::env::temp_dir().join(format!("freeform-fuzz-{}.{ext}", std::process::id()));
    if std::fs::write(&path, body).is_ok() {
        let _ = import::envmap::load_envmap(&path);
    }
});
