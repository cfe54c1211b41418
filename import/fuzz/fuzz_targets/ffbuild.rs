//! Fuzz target: any payload as a scene's build file (`.ffbuild`), for a fixed small scene
//! (`freeform_tests::fuzz_cases::ffbuild` says how the bytes are read). It may refuse the
//! input; it must never panic, hang or exhaust memory.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| freeform_tests::fuzz_cases::ffbuild(data));
