//! One learning step, one greedy step and one compensator call do not touch the heap: a
//! counting global allocator proves it.

#![allow(unsafe_code)]

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use mlac_core::{Algorithm, LearnerConfig};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

#[test]
fn learning_and_greedy_steps_do_not_allocate() {
    for algorithm in [Algorithm::Mlac, Algorithm::StandardActorCritic] {
        let mut config = LearnerConfig::paper();
        config.algorithm = algorithm;
        let mut learner = common::trained_learner(config, 4, 2, 10);
        let reference = [1.0, 0.0];
        let mut compensation = learner.begin_trial(&[3.0, 0.0], &reference).unwrap();
        let mut compensator = learner.compensator();
        let n = allocations_during(|| {
            let mut state = [3.0, 0.0];
            for k in 0..100 {
                state = [state[0] - 0.02, -0.5 + 0.01 * k as f64];
                compensation = learner
                    .step(&state, &reference, compensation.clamp(-5.0, 5.0))
                    .unwrap();
                std::hint::black_box(learner.greedy(&state));
                std::hint::black_box(compensator.compensation(&state));
            }
            learner.begin_trial(&[3.0, 0.0], &reference).unwrap();
        });
        assert_eq!(n, 0, "{algorithm:?}: {n} heap allocations in 100 steps");
    }
}
