//! libFuzzer target: `solver::fuzz::kfile` must refuse or accept any input without panicking.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = solver::fuzz::kfile(data);
});
