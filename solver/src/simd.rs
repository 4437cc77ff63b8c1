//! Run-time choice of the widest vector unit for the hot kernels. The kernels are
//! written on 8-lane arrays; with AVX-512 a lane array is one register. Both code
//! paths do the same IEEE operations in the same order, so the choice never
//! changes a result (`tests/tests/determinism.rs` checks it).

use std::sync::atomic::{AtomicU8, Ordering};

/// 0: not decided yet, 1: portable, 2: AVX-512.
static CHOICE: AtomicU8 = AtomicU8::new(0);

/// Whether the AVX-512 kernels are used: the CPU has them and neither
/// `SPGCRACK_NO_AVX512` is set nor [`set_wide_lanes`] turned them off.
pub fn wide_lanes() -> bool {
    match CHOICE.load(Ordering::Relaxed) {
        1 => false,
        2 => true,
        _ => {
            let on = detect() && std::env::var_os("SPGCRACK_NO_AVX512").is_none();
            CHOICE.store(if on { 2 } else { 1 }, Ordering::Relaxed);
            on
        }
    }
}

/// Turns the AVX-512 kernels on (where the CPU has them) or off, for comparisons.
pub fn set_wide_lanes(on: bool) {
    CHOICE.store(if on && detect() { 2 } else { 1 }, Ordering::Relaxed);
}

fn detect() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx512bw")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
