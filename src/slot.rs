//! Latest-value slots: how a sensor reader (a tokio task) hands its newest sample to the
//! control thread, which must never block, never allocate and never touch tokio.
//!
//! A slot holds one small `Copy` sample as `N` 64-bit words ([`SlotValue`]) behind a
//! sequence lock built only from atomics, so there is no `unsafe` and no lock:
//!
//! * The single [`SlotWriter`] (not `Clone`) bumps the sequence word to odd, stores the
//!   words, and bumps it to even again. A write never waits for readers.
//! * A [`SlotReader`] (cheap to clone, `Sync`) reads the sequence, the words and the
//!   sequence again; if a write overlapped, it retries, at most [`MAX_READ_ATTEMPTS`] times,
//!   then reports [`SlotBusy`] instead of spinning on. With a writer that publishes every
//!   few milliseconds and takes nanoseconds per write, a retry is rare and a busy result
//!   practically never happens; the control thread treats it like "no new sample this tick".
//!
//! Every write is stamped with a sequence number (1 for the first write, +1 per write) and
//! with the writer's time in nanoseconds, taken as a parameter so the caller decides which
//! clock that is (the rig's injected clock). The reader gets both with the value
//! ([`Stamped`]), so the supervisor can judge freshness and notice missed samples.
//!
//! Memory ordering follows the fence-based seqlock of H.-J. Boehm ("Can seqlocks get along
//! with programming language memory models?", 2012): relaxed data accesses bracketed by a
//! release fence after the odd sequence store (writer) and an acquire fence before the
//! second sequence load (reader). All accesses are atomic, so a torn read is detected, not
//! undefined.
//!
//! ```
//! use rigd::slot::slot;
//!
//! let (mut writer, reader) = slot::<f64, 1>();
//! assert_eq!(reader.read().unwrap(), None);
//! writer.write(0.25, 1_000);
//! let s = reader.read().unwrap().unwrap();
//! assert_eq!((s.value, s.seq, s.written_ns), (0.25, 1, 1_000));
//! ```

use std::fmt;
use std::hint::spin_loop;
use std::marker::PhantomData;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering, fence};

/// How often a read retries when a write overlapped it before giving up with [`SlotBusy`].
pub const MAX_READ_ATTEMPTS: u32 = 64;

/// A sample that a slot can carry: converts to and from `N` 64-bit words without loss.
///
/// `from_words(&v.to_words())` must give back `v` (floats via `to_bits`/`from_bits`).
/// `from_words` must accept any words, because it is only ever fed words written by
/// `to_words` of the same type, but should not panic on others either.
pub trait SlotValue<const N: usize>: Copy {
    /// The sample as words.
    fn to_words(&self) -> [u64; N];
    /// The sample back from its words.
    fn from_words(words: &[u64; N]) -> Self;
}

impl SlotValue<1> for f64 {
    fn to_words(&self) -> [u64; 1] {
        [self.to_bits()]
    }
    fn from_words(words: &[u64; 1]) -> Self {
        f64::from_bits(words[0])
    }
}

impl SlotValue<1> for u64 {
    fn to_words(&self) -> [u64; 1] {
        [*self]
    }
    fn from_words(words: &[u64; 1]) -> Self {
        words[0]
    }
}

impl<const N: usize> SlotValue<N> for [u64; N] {
    fn to_words(&self) -> [u64; N] {
        *self
    }
    fn from_words(words: &[u64; N]) -> Self {
        *words
    }
}

/// A value read from a slot, with the stamp of the write that produced it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamped<T> {
    /// The sample.
    pub value: T,
    /// Sequence number of the write: 1 for the first, +1 for each later write. A jump of
    /// more than one between two reads means samples were overwritten unread.
    pub seq: u64,
    /// Time the writer gave with the write, ns (the rig clock).
    pub written_ns: u64,
}

/// A read gave up because writes kept overlapping it ([`MAX_READ_ATTEMPTS`] times).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("latest-value slot busy: {MAX_READ_ATTEMPTS} reads overlapped a write")]
pub struct SlotBusy;

struct Shared<const N: usize> {
    /// 2 × writes, +1 while a write is in progress.
    seq: AtomicU64,
    written_ns: AtomicU64,
    words: [AtomicU64; N],
    writer_dropped: AtomicBool,
}

/// The writing end of a slot; there is exactly one, owned by the producing task.
pub struct SlotWriter<T, const N: usize> {
    shared: Arc<Shared<N>>,
    /// Local copy of the sequence word (only this writer changes it).
    seq_raw: u64,
    _value: PhantomData<fn(T)>,
}

/// A reading end of a slot; clone it for every consumer. Reads never block.
pub struct SlotReader<T, const N: usize> {
    shared: Arc<Shared<N>>,
    _value: PhantomData<fn() -> T>,
}

impl<T, const N: usize> Clone for SlotReader<T, N> {
    fn clone(&self) -> Self {
        Self {
            shared: Arc::clone(&self.shared),
            _value: PhantomData,
        }
    }
}

impl<T, const N: usize> fmt::Debug for SlotWriter<T, N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SlotWriter")
            .field("writes", &(self.seq_raw / 2))
            .finish()
    }
}

impl<T, const N: usize> fmt::Debug for SlotReader<T, N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SlotReader")
            .field("writes", &(self.shared.seq.load(Ordering::Relaxed) / 2))
            .finish()
    }
}

/// A new empty slot: its writer and a first reader.
pub fn slot<T: SlotValue<N>, const N: usize>() -> (SlotWriter<T, N>, SlotReader<T, N>) {
    let shared = Arc::new(Shared {
        seq: AtomicU64::new(0),
        written_ns: AtomicU64::new(0),
        words: std::array::from_fn(|_| AtomicU64::new(0)),
        writer_dropped: AtomicBool::new(false),
    });
    (
        SlotWriter {
            shared: Arc::clone(&shared),
            seq_raw: 0,
            _value: PhantomData,
        },
        SlotReader {
            shared,
            _value: PhantomData,
        },
    )
}

impl<T: SlotValue<N>, const N: usize> SlotWriter<T, N> {
    /// Publishes `value`, stamped with `now_ns`, and returns its sequence number.
    /// Wait-free; allocation-free.
    pub fn write(&mut self, value: T, now_ns: u64) -> u64 {
        let words = value.to_words();
        let s = &*self.shared;
        s.seq.store(self.seq_raw.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        for (slot, w) in s.words.iter().zip(words) {
            slot.store(w, Ordering::Relaxed);
        }
        s.written_ns.store(now_ns, Ordering::Relaxed);
        self.seq_raw = self.seq_raw.wrapping_add(2);
        s.seq.store(self.seq_raw, Ordering::Release);
        self.seq_raw / 2
    }

    /// Writes so far.
    pub fn writes(&self) -> u64 {
        self.seq_raw / 2
    }

    /// Another reader of this slot.
    pub fn reader(&self) -> SlotReader<T, N> {
        SlotReader {
            shared: Arc::clone(&self.shared),
            _value: PhantomData,
        }
    }
}

impl<T, const N: usize> Drop for SlotWriter<T, N> {
    fn drop(&mut self) {
        self.shared.writer_dropped.store(true, Ordering::Release);
    }
}

impl<T: SlotValue<N>, const N: usize> SlotReader<T, N> {
    /// The latest value with its stamp; `Ok(None)` before the first write. Never blocks;
    /// allocation-free.
    pub fn read(&self) -> Result<Option<Stamped<T>>, SlotBusy> {
        let s = &*self.shared;
        for _ in 0..MAX_READ_ATTEMPTS {
            let before = s.seq.load(Ordering::Acquire);
            if before & 1 == 1 {
                spin_loop();
                continue;
            }
            if before == 0 {
                return Ok(None);
            }
            let mut words = [0u64; N];
            for (w, slot) in words.iter_mut().zip(&s.words) {
                *w = slot.load(Ordering::Relaxed);
            }
            let written_ns = s.written_ns.load(Ordering::Relaxed);
            fence(Ordering::Acquire);
            if s.seq.load(Ordering::Relaxed) == before {
                return Ok(Some(Stamped {
                    value: T::from_words(&words),
                    seq: before / 2,
                    written_ns,
                }));
            }
            spin_loop();
        }
        Err(SlotBusy)
    }

    /// [`read`](Self::read) for readers that may wait (status queries, tools, tests — never
    /// the control tick): retries a busy read, yielding the thread, until the writer has
    /// finished. A writer preempted mid-write makes every read busy until it runs again, so
    /// this waits as long as the scheduler keeps the writer off the CPU.
    pub fn read_waiting(&self) -> Option<Stamped<T>> {
        loop {
            match self.read() {
                Ok(v) => return v,
                Err(SlotBusy) => std::thread::yield_now(),
            }
        }
    }

    /// The latest value only if its sequence number is above `seen_seq` (pass the `seq` of
    /// the last value used; 0 before any).
    pub fn read_newer(&self, seen_seq: u64) -> Result<Option<Stamped<T>>, SlotBusy> {
        if self.writes() <= seen_seq {
            return Ok(None);
        }
        Ok(self.read()?.filter(|s| s.seq > seen_seq))
    }

    /// Writes completed so far (the sequence number of the latest value).
    pub fn writes(&self) -> u64 {
        self.shared.seq.load(Ordering::Acquire) / 2
    }

    /// Whether the writer is gone (its task ended): no new value will come.
    pub fn writer_dropped(&self) -> bool {
        self.shared.writer_dropped.load(Ordering::Acquire)
    }
}

/// Packs booleans into one word, bit `i` for `flags[i]` (for [`SlotValue`] impls).
pub fn pack_flags<const K: usize>(flags: [bool; K]) -> u64 {
    flags
        .iter()
        .enumerate()
        .fold(0, |w, (i, &f)| w | (u64::from(f) << i))
}

/// Unpacks [`pack_flags`].
pub fn unpack_flags<const K: usize>(word: u64) -> [bool; K] {
    std::array::from_fn(|i| word >> i & 1 == 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, Copy, PartialEq)]
    struct Sample {
        a: f64,
        b: f64,
        n: u32,
        ok: bool,
    }

    impl SlotValue<3> for Sample {
        fn to_words(&self) -> [u64; 3] {
            [
                self.a.to_bits(),
                self.b.to_bits(),
                u64::from(self.n) | u64::from(self.ok) << 32,
            ]
        }
        fn from_words(w: &[u64; 3]) -> Self {
            Self {
                a: f64::from_bits(w[0]),
                b: f64::from_bits(w[1]),
                n: w[2] as u32,
                ok: w[2] >> 32 & 1 == 1,
            }
        }
    }

    #[test]
    fn empty_then_latest_with_sequence_and_time() {
        let (mut w, r) = slot::<Sample, 3>();
        assert_eq!(r.read(), Ok(None));
        assert_eq!(r.writes(), 0);
        let s1 = Sample {
            a: -0.0,
            b: f64::NAN,
            n: 7,
            ok: true,
        };
        assert_eq!(w.write(s1, 10), 1);
        let s2 = Sample {
            a: 1.5,
            b: -2.25,
            n: u32::MAX,
            ok: false,
        };
        assert_eq!(w.write(s2, 20), 2);
        let got = r.read().unwrap().unwrap();
        assert_eq!(got.value, s2);
        assert_eq!((got.seq, got.written_ns), (2, 20));
        assert_eq!(r.read_newer(2), Ok(None));
        assert_eq!(r.read_newer(1).unwrap().unwrap().seq, 2);
        // NaN and signed zero survive the word round trip bit for bit.
        let back = Sample::from_words(&s1.to_words());
        assert!(back.b.is_nan() && back.a.is_sign_negative());
    }

    #[test]
    fn clones_see_the_same_value_and_writer_drop_is_visible() {
        let (mut w, r) = slot::<u64, 1>();
        let r2 = r.clone();
        let r3 = w.reader();
        w.write(42, 5);
        for r in [&r, &r2, &r3] {
            assert_eq!(r.read().unwrap().unwrap().value, 42);
            assert!(!r.writer_dropped());
        }
        drop(w);
        assert!(r.writer_dropped());
        assert_eq!(r2.read().unwrap().unwrap().value, 42);
    }

    #[test]
    fn flags_round_trip() {
        let f = [true, false, true, true, false];
        assert_eq!(pack_flags(f), 0b01101);
        assert_eq!(unpack_flags::<5>(pack_flags(f)), f);
    }

    /// Two threads: the writer publishes samples whose words are all derived from one
    /// counter; the reader must only ever see consistent sets whose counter equals the
    /// sequence number, with sequence numbers that never go backwards.
    #[test]
    fn concurrent_reader_never_sees_a_torn_sample() {
        const WRITES: u64 = 300_000;
        const WORDS: usize = 8;
        fn sample(k: u64) -> [u64; WORDS] {
            std::array::from_fn(|i| {
                k.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    .rotate_left(i as u32 * 7)
                    ^ i as u64
            })
        }
        // The writer never pauses except at every 1000th write, where it waits until the
        // reader has seen that sample: reads are then spread over the whole run however the
        // two threads are scheduled, without a timing bound in the test.
        const HANDSHAKE_EVERY: u64 = 1000;
        let reader_seen = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
        let (mut w, r) = slot::<[u64; WORDS], WORDS>();
        let writer = {
            let reader_seen = reader_seen.clone();
            std::thread::Builder::new()
                .name("slot-writer".into())
                .spawn(move || {
                    for k in 1..=WRITES {
                        w.write(sample(k), k * 3);
                        if k % HANDSHAKE_EVERY == 0 {
                            while reader_seen.load(std::sync::atomic::Ordering::Acquire) < k {
                                std::thread::yield_now();
                            }
                        }
                    }
                })
                .unwrap()
        };
        let mut last_seq = 0;
        let mut reads = 0u64;
        while !r.writer_dropped() || last_seq < WRITES {
            // Busy (a write in progress) or empty: the caller retries, as here.
            if let Ok(Some(s)) = r.read() {
                assert_eq!(s.value, sample(s.seq), "torn sample at seq {}", s.seq);
                assert_eq!(s.written_ns, s.seq * 3, "time stamp from another write");
                assert!(s.seq >= last_seq, "sequence went backwards");
                last_seq = s.seq;
                reads += 1;
                reader_seen.store(last_seq, std::sync::atomic::Ordering::Release);
            }
        }
        writer.join().unwrap();
        assert_eq!(last_seq, WRITES);
        assert!(
            reads >= WRITES / HANDSHAKE_EVERY,
            "reader made only {reads} reads"
        );
    }
}
