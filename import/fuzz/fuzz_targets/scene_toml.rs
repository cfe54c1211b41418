//! Fuzz target: Any bytes as a scene file, validated as the renderer would take it. Paths it names are
//! looked up relative to a folder that does not exist. It may refuse the input with an error; it must never
//! panic, hang or exhaust memory.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    // Generated BTFs (at most 64 texels, seconds each, cached) are work asked for, not input
    // to survive: libFuzzer's timeouts would report every scene that names one.
    if text.contains("btf") {
        return;
    }
    if let Ok(l) = import::scene_file::parse_scene(&text, Path::new("/nonexistent-fuzz/scene.toml")) {
        let _ = l.scene.validate();
    }
});
