//! `RecordSender::try_send` performs no heap allocation, on every path: a free slot, a full
//! queue (drop), a closed queue, and waking a consumer that waits. Counts are per thread, so
//! the consumer (the real recorder, which allocates freely) does not disturb the sender's
//! count.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed step is a failed test

use crate::counting_alloc::allocations_during;

use rigd::record::{
    Event, EventKind, NamedCode, Record, RecordSender, Recorder, RunMetadata, TickRecord, queue,
};

fn tick(k: u64, drops: u64) -> TickRecord {
    TickRecord {
        cycle: k,
        tick_time_ns: k * 2_000_000,
        run_time_s: k as f64 * 0.002,
        state: NamedCode::new(3, "running"),
        commanded_pose: [k as f64 * 1e-6; 6],
        queue_drops: drops,
        ..TickRecord::default()
    }
}

fn fault(k: u64) -> Event {
    Event {
        cycle: k,
        tick_time_ns: k * 2_000_000,
        kind: EventKind::Fault {
            rule_id: "SAF-001",
            reaction: NamedCode::new(2, "park_cat1"),
            leg_index: Some(0),
            value: 0.31,
            limit: 0.3,
            detail: "leg overtravel",
        },
    }
}

/// Sends like the control thread does; returns (records sent, records dropped) and the
/// allocations made.
fn control_like(tx: &RecordSender, n: u64, pause_every: u64) -> ((u64, u64), u64) {
    let (allocations, counts) = allocations_during(|| {
        let (mut sent, mut dropped) = (0, 0);
        for k in 0..n {
            let t = tick(k, tx.drops());
            match tx.try_send(Record::Tick(t)) {
                Ok(()) => sent += 1,
                Err(_) => dropped += 1,
            }
            if k % 997 == 0 {
                match tx.try_send(Record::Event(fault(k))) {
                    Ok(()) => sent += 1,
                    Err(_) => dropped += 1,
                }
            }
            // Let the consumer catch up and go back to waiting, so sends also wake a sleeper.
            if pause_every > 0 && k % pause_every == 0 {
                for _ in 0..50 {
                    std::thread::yield_now();
                }
            }
        }
        (sent, dropped)
    });
    (counts, allocations)
}

#[test]
fn try_send_never_allocates() {
    // Full and closed queues, no consumer.
    let (tx, rx) = queue(64);
    let ((sent, dropped), allocs) = control_like(&tx, 10_000, 0);
    assert_eq!(allocs, 0, "allocations with a full queue");
    assert_eq!(sent, 64);
    assert_eq!(dropped, tx.drops());
    drop(rx);
    let ((sent, _), allocs) = control_like(&tx, 1_000, 0);
    assert_eq!(allocs, 0, "allocations with a closed queue");
    assert_eq!(sent, 0);

    // The real recorder draining on its own thread, sometimes waiting for records.
    let dir = std::env::temp_dir()
        .join("rigd-record-tests")
        .join(format!("no-alloc-{}", std::process::id()));
    let (tx, rx) = queue(256);
    let meta = RunMetadata {
        started_utc_ns: 1_797_135_300_000_000_000,
        ..RunMetadata::default()
    };
    let handle = Recorder::start(&dir, "no-alloc", meta, rx).unwrap();
    let ((sent, dropped), allocs) = control_like(&tx, 20_000, 64);
    assert_eq!(allocs, 0, "allocations while the recorder drains");
    let info = handle.finish(Vec::new()).unwrap();
    assert_eq!(info.drops, dropped);
    assert!(sent > 0);
    let _ = std::fs::remove_dir_all(&dir);
}
