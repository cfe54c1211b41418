//! Fuzz target: Any bytes as a BTF file. It may refuse the input with an error; it must never
//! panic, hang or exhaust memory.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = renderer::material::btf::file::decode(data);
});
