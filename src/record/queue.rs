//! The bounded record queue between the control thread and the recorder.
//!
//! A `std::sync::mpsc::sync_channel` preallocates its ring of `capacity` slots when it is
//! created; [`RecordSender::try_send`] then only moves a fixed-size value into a free slot (or
//! counts a drop when there is none). It never blocks and never allocates — the allocation
//! test `tests/no_alloc/record.rs` checks that with a counting allocator while a consumer
//! drains.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TryRecvError, TrySendError};
use std::time::Duration;

use super::types::{Event, TickRecord};
use super::writer::RecorderStatus;

/// One item of the record queue.
#[expect(
    clippy::large_enum_variant,
    reason = "fixed-size slots by design: boxing the tick would allocate per record"
)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Record {
    /// The per-tick record.
    Tick(TickRecord),
    /// A state change, fault or operator command.
    Event(Event),
}

/// What travels through the channel: records from the control thread, and the recorder
/// handle's own requests (which sit in the same FIFO so they see every record sent before them).
#[expect(
    clippy::large_enum_variant,
    reason = "records travel by value in preallocated slots; only control messages are small"
)]
#[derive(Debug)]
pub(crate) enum Envelope {
    Record(Record),
    /// Reply with the recorder's status once everything queued before has been written.
    Barrier(SyncSender<RecorderStatus>),
    /// Write the run summary, finish the file and end the thread.
    Finish(Vec<(String, String)>),
}

/// Why [`RecordSender::try_send`] did not enqueue a record. Either way the record is counted as
/// dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SendError {
    /// The queue is full: the recorder is behind.
    #[error("record queue full, record dropped")]
    Full,
    /// The recorder has ended (finished or failed).
    #[error("record queue closed, record dropped")]
    Disconnected,
}

/// Records sent and not yet taken by the recorder, counted across every queue made with the
/// same gauge ([`queue_with_backlog`]): what a simulated clock looks at to never outrun its
/// recorder (`daemon::clock`). Cheap to clone; clones share the count.
#[derive(Debug, Clone, Default)]
pub struct Backlog(Arc<AtomicUsize>);

impl Backlog {
    /// A gauge at zero.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records waiting now.
    pub fn get(&self) -> usize {
        self.0.load(Ordering::Acquire)
    }

    pub(crate) fn taken(&self) {
        // Never below zero, whatever the interleaving of clones.
        let _ = self
            .0
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |n| n.checked_sub(1));
    }
}

/// The control thread's end of the record queue. Cheap to clone; clones share the drop counter.
#[derive(Debug, Clone)]
pub struct RecordSender {
    tx: SyncSender<Envelope>,
    drops: Arc<AtomicU64>,
    backlog: Backlog,
}

/// The recorder's end of the record queue; hand it to
/// [`Recorder::start`](super::Recorder::start), or drain it yourself.
#[derive(Debug)]
pub struct RecordReceiver {
    pub(crate) rx: Receiver<Envelope>,
    /// Kept so the recorder handle can queue its requests behind the records.
    pub(crate) control_tx: SyncSender<Envelope>,
    pub(crate) drops: Arc<AtomicU64>,
    pub(crate) capacity: usize,
    pub(crate) backlog: Backlog,
}

/// Creates a bounded record queue holding up to `capacity` records (at least 1). All slots are
/// allocated here, once.
pub fn queue(capacity: usize) -> (RecordSender, RecordReceiver) {
    queue_with_backlog(capacity, Backlog::new())
}

/// [`queue`], counting its waiting records on `backlog`.
pub fn queue_with_backlog(capacity: usize, backlog: Backlog) -> (RecordSender, RecordReceiver) {
    let capacity = capacity.max(1);
    let (tx, rx) = std::sync::mpsc::sync_channel(capacity);
    let drops = Arc::new(AtomicU64::new(0));
    (
        RecordSender {
            tx: tx.clone(),
            drops: Arc::clone(&drops),
            backlog: backlog.clone(),
        },
        RecordReceiver {
            rx,
            control_tx: tx,
            drops,
            capacity,
            backlog,
        },
    )
}

impl RecordSender {
    /// Enqueues a record without blocking or allocating. When the queue is full or the
    /// recorder has ended, the record is dropped and counted (see [`RecordSender::drops`]).
    ///
    /// Real-time safe: called once or a few times per tick from the control thread.
    pub fn try_send(&self, record: Record) -> Result<(), SendError> {
        // Counted before the send, so the receiver never takes a record not yet counted.
        self.backlog.0.fetch_add(1, Ordering::AcqRel);
        match self.tx.try_send(Envelope::Record(record)) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(_)) => {
                self.backlog.taken();
                self.drops.fetch_add(1, Ordering::Relaxed);
                Err(SendError::Full)
            }
            Err(TrySendError::Disconnected(_)) => {
                self.backlog.taken();
                self.drops.fetch_add(1, Ordering::Relaxed);
                Err(SendError::Disconnected)
            }
        }
    }

    /// Records dropped so far by every sender of this queue. The control thread copies it into
    /// the next [`TickRecord::queue_drops`].
    pub fn drops(&self) -> u64 {
        self.drops.load(Ordering::Relaxed)
    }
}

impl RecordReceiver {
    /// Records dropped so far by the senders.
    pub fn drops(&self) -> u64 {
        self.drops.load(Ordering::Relaxed)
    }

    /// The queue's capacity in records.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Takes the next record if one is waiting (for consumers other than the recorder).
    pub fn try_recv(&self) -> Option<Record> {
        loop {
            match self.rx.try_recv() {
                Ok(Envelope::Record(r)) => {
                    self.backlog.taken();
                    return Some(r);
                }
                Ok(_) => continue,
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => return None,
            }
        }
    }

    /// Waits up to `timeout` for the next record (for consumers other than the recorder).
    pub fn recv_timeout(&self, timeout: Duration) -> Option<Record> {
        match self.rx.recv_timeout(timeout) {
            Ok(Envelope::Record(r)) => {
                self.backlog.taken();
                Some(r)
            }
            Ok(_) => self.try_recv(),
            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tick(cycle: u64) -> Record {
        Record::Tick(TickRecord {
            cycle,
            ..TickRecord::default()
        })
    }

    #[test]
    fn full_queue_drops_and_counts() {
        let (tx, rx) = queue(3);
        for c in 0..3 {
            assert_eq!(tx.try_send(tick(c)), Ok(()));
        }
        assert_eq!(tx.try_send(tick(3)), Err(SendError::Full));
        assert_eq!(tx.try_send(tick(4)), Err(SendError::Full));
        assert_eq!(tx.drops(), 2);
        assert_eq!(rx.drops(), 2);
        // FIFO, and the dropped ones are gone.
        let got: Vec<u64> = std::iter::from_fn(|| rx.try_recv())
            .map(|r| match r {
                Record::Tick(t) => t.cycle,
                Record::Event(_) => u64::MAX,
            })
            .collect();
        assert_eq!(got, vec![0, 1, 2]);
        // Room again.
        assert_eq!(tx.try_send(tick(5)), Ok(()));
        assert_eq!(tx.drops(), 2);
    }

    #[test]
    fn closed_queue_counts_drops() {
        let (tx, rx) = queue(2);
        drop(rx);
        assert_eq!(tx.try_send(tick(0)), Err(SendError::Disconnected));
        assert_eq!(tx.drops(), 1);
    }

    #[test]
    fn zero_capacity_is_one() {
        let (tx, rx) = queue(0);
        assert_eq!(rx.capacity(), 1);
        assert_eq!(tx.try_send(tick(0)), Ok(()));
        assert_eq!(tx.try_send(tick(1)), Err(SendError::Full));
    }
}
