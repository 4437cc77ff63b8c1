//! The step loop allocates nothing (ARCHITECTURE.md invariant): a counting global
//! allocator sees no allocation while the solver steps.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; only counts calls.
#[allow(unsafe_code)] // a test allocator; no unsafe anywhere else
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_allocates_nothing() {
    for (threads, subcycling) in [(1, false), (2, false), (1, true), (2, true)] {
        // Adaptivity is checked every step, but no element reaches the threshold
        // in this window; a few elements are enriched up front so the patch
        // kernel runs too (and, subcycled, the substeps).
        let sets = ["enrichment.adapt_threshold=0.004".into(), format!("time.subcycling={subcycling}")];
        let loaded = solver::scenario::load("jointed_bars", &sets).expect("built-in");
        let mut sim = tests::simulation(&loaded, Some(threads));
        for e in [900, 901, 1000] {
            sim.enrich_element(e).expect("enrich");
        }
        // Warm up: the worker threads start and park.
        sim.advance_to(2e-4, |_| {}).expect("advance");
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let mut steps = 0;
        sim.advance_to(1.5e-3, |_| steps += 1).expect("advance");
        assert_eq!(sim.enriched_elements(), 3, "no element reached the threshold in the window");
        let during = ALLOCATIONS.load(Ordering::Relaxed) - before;
        // One entry into the pool per call: rayon's job queue allocates a block per
        // 63 entries, so at most one allocation can be rayon's, never the solver's.
        // Subcycled, the hexahedra take their whole step: about 90 steps.
        assert!(steps > 50, "{steps} steps");
        if subcycling {
            assert!(
                sim.state.substeps > 4 * sim.state.step,
                "{} substeps in {} steps",
                sim.state.substeps,
                sim.state.step
            );
        }
        assert!(during <= 1, "{during} allocations in {steps} steps on {threads} threads (subcycling {subcycling})");
    }
}
