//! One direction of a simulated UART line on rig time: bytes handed to the line at `t`
//! start on the wire when the line is free and arrive one character time (10 bits, 8N1)
//! apart, so a frame is received when its last byte is — as on the real port. The lock-step
//! sensors (the mock rig's `lockstep` module) carry sbgECom and Modbus RTU bytes over these between an
//! emulated device and the real decoders, with no pseudo-terminal and no wall clock.
//!
//! Each [`SerialLine::send`] is one segment (a frame, or a garbage burst) delivered whole,
//! stamped with the arrival time of its last byte. The buffers are sized once; a send that
//! does not fit is dropped and counted, as a UART overruns, so the line never allocates.

use std::collections::VecDeque;

/// Bits on the wire per byte: start, 8 data, stop (8N1).
pub const BITS_PER_BYTE: u64 = 10;

/// Counters of one line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LineStats {
    /// Segments delivered to the receiver.
    pub segments_delivered: u64,
    /// Bytes delivered.
    pub bytes_delivered: u64,
    /// Bytes dropped: the buffer was full, or the line was cut with bytes on it.
    pub bytes_dropped: u64,
}

/// A one-way serial line at a fixed baud rate, on rig time (ns).
#[derive(Debug)]
pub struct SerialLine {
    baud_rate: u64,
    bytes: VecDeque<u8>,
    /// (arrival of the segment's last byte, ns; its length).
    segments: VecDeque<(u64, usize)>,
    /// When the line is free for the next byte, ns.
    free_at_ns: u64,
    stats: LineStats,
}

impl SerialLine {
    /// A line at `baud_rate` bit/s (at least 1) holding up to `capacity_bytes` in flight.
    pub fn new(baud_rate: u32, capacity_bytes: usize) -> Self {
        Self {
            baud_rate: u64::from(baud_rate.max(1)),
            bytes: VecDeque::with_capacity(capacity_bytes),
            segments: VecDeque::with_capacity(capacity_bytes / 4 + 1),
            free_at_ns: 0,
            stats: LineStats::default(),
        }
    }

    /// Wire time of `len` bytes, ns.
    pub fn wire_time_ns(&self, len: usize) -> u64 {
        (len as u64 * BITS_PER_BYTE * 1_000_000_000).div_ceil(self.baud_rate)
    }

    /// Puts `bytes` on the line at `t_ns`; returns the arrival time of the last byte, or
    /// `None` if they did not fit (dropped, counted) or are empty.
    pub fn send(&mut self, t_ns: u64, bytes: &[u8]) -> Option<u64> {
        if bytes.is_empty() {
            return None;
        }
        let room = self.bytes.capacity() - self.bytes.len();
        if bytes.len() > room || self.segments.len() == self.segments.capacity() {
            self.stats.bytes_dropped += bytes.len() as u64;
            return None;
        }
        let start = t_ns.max(self.free_at_ns);
        let end = start + self.wire_time_ns(bytes.len());
        self.free_at_ns = end;
        self.bytes.extend(bytes);
        self.segments.push_back((end, bytes.len()));
        Some(end)
    }

    /// Arrival time of the oldest segment not yet delivered.
    pub fn next_arrival_ns(&self) -> Option<u64> {
        self.segments.front().map(|(t, _)| *t)
    }

    /// Delivers every segment arrived by `now_ns`, oldest first, as `(bytes, arrival_ns)`;
    /// a segment may come in two slices of the same arrival time (ring buffer wrap).
    pub fn deliver(&mut self, now_ns: u64, mut on_bytes: impl FnMut(&[u8], u64)) {
        while let Some(&(at, len)) = self.segments.front() {
            if at > now_ns {
                break;
            }
            self.segments.pop_front();
            let (a, b) = self.bytes.as_slices();
            let first = len.min(a.len());
            on_bytes(&a[..first], at);
            if len > first {
                on_bytes(&b[..len - first], at);
            }
            self.bytes.drain(..len);
            self.stats.segments_delivered += 1;
            self.stats.bytes_delivered += len as u64;
        }
    }

    /// Cuts the line: every byte on it is lost (an unplugged adapter).
    pub fn cut(&mut self) {
        self.stats.bytes_dropped += self.bytes.len() as u64;
        self.bytes.clear();
        self.segments.clear();
    }

    /// Counters so far.
    pub fn stats(&self) -> LineStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_arrives_when_its_last_byte_has_crossed_the_wire() {
        // 115200 bit/s: 86.81 µs a byte; 8 bytes take 694.5 µs.
        let mut line = SerialLine::new(115_200, 256);
        let end = line.send(1_000_000, &[1; 8]).unwrap();
        assert_eq!(end, 1_000_000 + 694_445);
        let mut got = Vec::new();
        line.deliver(end - 1, |b, t| got.push((b.to_vec(), t)));
        assert!(got.is_empty(), "not before the last byte");
        line.deliver(end, |b, t| got.push((b.to_vec(), t)));
        assert_eq!(got, vec![(vec![1; 8], end)]);
    }

    #[test]
    fn back_to_back_sends_queue_behind_each_other() {
        let mut line = SerialLine::new(230_400, 256);
        let a = line.send(0, &[1; 40]).unwrap();
        let b = line.send(0, &[2; 40]).unwrap();
        assert_eq!(b - a, line.wire_time_ns(40));
        // A send after the line went idle starts at its own time.
        let c = line.send(b + 5_000_000, &[3; 1]).unwrap();
        assert_eq!(c, b + 5_000_000 + line.wire_time_ns(1));
    }

    #[test]
    fn a_full_line_drops_and_counts_and_a_cut_loses_what_is_in_flight() {
        let mut line = SerialLine::new(9_600, 16);
        assert!(line.send(0, &[0; 10]).is_some());
        assert!(line.send(0, &[0; 10]).is_none());
        assert_eq!(line.stats().bytes_dropped, 10);
        line.cut();
        assert_eq!(line.stats().bytes_dropped, 20);
        let mut n = 0;
        line.deliver(u64::MAX, |b, _| n += b.len());
        assert_eq!(n, 0);
    }

    #[test]
    fn a_segment_split_by_the_ring_buffer_is_delivered_whole() {
        let mut line = SerialLine::new(1_000_000, 16);
        for round in 0..5u8 {
            let bytes = [round; 7];
            let end = line.send(u64::from(round) * 1_000_000, &bytes).unwrap();
            let mut got = Vec::new();
            line.deliver(end, |b, _| got.extend_from_slice(b));
            assert_eq!(got, bytes);
        }
    }
}
