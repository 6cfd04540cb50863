//! The hot path allocates nothing: a counting global allocator around every call after
//! construction. Only the allocations of the thread under test are counted: the test
//! harness's own threads (output capture, timing) may allocate at any moment.

mod common;

use dobc::{DiscreteObserver, Observer, Strategy};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Set on the thread under test only.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTED.try_with(Cell::get).unwrap_or(false) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn derivative_d_hat_and_step_allocate_nothing() {
    COUNTED.with(|c| c.set(true));
    // The counter sees this thread: a Vec made here must show up, or the test proves nothing.
    let before = ALLOCS.load(Ordering::SeqCst);
    let probe = std::hint::black_box(vec![1u8; 16]);
    assert_eq!(ALLOCS.load(Ordering::SeqCst) - before, 1, "{probe:?}");
    for n in [1, 3, 24] {
        let (A, B, L) = common::chain_plant(n);
        for strategy in [
            Strategy::Tdobc,
            Strategy::IdobcOracle {
                c: 2e4,
                delta: 50.0,
            },
            Strategy::IdobcCausal {
                c: 2e4,
                delta: 50.0,
                ell: 20.0,
            },
        ] {
            let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), strategy).unwrap();
            let X: Vec<f64> = (0..2 * n).map(|i| 0.01 * i as f64).collect();
            let w: Vec<f64> = (0..n).map(|i| 100.0 * i as f64).collect();
            let e: Vec<f64> = (0..n).map(|i| 30.0 - i as f64).collect();
            let mut z = vec![0.0; obs.state_len()];
            let mut dz = vec![0.0; obs.state_len()];
            let mut d = vec![0.0; n];
            let mut disc = DiscreteObserver::new(obs.clone(), &X);

            let before = ALLOCS.load(Ordering::SeqCst);
            obs.init(&X, &mut z);
            let mut acc = 0.0;
            for _ in 0..100 {
                obs.derivative(&z, &X, &w, Some(&e), &mut dz);
                obs.derivative(&z, &X, &w, None, &mut dz);
                obs.try_derivative(&z, &X, &w, Some(&e), &mut dz).unwrap();
                obs.d_hat(&z, &X, &mut d);
                acc += disc.step(1e-3, &X, &w, Some(&e))[0];
                acc += disc.try_step(1e-3, &X, &w, Some(&e)).unwrap()[0];
                acc += disc.estimate(&X)[0];
                disc.reset(&X);
            }
            let after = ALLOCS.load(Ordering::SeqCst);
            assert!(acc.is_finite());
            assert_eq!(
                after - before,
                0,
                "n = {n}, {strategy:?}: {} allocations",
                after - before
            );
        }
    }
}
