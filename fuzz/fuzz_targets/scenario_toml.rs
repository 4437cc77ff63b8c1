//! libFuzzer target: `solver::fuzz::scenario_toml` must refuse or accept any input without panicking.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = solver::fuzz::scenario_toml(data);
});
