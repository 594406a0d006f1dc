//! Every way untrusted bytes reach the guard (see `hrrtc_guard::fuzz`).

#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| hrrtc_guard::fuzz::one_input(data));
