//! Fuzz target: Any bytes as a converted model (.ffmodel cache file), validated as a scene. It may refuse the input with an error; it must never
//! panic, hang or exhaust memory.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(c) = import::cache::decode(data, None) {
        let _ = c.scene.validate();
    }
});
