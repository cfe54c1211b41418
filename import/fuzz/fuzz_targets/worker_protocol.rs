//! Fuzz target: Any bytes as the worker protocol's stream, in both directions, and as an uploaded scene. It may refuse the input with an error; it must never
//! panic, hang or exhaust memory.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    use renderer::session::protocol::{FromWorker, MAX_FROM_WORKER, ToWorker, read_frame};
    let mut r = data;
    while let Ok(Some(f)) = read_frame(&mut r, MAX_FROM_WORKER) {
        let _ = FromWorker::decode(&f);
        if let Ok(ToWorker::Scene { bytes, .. }) = ToWorker::decode(&f) {
            let _ = renderer::codec::decode_scene(&bytes);
        }
    }
    let _ = FromWorker::decode(data);
    let _ = ToWorker::decode(data);
    let _ = renderer::codec::decode_scene(data);
});
