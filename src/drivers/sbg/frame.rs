//! Streaming sbgECom frame decoder (doc sections 1, 3 and 10).
//!
//! Bytes are pushed in chunks of any size into a fixed 8 KiB buffer (allocated once, never
//! grown); frames are pulled out with [`Decoder::next_frame`] or [`Decoder::next_log`],
//! which borrow from that buffer, so the steady-state path allocates nothing and is safe
//! to run in the IMU reader at 200 Hz.
//!
//! Resynchronisation follows sbgECom 3.x–5.x: a candidate is believed only after its LENGTH
//! bound, ETX and CRC (and, for extended frames, LENGTH ≥ 5 and PAGE_IDX < NR_PAGES) all
//! check; on any failure only the first sync byte is dropped and the search restarts at the
//! next byte, so a truncated frame never swallows the good frames behind it. A trailing
//! `FF` is kept across pushes. Every decision depends only on the bytes, never on where
//! the chunks were split, so any split of a stream gives the same frames and, once the
//! whole stream is pushed, the same counters. No per-message plausibility bound is applied
//! (forward compatibility): a false sync with a large LENGTH only delays the frames behind
//! it until LENGTH + 9 bytes have arrived, or until [`Decoder::finish`].
//!
//! Extended (multi-page) frames are framed and verified and reported with their
//! [`PageHeader`]; they are not reassembled (the rig only consumes output logs, which never
//! use them).

use serde::Serialize;

use super::crc::crc16;
use super::logs::{Log, LogError};

/// First sync byte.
pub const SYNC1: u8 = 0xFF;
/// Second sync byte.
pub const SYNC2: u8 = 0x5A;
/// End-of-frame byte.
pub const ETX: u8 = 0x33;
/// SYNC1, SYNC2, MSG, CLASS, LENGTH.
pub const HEADER_LEN: usize = 6;
/// Header, CRC and ETX: frame size = LENGTH + 9.
pub const FRAME_OVERHEAD: usize = 9;
/// Largest LENGTH accepted.
pub const MAX_PAYLOAD_LEN: usize = 4086;
/// Largest frame, 4095 bytes.
pub const MAX_FRAME_LEN: usize = MAX_PAYLOAD_LEN + FRAME_OVERHEAD;
/// CLASS bit 7 marks an extended frame.
pub const EXTENDED_CLASS_FLAG: u8 = 0x80;
/// TX_ID, PAGE_IDX, NR_PAGES at the start of an extended frame's DATA.
pub const PAGE_HEADER_LEN: usize = 5;
/// Largest page data in an extended frame (4081 bytes).
pub const MAX_PAGE_DATA_LEN: usize = MAX_PAYLOAD_LEN - PAGE_HEADER_LEN;
/// Capacity of the decoder's buffer: two largest frames fit, and after draining at most
/// one incomplete candidate (< 4095 bytes) remains, so a push always makes progress.
pub const BUFFER_LEN: usize = 8192;

/// The page header of a verified extended frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PageHeader {
    /// Transfer id (low 4 bits used; the upper nibble is reserved and kept as received).
    pub tx_id: u8,
    /// Zero-based page index, < `nr_pages`.
    pub page_idx: u16,
    /// Number of pages of the transfer, ≥ 1.
    pub nr_pages: u16,
}

/// A verified frame, borrowed from the decoder's buffer until the next call on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRef<'a> {
    /// MSG, the message id inside the class.
    pub msg_id: u8,
    /// CLASS without the extended flag (bit 7).
    pub class: u8,
    /// Page header for extended frames, `None` for standard ones.
    pub page: Option<PageHeader>,
    /// DATA of a standard frame; the page data (after the 5-byte page header) of an
    /// extended one.
    pub payload: &'a [u8],
    /// The whole frame, `FF 5A` through ETX.
    pub bytes: &'a [u8],
}

impl FrameRef<'_> {
    /// Whether this is an extended (multi-page) frame.
    pub fn is_extended(&self) -> bool {
        self.page.is_some()
    }

    /// CLASS as on the wire (with bit 7 for extended frames).
    pub fn raw_class(&self) -> u8 {
        if self.is_extended() {
            self.class | EXTENDED_CLASS_FLAG
        } else {
            self.class
        }
    }
}

/// Link-health counters, as telemetry. All are totals since creation (or [`Decoder::reset`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Counters {
    /// Bytes taken into the buffer.
    pub bytes_received: u64,
    /// Frames that passed every check (standard and extended).
    pub frames_accepted: u64,
    /// Of those, extended (multi-page) frames.
    pub extended_frames: u64,
    /// Candidates refused: CRC mismatch.
    pub crc_errors: u64,
    /// Candidates refused: no ETX (0x33) at LENGTH + 8.
    pub bad_end_bytes: u64,
    /// Candidates refused: LENGTH > 4086, or an extended frame with LENGTH < 5.
    pub bad_lengths: u64,
    /// Candidates refused: extended frame with PAGE_IDX ≥ NR_PAGES.
    pub bad_pages: u64,
    /// Candidates refused because the stream ended before they were complete
    /// ([`Decoder::finish`]).
    pub truncated_frames: u64,
    /// Bytes dropped as garbage (not part of any accepted frame).
    pub bytes_discarded: u64,
    /// Losses of sync: runs of discarded bytes between accepted frames (garbage before the
    /// first frame counts as one).
    pub resyncs: u64,
    /// Valid standard frames whose class/id the log layer does not decode (ignored);
    /// counted by [`Decoder::next_log`].
    pub unknown_messages: u64,
    /// Valid frames whose payload the log layer refused (too short); counted by
    /// [`Decoder::next_log`].
    pub log_rejections: u64,
}

impl Counters {
    /// All refused candidates, whatever the cause.
    pub fn rejected_candidates(&self) -> u64 {
        self.crc_errors
            + self.bad_end_bytes
            + self.bad_lengths
            + self.bad_pages
            + self.truncated_frames
    }
}

/// Where a verified frame sits in the buffer.
#[derive(Debug, Clone, Copy)]
struct Found {
    pos: usize,
    payload_len: usize,
    msg_id: u8,
    class: u8,
    page: Option<PageHeader>,
}

/// Streaming frame decoder with a bounded buffer; see the module docs.
#[derive(Debug, Clone)]
pub struct Decoder {
    buf: Box<[u8]>,
    /// First unconsumed byte.
    start: usize,
    /// One past the last received byte.
    end: usize,
    /// Set by `finish`: incomplete candidates are refused instead of awaited.
    at_eof: bool,
    /// Inside a run of discarded bytes (for `resyncs`).
    discarding: bool,
    counters: Counters,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

/// Position of the first `FF 5A` pair.
fn find_sync(b: &[u8]) -> Option<usize> {
    let mut from = 0;
    while let Some(off) = b.get(from..)?.iter().position(|&x| x == SYNC1) {
        let i = from + off;
        match b.get(i + 1) {
            Some(&SYNC2) => return Some(i),
            Some(_) => from = i + 1,
            None => return None,
        }
    }
    None
}

fn u16_le(b: &[u8], off: usize) -> u16 {
    match b.get(off..off + 2) {
        Some(&[lo, hi]) => u16::from_le_bytes([lo, hi]),
        _ => 0,
    }
}

/// Outcome of examining the candidate at the buffer start.
enum Candidate {
    Frame(Found),
    /// Needs more bytes (only when not at end of stream).
    Incomplete,
    /// Refused; the counter has been bumped.
    Rejected,
}

impl Decoder {
    /// A decoder with an empty 8 KiB buffer (the only allocation it ever makes).
    pub fn new() -> Self {
        Self {
            buf: vec![0u8; BUFFER_LEN].into_boxed_slice(),
            start: 0,
            end: 0,
            at_eof: false,
            discarding: false,
            counters: Counters::default(),
        }
    }

    /// The counters so far.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// Bytes received but not yet consumed (an incomplete candidate or a trailing `FF`).
    pub fn buffered_len(&self) -> usize {
        self.end - self.start
    }

    /// Empties the buffer and zeroes the counters.
    pub fn reset(&mut self) {
        self.start = 0;
        self.end = 0;
        self.at_eof = false;
        self.discarding = false;
        self.counters = Counters::default();
    }

    /// Moves the unconsumed bytes to the buffer start.
    fn compact(&mut self) {
        if self.start > 0 {
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
    }

    /// Copies as many of `bytes` as fit into the buffer and returns that count. After
    /// [`Self::next_frame`] has returned `None`, at least 4097 bytes fit; [`Self::feed`]
    /// does the loop for input of any size.
    pub fn push(&mut self, bytes: &[u8]) -> usize {
        self.at_eof = false;
        if self.buf.len() - self.end < bytes.len() {
            self.compact();
        }
        let n = bytes.len().min(self.buf.len() - self.end);
        self.buf[self.end..self.end + n].copy_from_slice(&bytes[..n]);
        self.end += n;
        self.counters.bytes_received += n as u64;
        n
    }

    /// The free part of the buffer, to read a port straight into (no copy); follow with
    /// [`Self::commit`].
    pub fn spare_capacity_mut(&mut self) -> &mut [u8] {
        self.compact();
        &mut self.buf[self.end..]
    }

    /// Declares `n` bytes written into [`Self::spare_capacity_mut`] (clamped to its size).
    pub fn commit(&mut self, n: usize) {
        let n = n.min(self.buf.len() - self.end);
        self.at_eof = false;
        self.end += n;
        self.counters.bytes_received += n as u64;
    }

    /// Declares the end of the stream (e.g. end of a capture file): candidates still
    /// incomplete are refused (`truncated_frames`) and searched inside, so frames hidden
    /// behind a false sync near the end are still found. Drain with [`Self::next_frame`]
    /// or [`Self::next_log`]; a later push starts a new stream segment.
    pub fn finish(&mut self) {
        self.at_eof = true;
    }

    /// Drops `n` bytes at the buffer start as garbage.
    fn discard(&mut self, n: usize) {
        if n == 0 {
            return;
        }
        self.start += n;
        self.counters.bytes_discarded += n as u64;
        if !self.discarding {
            self.discarding = true;
            self.counters.resyncs += 1;
        }
    }

    /// Examines the candidate starting with `FF 5A` at the buffer start.
    fn examine(&mut self) -> Candidate {
        let avail = &self.buf[self.start..self.end];
        let incomplete = |c: &mut Counters, eof: bool| {
            if eof {
                c.truncated_frames += 1;
                Candidate::Rejected
            } else {
                Candidate::Incomplete
            }
        };
        if avail.len() < HEADER_LEN {
            return incomplete(&mut self.counters, self.at_eof);
        }
        let msg_id = avail[2];
        let raw_class = avail[3];
        let payload_len = usize::from(u16_le(avail, 4));
        let extended = raw_class & EXTENDED_CLASS_FLAG != 0;
        if payload_len > MAX_PAYLOAD_LEN || (extended && payload_len < PAGE_HEADER_LEN) {
            self.counters.bad_lengths += 1;
            return Candidate::Rejected;
        }
        let total = payload_len + FRAME_OVERHEAD;
        let Some(frame) = avail.get(..total) else {
            return incomplete(&mut self.counters, self.at_eof);
        };
        if frame[total - 1] != ETX {
            self.counters.bad_end_bytes += 1;
            return Candidate::Rejected;
        }
        let covered_end = HEADER_LEN + payload_len;
        if crc16(&frame[2..covered_end]) != u16_le(frame, covered_end) {
            self.counters.crc_errors += 1;
            return Candidate::Rejected;
        }
        let page = if extended {
            let page = PageHeader {
                tx_id: frame[6],
                page_idx: u16_le(frame, 7),
                nr_pages: u16_le(frame, 9),
            };
            if page.page_idx >= page.nr_pages {
                self.counters.bad_pages += 1;
                return Candidate::Rejected;
            }
            Some(page)
        } else {
            None
        };
        Candidate::Frame(Found {
            pos: self.start,
            payload_len,
            msg_id,
            class: raw_class & !EXTENDED_CLASS_FLAG,
            page,
        })
    }

    /// Finds the next verified frame, consuming it; `None` when more bytes are needed.
    fn scan(&mut self) -> Option<Found> {
        loop {
            let avail = &self.buf[self.start..self.end];
            let Some(sync) = find_sync(avail) else {
                // Keep a trailing FF: it may be the first half of a split sync.
                let keep = usize::from(!self.at_eof && avail.last() == Some(&SYNC1));
                self.discard(avail.len() - keep);
                return None;
            };
            self.discard(sync);
            match self.examine() {
                Candidate::Frame(found) => {
                    self.start += found.payload_len + FRAME_OVERHEAD;
                    self.discarding = false;
                    self.counters.frames_accepted += 1;
                    if found.page.is_some() {
                        self.counters.extended_frames += 1;
                    }
                    return Some(found);
                }
                Candidate::Incomplete => return None,
                // Drop only the sync byte and search inside the refused candidate.
                Candidate::Rejected => self.discard(1),
            }
        }
    }

    fn frame_at(&self, f: &Found) -> FrameRef<'_> {
        let total = f.payload_len + FRAME_OVERHEAD;
        let bytes = &self.buf[f.pos..f.pos + total];
        let data = &bytes[HEADER_LEN..HEADER_LEN + f.payload_len];
        let payload = if f.page.is_some() {
            &data[PAGE_HEADER_LEN..]
        } else {
            data
        };
        FrameRef {
            msg_id: f.msg_id,
            class: f.class,
            page: f.page,
            payload,
            bytes,
        }
    }

    /// The next verified frame (any class, standard or extended), or `None` when more
    /// bytes are needed. Does not touch the log-layer counters.
    pub fn next_frame(&mut self) -> Option<FrameRef<'_>> {
        let found = self.scan()?;
        Some(self.frame_at(&found))
    }

    /// The next log of a kind this decoder understands: `Ok` for a decoded log, `Err` for
    /// a valid frame whose payload the log layer refused (counted in `log_rejections`).
    /// Frames of other classes/ids are skipped and counted in `unknown_messages`; extended
    /// frames are skipped (already counted in `extended_frames`).
    pub fn next_log(&mut self) -> Option<Result<Log, LogError>> {
        loop {
            let found = self.scan()?;
            let decoded = Log::from_frame(&self.frame_at(&found));
            match decoded {
                Some(Ok(log)) => return Some(Ok(log)),
                Some(Err(e)) => {
                    self.counters.log_rejections += 1;
                    return Some(Err(e));
                }
                None => {
                    if found.page.is_none() {
                        self.counters.unknown_messages += 1;
                    }
                }
            }
        }
    }

    /// Pushes all of `bytes` (any length), calling `on_frame` for each frame completed.
    pub fn feed(&mut self, mut bytes: &[u8], mut on_frame: impl FnMut(FrameRef<'_>)) {
        loop {
            let n = self.push(bytes);
            bytes = &bytes[n..];
            while let Some(f) = self.next_frame() {
                on_frame(f);
            }
            // After draining at least 4097 bytes are free, so `n` is 0 only when done.
            if bytes.is_empty() || n == 0 {
                break;
            }
        }
    }

    /// Pushes all of `bytes` (any length), calling `on_log` for each result of
    /// [`Self::next_log`].
    pub fn feed_logs(&mut self, mut bytes: &[u8], mut on_log: impl FnMut(Result<Log, LogError>)) {
        loop {
            let n = self.push(bytes);
            bytes = &bytes[n..];
            while let Some(l) = self.next_log() {
                on_log(l);
            }
            if bytes.is_empty() || n == 0 {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drivers::sbg::encode;

    #[test]
    fn finds_the_first_sync_pair_only() {
        assert_eq!(find_sync(&[]), None);
        assert_eq!(find_sync(&[0xFF]), None);
        assert_eq!(find_sync(&[0xFF, 0xFF, 0x5A]), Some(1));
        assert_eq!(
            find_sync(&[0x5A, 0xFF, 0x00, 0xFF, 0x5A, 0xFF, 0x5A]),
            Some(3)
        );
        assert_eq!(find_sync(&[0x00, 0x5A, 0xFF]), None);
    }

    #[test]
    fn finish_refuses_incomplete_candidates_and_empties_the_buffer() {
        let mut d = Decoder::new();
        // A 5-byte header fragment and a trailing FF.
        d.push(&[0xFF, 0x5A, 0x06, 0x00, 0x28, 0x00, 0x01, 0xFF]);
        assert!(d.next_frame().is_none());
        assert_eq!(d.buffered_len(), 8, "waits for the claimed 49 bytes");
        d.finish();
        assert!(d.next_frame().is_none());
        let c = d.counters();
        assert_eq!(
            (c.truncated_frames, c.bytes_discarded, c.resyncs),
            (1, 8, 1)
        );
        assert_eq!(d.buffered_len(), 0);
    }

    #[test]
    fn resyncs_count_runs_of_garbage_not_bytes() {
        let mut good = Vec::new();
        encode::frame(6, 0, &[0u8; 32], &mut good).unwrap();
        let mut d = Decoder::new();
        let stream = [&[1u8, 2, 3][..], &good, &good, &[4, 5], &good, &[6]].concat();
        let mut n = 0;
        d.feed(&stream, |_| n += 1);
        let c = d.counters();
        assert_eq!(n, 3);
        assert_eq!((c.resyncs, c.bytes_discarded, c.frames_accepted), (3, 6, 3));
        d.reset();
        assert_eq!(d.counters(), Counters::default());
    }
}
