//! The steady-state sbgECom decode path allocates nothing: after the decoder exists,
//! pushing a realistic stream and pulling every frame and log performs zero heap
//! allocations. Its own test binary, because it installs a counting global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use rigd::drivers::sbg::{Decoder, Log, encode};

mod common;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts calls.
#[allow(unsafe_code)]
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
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn decode_path_does_not_allocate() {
    let mut stream = Vec::new();
    for k in 0..2_000u32 {
        let ts = k * 5_000;
        encode::log_frame(
            &Log::EkfEuler(common::euler(ts, 0.001 * k as f32)),
            &mut stream,
        );
        if k % 4 == 0 {
            encode::log_frame(&Log::ShipMotion(common::ship(ts, 0.1)), &mut stream);
        }
        if k % 200 == 0 {
            encode::log_frame(&Log::Status(common::status(ts)), &mut stream);
            stream.extend(common::garbage(u64::from(k) + 1, 40));
        }
    }
    let mut decoder = Decoder::new();
    let mut logs = 0usize;
    let mut roll_sum = 0.0;
    // Also the emulator side: encoding into a reused buffer.
    let mut out = Vec::with_capacity(4096);

    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for chunk in stream.chunks(64) {
        decoder.push(chunk);
        while let Some(r) = decoder.next_log() {
            if let Ok(Log::EkfEuler(e)) = r {
                roll_sum += e.roll_rad;
                out.clear();
                encode::log_frame(&Log::EkfEuler(e), &mut out);
            }
            logs += 1;
        }
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);

    assert_eq!(after - before, 0, "allocations on the decode path");
    assert_eq!(logs, 2_000 + 500 + 10);
    assert!(roll_sum > 0.0);
}
