//! Latest-value slot cost: publishing a 9-word attitude sample, reading it on an idle
//! slot, and reading it while another thread writes as fast as it can (the worst case
//! for the seqlock's retries; the real writer publishes every 5 ms).
//!
//! Run: `cargo bench --bench slot`.

use std::hint::black_box;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use criterion::{Criterion, criterion_group, criterion_main};
use rigd::drivers::sbg::reader::AttitudeSample;
use rigd::slot::slot;

fn sample(k: u64) -> AttitudeSample {
    AttitudeSample {
        roll_rad: 1e-4 * k as f64,
        device_time_us: k,
        roll_usable: true,
        ..Default::default()
    }
}

fn bench(c: &mut Criterion) {
    let (mut w, r) = slot::<AttitudeSample, 9>();
    let mut k = 0u64;
    c.bench_function("slot write (9 words)", |b| {
        b.iter(|| {
            k += 1;
            black_box(w.write(black_box(sample(k)), k))
        })
    });
    c.bench_function("slot read, idle writer", |b| b.iter(|| black_box(r.read())));

    let (mut w, r) = slot::<AttitudeSample, 9>();
    w.write(sample(0), 0);
    let running = Arc::new(AtomicBool::new(true));
    let flag = Arc::clone(&running);
    let spawned = std::thread::Builder::new()
        .name("bench-slot-writer".into())
        .spawn(move || {
            let mut k = 0u64;
            while flag.load(Ordering::Relaxed) {
                k += 1;
                w.write(sample(k), k);
            }
        });
    let Ok(writer) = spawned else {
        eprintln!("cannot spawn the writer thread; contended case skipped");
        return;
    };
    let mut busy = 0u64;
    c.bench_function("slot read, writer never pausing", |b| {
        b.iter(|| {
            let v = r.read();
            busy += u64::from(v.is_err());
            black_box(v)
        })
    });
    running.store(false, Ordering::Relaxed);
    let _ = writer.join();
    eprintln!("busy reads under a never-pausing writer: {busy}");
}

criterion_group!(benches, bench);
criterion_main!(benches);
