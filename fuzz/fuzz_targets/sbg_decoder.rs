//! Arbitrary bytes, pushed in arbitrary chunks, through the sbgECom frame decoder and its
//! log layer. Checks that every yielded frame passes an independent (bitwise) CRC and
//! framing check, that the split does not change the output, that every byte is accounted
//! for after `finish`, and that `next_log` yields exactly the logs of those frames.
//!
//! Input layout: byte 0 = number of chunk sizes (1..=8), then two bytes per size (little
//! endian; bit 15 selects the read-into-spare-capacity path), then the stream.

#![no_main]

use libfuzzer_sys::fuzz_target;
use rigd::drivers::sbg::frame::{ETX, MAX_PAYLOAD_LEN, SYNC1, SYNC2};
use rigd::drivers::sbg::{Decoder, Log};

/// CRC-16/KERMIT straight from its definition (not the library's table).
fn crc_bitwise(bytes: &[u8]) -> u16 {
    let mut crc = 0u16;
    for &b in bytes {
        crc ^= u16::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0x8408
            } else {
                crc >> 1
            };
        }
    }
    crc
}

/// Checks a yielded frame the way an independent receiver would.
fn assert_frame_valid(bytes: &[u8]) {
    assert!(bytes.len() >= 9, "frame of {} bytes", bytes.len());
    assert_eq!(&bytes[..2], &[SYNC1, SYNC2]);
    let len = usize::from(u16::from_le_bytes([bytes[4], bytes[5]]));
    assert!(len <= MAX_PAYLOAD_LEN);
    assert_eq!(bytes.len(), len + 9);
    assert_eq!(bytes[len + 8], ETX);
    let crc = u16::from_le_bytes([bytes[6 + len], bytes[7 + len]]);
    assert_eq!(
        crc_bitwise(&bytes[2..6 + len]),
        crc,
        "CRC of a yielded frame"
    );
    if bytes[3] & 0x80 != 0 {
        assert!(len >= 5);
        let idx = u16::from_le_bytes([bytes[7], bytes[8]]);
        let nr = u16::from_le_bytes([bytes[9], bytes[10]]);
        assert!(idx < nr);
    }
}

/// One chunk's size and whether it goes through `spare_capacity_mut` + `commit`.
#[derive(Clone, Copy)]
struct Chunk {
    len: usize,
    in_place: bool,
}

fn split(data: &[u8]) -> (Vec<Chunk>, &[u8]) {
    let Some((&n, rest)) = data.split_first() else {
        return (
            vec![Chunk {
                len: usize::MAX,
                in_place: false,
            }],
            data,
        );
    };
    let n = usize::from(n % 8) + 1;
    let mut chunks = Vec::with_capacity(n);
    let mut rest = rest;
    for _ in 0..n {
        let [lo, hi, tail @ ..] = rest else { break };
        let word = u16::from_le_bytes([*lo, *hi]);
        chunks.push(Chunk {
            len: usize::from(word & 0x7FFF) % 9000,
            in_place: word & 0x8000 != 0,
        });
        rest = tail;
    }
    if chunks.iter().all(|c| c.len == 0) {
        chunks.push(Chunk {
            len: 1,
            in_place: false,
        });
    }
    (chunks, rest)
}

/// Offers `bytes` to the decoder one chunk at a time; whatever a push does not take is
/// offered again after draining, as the live reader does.
fn drive(stream: &[u8], chunks: &[Chunk], d: &mut Decoder, mut drain: impl FnMut(&mut Decoder)) {
    let mut rest = stream;
    let mut k = 0;
    while !rest.is_empty() {
        let c = chunks[k % chunks.len()];
        k += 1;
        let mut piece = &rest[..c.len.min(rest.len())];
        rest = &rest[piece.len()..];
        while !piece.is_empty() {
            let taken = if c.in_place {
                let spare = d.spare_capacity_mut();
                let n = spare.len().min(piece.len());
                spare[..n].copy_from_slice(&piece[..n]);
                d.commit(n);
                n
            } else {
                d.push(piece)
            };
            piece = &piece[taken..];
            drain(d);
            assert!(taken > 0 || piece.is_empty(), "no progress after draining");
        }
    }
    d.finish();
    drain(d);
}

fuzz_target!(|data: &[u8]| {
    let (chunks, stream) = split(data);

    let mut frames: Vec<Vec<u8>> = Vec::new();
    let mut d = Decoder::new();
    drive(stream, &chunks, &mut d, |d| {
        while let Some(f) = d.next_frame() {
            assert_frame_valid(f.bytes);
            assert_eq!(
                f.payload.len() + 9 + if f.is_extended() { 5 } else { 0 },
                f.bytes.len()
            );
            frames.push(f.bytes.to_vec());
        }
    });
    let c = d.counters();
    let accepted: usize = frames.iter().map(Vec::len).sum();
    assert_eq!(c.bytes_received, stream.len() as u64);
    assert_eq!(accepted as u64 + c.bytes_discarded, stream.len() as u64);
    assert_eq!(c.frames_accepted, frames.len() as u64);
    assert_eq!(d.buffered_len(), 0, "finish leaves nothing buffered");

    // Any split gives the same frames and counters as one push.
    let mut whole = Decoder::new();
    let mut whole_frames = Vec::new();
    whole.feed(stream, |f| whole_frames.push(f.bytes.to_vec()));
    whole.finish();
    while let Some(f) = whole.next_frame() {
        whole_frames.push(f.bytes.to_vec());
    }
    assert_eq!(whole_frames, frames);
    assert_eq!(whole.counters(), c);

    // The log layer yields exactly the decodable logs of those frames, in order.
    let mut logs = Vec::new();
    let mut dl = Decoder::new();
    drive(stream, &chunks, &mut dl, |d| {
        while let Some(l) = d.next_log() {
            logs.push(format!("{l:?}"));
        }
    });
    let mut expected = Vec::new();
    let mut probe = Decoder::new();
    for f in &frames {
        probe.push(f);
        let frame = probe
            .next_frame()
            .expect("a verified frame decodes again on its own");
        if let Some(l) = Log::from_frame(&frame) {
            expected.push(format!("{l:?}"));
        }
        assert!(probe.next_frame().is_none());
    }
    assert_eq!(logs, expected);
    let cl = dl.counters();
    assert_eq!(cl.frames_accepted, c.frames_accepted);
    assert_eq!(
        logs.len() as u64 + cl.unknown_messages + cl.extended_frames,
        cl.frames_accepted
    );
});
