//! libFuzzer target: `solver::fuzz::nodes_csv` must refuse or accept any input without panicking.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = solver::fuzz::nodes_csv(data);
});
