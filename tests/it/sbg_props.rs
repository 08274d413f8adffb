//! Property tests of the sbgECom frame decoder: arbitrary bytes in arbitrary chunks never
//! panic, never yield a frame that fails its checks, and give the same result for every
//! split; a valid frame inside random garbage is always found.

use crate::support::sbg_fixtures;

use proptest::prelude::*;
use rigd::drivers::sbg::crc::crc16;
use rigd::drivers::sbg::frame::{ETX, MAX_PAYLOAD_LEN, SYNC1, SYNC2};
use rigd::drivers::sbg::{Counters, Decoder, Log, encode};

/// Bytes biased towards sync, ETX and small lengths so candidates are frequent (a mapped
/// `u8` vector: much cheaper to generate than a per-element union).
fn biased(raw: Vec<u8>) -> Vec<u8> {
    raw.into_iter()
        .map(|b| match b % 10 {
            0 | 1 => SYNC1,
            2 | 3 => SYNC2,
            4 => ETX,
            5 => b % 8,
            _ => b,
        })
        .collect()
}

fn stream() -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(any::<u8>(), 0..3000).prop_map(biased)
}

fn chunk_sizes() -> impl Strategy<Value = Vec<usize>> {
    prop::collection::vec(0usize..600, 1..20)
}

/// Checks a yielded frame as an independent verifier would.
fn assert_frame_valid(bytes: &[u8]) {
    assert!(bytes.len() >= 9);
    assert_eq!(&bytes[..2], &[SYNC1, SYNC2]);
    let len = usize::from(u16::from_le_bytes([bytes[4], bytes[5]]));
    assert!(len <= MAX_PAYLOAD_LEN);
    assert_eq!(bytes.len(), len + 9);
    assert_eq!(bytes[len + 8], ETX);
    let crc = u16::from_le_bytes([bytes[6 + len], bytes[7 + len]]);
    assert_eq!(crc16(&bytes[2..6 + len]), crc);
    if bytes[3] & 0x80 != 0 {
        assert!(len >= 5);
        let idx = u16::from_le_bytes([bytes[7], bytes[8]]);
        let nr = u16::from_le_bytes([bytes[9], bytes[10]]);
        assert!(idx < nr);
    }
}

/// Decodes `bytes` pushed in the given chunk sizes (cycled), then finishes.
fn decode_chunked(bytes: &[u8], sizes: &[usize]) -> (Vec<Vec<u8>>, Counters) {
    let mut d = Decoder::new();
    let mut frames = Vec::new();
    let mut rest = bytes;
    let mut k = 0;
    while !rest.is_empty() {
        let n = sizes[k % sizes.len()].min(rest.len());
        d.feed(&rest[..n], |f| frames.push(f.bytes.to_vec()));
        rest = &rest[n..];
        k += 1;
        if k > bytes.len() + sizes.len() {
            // All sizes zero: push the rest at once.
            d.feed(rest, |f| frames.push(f.bytes.to_vec()));
            break;
        }
    }
    d.finish();
    while let Some(f) = d.next_frame() {
        frames.push(f.bytes.to_vec());
    }
    // Log decoding of whatever came out must not panic either.
    let mut logs = Decoder::new();
    logs.feed_logs(bytes, |_| {});
    (frames, d.counters())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_bytes_never_panic_nor_yield_bad_frames(bytes in stream(), sizes in chunk_sizes()) {
        let (frames, counters) = decode_chunked(&bytes, &sizes);
        for f in &frames {
            assert_frame_valid(f);
        }
        // Accepted plus discarded bytes account for every byte after `finish`.
        let accepted: usize = frames.iter().map(Vec::len).sum();
        prop_assert_eq!(accepted as u64 + counters.bytes_discarded, bytes.len() as u64);
        prop_assert_eq!(counters.bytes_received, bytes.len() as u64);
        // Same result as a single push.
        prop_assert_eq!(decode_chunked(&bytes, &[usize::MAX]), (frames, counters));
    }

    #[test]
    fn a_valid_frame_in_garbage_is_found(
        before in stream(),
        after in prop::collection::vec(any::<u8>(), 0..200).prop_map(biased),
        roll in -3.0f32..3.0,
        ts in any::<u32>(),
        sizes in chunk_sizes(),
    ) {
        let mut frame = Vec::new();
        let euler = rigd::drivers::sbg::EkfEuler {
            time_stamp_us: ts,
            roll_rad: roll.into(),
            ..sbg_fixtures::worked_euler()
        };
        encode::log_frame(&Log::EkfEuler(euler), &mut frame);
        let stream = [before, frame.clone(), after].concat();
        let (frames, _) = decode_chunked(&stream, &sizes);
        prop_assert!(frames.contains(&frame), "embedded frame not found");
        for f in &frames {
            assert_frame_valid(f);
        }
    }
}
