//! Frame layer of the sbgECom codec against the facts sheet (docs/sbg-ecom.md): worked
//! frames byte for byte, resynchronisation rules, extended frames, counters, chunking.

use crate::support::sbg_fixtures::*;
use rigd::drivers::sbg::encode::{self, EkfEulerLayout};
use rigd::drivers::sbg::frame::{BUFFER_LEN, MAX_FRAME_LEN};
use rigd::drivers::sbg::{
    Counters, Decoder, EkfEuler, Log, LogError, LogKind, PageHeader, SolutionMode, decode_capture,
};

/// Frames (bytes, page) in order, plus the counters.
type Decoded = (Vec<(Vec<u8>, Option<PageHeader>)>, Counters);

/// Everything a decoder yields for a stream.
fn decode_all(chunks: &[&[u8]], finish: bool) -> Decoded {
    let mut d = Decoder::new();
    let mut frames = Vec::new();
    for c in chunks {
        d.feed(c, |f| frames.push((f.bytes.to_vec(), f.page)));
    }
    if finish {
        d.finish();
        while let Some(f) = d.next_frame() {
            frames.push((f.bytes.to_vec(), f.page));
        }
    }
    (frames, d.counters())
}

#[test]
fn empty_ekf_euler_frame_is_valid_but_rejected_by_the_log_layer() {
    let expected = hex("FF 5A 06 00 00 00 9A 4B 33");
    assert_eq!(frame(6, 0, &[]), expected);
    let mut d = Decoder::new();
    d.push(&expected);
    assert_eq!(
        d.next_log(),
        Some(Err(LogError::TooShort {
            kind: LogKind::EkfEuler,
            len: 0,
            min: 32
        }))
    );
    assert_eq!(d.next_log(), None);
    let c = d.counters();
    assert_eq!(
        (c.frames_accepted, c.log_rejections, c.bytes_discarded),
        (1, 1, 0)
    );
}

#[test]
fn ack_frame_byte_for_byte() {
    let expected = hex("FF 5A | 00 10 | 04 00 | 01 10 00 00 | 4B 3C | 33");
    assert_eq!(frame(0, 0x10, &[0x01, 0x10, 0x00, 0x00]), expected);
    let mut d = Decoder::new();
    d.push(&expected);
    let f = d.next_frame().unwrap();
    assert_eq!(
        (f.msg_id, f.class, f.payload),
        (0, 0x10, &[1u8, 0x10, 0, 0][..])
    );
    assert!(!f.is_extended());
    assert_eq!(f.bytes, &expected[..]);
    // Through the log layer, the ACK is an ignored (unknown) message.
    let mut d = Decoder::new();
    d.push(&expected);
    assert_eq!(d.next_log(), None);
    assert_eq!(d.counters().unknown_messages, 1);
}

const EULER_40: &str = "FF 5A 06 00 28 00
    40 42 0F 00  CD CC CC 3D  0A D7 A3 BC  00 00 C0 3F
    6F 12 83 3A  6F 12 83 3A  0A D7 A3 3B
    34 2D 00 00  CD CC 4C 3D  CD CC 8C 3F
    5B C0 33";

#[test]
fn worked_ekf_euler_40_byte_frame_decodes_and_re_encodes() {
    let bytes = hex(EULER_40);
    let mut out = Vec::new();
    encode::frame_with(6, 0, &mut out, |o| {
        encode::ekf_euler(&worked_euler(), EkfEulerLayout::Bytes40, o)
    })
    .unwrap();
    assert_eq!(out, bytes, "encoder reproduces the doc's frame");
    assert_eq!(log_frame(&Log::EkfEuler(worked_euler())), bytes);

    let capture = decode_capture(&bytes);
    assert_eq!(capture.logs.len(), 1);
    let Log::EkfEuler(e) = capture.logs[0].log else {
        panic!("not EKF_EULER: {:?}", capture.logs[0].log)
    };
    assert_eq!(e, worked_euler());
    assert_eq!(capture.logs[0].time_us, 1_000_000);
    assert!((e.roll_rad - 0.1).abs() < 1e-8 && (e.pitch_rad + 0.02).abs() < 1e-8);
    assert!((e.mag_inclination_rad - 1.1).abs() < 1e-7);
    let s = e.solution_status;
    assert_eq!(s.mode(), SolutionMode::NavPosition);
    assert!(s.attitude_valid() && s.heading_valid() && s.vert_ref_used());
    assert!(s.gps1_vel_used() && s.gps1_pos_used() && s.gps1_hdt_used());
    assert!(s.roll_usable());
    assert_eq!(
        log_frame(&Log::EkfEuler(e)),
        bytes,
        "decode → encode round trip"
    );
}

#[test]
fn worked_ekf_euler_32_byte_frame() {
    let full = hex(EULER_40);
    let mut expected = vec![0xFF, 0x5A, 0x06, 0x00, 0x20, 0x00];
    expected.extend_from_slice(&full[6..6 + 32]);
    expected.extend_from_slice(&[0x29, 0x18, 0x33]);
    let mut out = Vec::new();
    encode::frame_with(6, 0, &mut out, |o| {
        encode::ekf_euler(&worked_euler(), EkfEulerLayout::Bytes32, o)
    })
    .unwrap();
    assert_eq!(out, expected);

    let capture = decode_capture(&expected);
    let Log::EkfEuler(e) = capture.logs[0].log else {
        panic!("not EKF_EULER")
    };
    assert!(e.mag_declination_rad.is_nan() && e.mag_inclination_rad.is_nan());
    let with_mag = EkfEuler {
        mag_declination_rad: f64::NAN,
        mag_inclination_rad: f64::NAN,
        ..worked_euler()
    };
    assert_eq!(format!("{e:?}"), format!("{with_mag:?}"));
    let mut again = Vec::new();
    encode::frame_with(6, 0, &mut again, |o| {
        encode::ekf_euler(&e, EkfEulerLayout::Bytes32, o)
    })
    .unwrap();
    assert_eq!(again, expected);
}

fn mixed_frames(n: u32) -> Vec<Vec<u8>> {
    (0..n)
        .map(|i| {
            let ts = 1_000 + i * 5_000;
            match i % 4 {
                0 | 2 => log_frame(&Log::EkfEuler(euler(ts, i as f32 * 0.01))),
                1 => log_frame(&Log::ShipMotion(ship(ts, 0.5))),
                _ => log_frame(&Log::Status(status(ts))),
            }
        })
        .collect()
}

#[test]
fn resynchronises_after_garbage() {
    let good = mixed_frames(6);
    let junk = garbage(7, 300);
    let mut stream = junk.clone();
    stream.extend(good[..3].concat());
    let nmea = b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n";
    stream.extend(nmea);
    stream.extend(good[3..].concat());
    let (frames, c) = decode_all(&[&stream], true);
    let frames: Vec<_> = frames.into_iter().map(|f| f.0).collect();
    assert_eq!(frames, good);
    assert_eq!(c.frames_accepted, 6);
    assert_eq!(c.bytes_discarded as usize, junk.len() + nmea.len());
    assert_eq!(c.resyncs, 2, "two garbage runs");
}

#[test]
fn bad_crc_and_bad_end_byte_drop_only_that_frame() {
    let good = mixed_frames(3);
    let mut bad_crc = good[0].clone();
    bad_crc[10] ^= 0x01;
    let mut bad_etx = good[1].clone();
    *bad_etx.last_mut().unwrap() = 0x34;
    let stream = [
        bad_crc.clone(),
        good[0].clone(),
        bad_etx.clone(),
        good[2].clone(),
    ]
    .concat();
    let (frames, c) = decode_all(&[&stream], true);
    assert_eq!(
        frames.into_iter().map(|f| f.0).collect::<Vec<_>>(),
        vec![good[0].clone(), good[2].clone()]
    );
    assert_eq!(c.crc_errors, 1);
    assert_eq!(c.bad_end_bytes, 1);
    assert_eq!(c.bytes_discarded as usize, bad_crc.len() + bad_etx.len());
}

#[test]
fn truncated_frame_does_not_swallow_the_good_frames_behind_it() {
    // The truncated EKF_EULER claims 49 bytes; cut after 10, its phantom ETX falls on byte
    // 38 of the next frame, the first byte of MAG_DECL, which is made 0x33 on purpose: ETX
    // matches, the CRC fails, and only the sync byte may be dropped (not sbgECom 1.x's rule).
    let mut next = worked_euler();
    next.mag_declination_rad = f64::from(f32::from_bits(0x3D4C_CC33));
    let next = log_frame(&Log::EkfEuler(next));
    assert_eq!(next[38], 0x33);
    let truncated = &log_frame(&Log::EkfEuler(worked_euler()))[..10];
    let tail = mixed_frames(4);
    let stream = [truncated, &next[..], &tail.concat()].concat();
    let (frames, c) = decode_all(&[&stream], true);
    let mut want = vec![next.clone()];
    want.extend(tail);
    assert_eq!(frames.into_iter().map(|f| f.0).collect::<Vec<_>>(), want);
    assert_eq!(c.crc_errors, 1);
    assert_eq!(c.bytes_discarded, 10);
}

#[test]
fn false_sync_with_large_length_only_delays_the_frames() {
    let good = mixed_frames(10);
    let good_bytes = good.concat();
    // A plausible header claiming 4000 bytes, inside garbage.
    let mut stream = garbage(3, 50);
    stream.extend([0xFF, 0x5A, 0x06, 0x00, 0xA0, 0x0F]);
    stream.extend(&good_bytes);
    assert!(stream.len() < 4000 + 9);

    let mut d = Decoder::new();
    d.push(&stream);
    assert!(d.next_frame().is_none(), "waits for the claimed 4009 bytes");
    // More traffic arrives: the false candidate fails and the delayed frames all come out.
    let more = mixed_frames(100).concat();
    let mut frames = Vec::new();
    d.feed(&more, |f| frames.push(f.bytes.to_vec()));
    assert_eq!(frames[..10], good[..]);
    assert_eq!(frames.len(), 110);
    assert_eq!(d.counters().bad_end_bytes + d.counters().crc_errors, 1);

    // At the end of a capture, `finish` releases them without more traffic.
    let capture = decode_capture(&stream);
    assert_eq!(capture.logs.len(), 10);
    assert_eq!(capture.counters.truncated_frames, 1);

    // LENGTH above 4086 is refused at once.
    let mut stream = vec![0xFF, 0x5A, 0x06, 0x00, 0xF7, 0x0F]; // 4087
    stream.extend(&good_bytes);
    let mut d = Decoder::new();
    d.push(&stream);
    assert!(d.next_frame().is_some());
    assert_eq!(d.counters().bad_lengths, 1);
}

#[test]
fn largest_frame_is_accepted_and_buffer_is_bounded() {
    let payload: Vec<u8> = garbage(11, 4086);
    let big = frame(0x30, 0x10, &payload);
    assert_eq!(big.len(), MAX_FRAME_LEN);
    let stream = [
        big.clone(),
        big.clone(),
        mixed_frames(3).concat(),
        big.clone(),
    ]
    .concat();
    let mut d = Decoder::new();
    let mut n = 0;
    for chunk in stream.chunks(1000) {
        d.feed(chunk, |_| n += 1);
        assert!(d.buffered_len() < MAX_FRAME_LEN);
    }
    assert_eq!(n, 6);
    // A single push never takes more than the fixed buffer.
    let mut d = Decoder::new();
    assert_eq!(d.push(&vec![0u8; 3 * BUFFER_LEN]), BUFFER_LEN);
}

#[test]
fn unknown_class_or_id_is_counted_not_fatal() {
    let euler_frame = log_frame(&Log::EkfEuler(worked_euler()));
    let stream = [
        frame(4, 0x00, &[0u8; 30]), // MAG, not decoded
        euler_frame.clone(),
        frame(0, 0x01, &[0u8; 18]),       // FAST_IMU_DATA
        frame(0, 0x10, &[1, 0x10, 0, 0]), // ACK
        frame(200, 0x42, b"whatever"),    // no such class
        euler_frame.clone(),
    ]
    .concat();
    let mut d = Decoder::new();
    let mut logs = Vec::new();
    d.feed_logs(&stream, |l| logs.push(l));
    assert_eq!(logs, vec![Ok(Log::EkfEuler(worked_euler())); 2]);
    let c = d.counters();
    assert_eq!(
        (c.frames_accepted, c.unknown_messages, c.log_rejections),
        (6, 4, 0)
    );
}

#[test]
fn extended_frames_are_framed_without_resync_inside() {
    // Page data that itself holds a complete, valid standard frame.
    let inner = log_frame(&Log::EkfEuler(worked_euler()));
    let mut data = b"{\"path\":\"/api/v1/settings\"}".to_vec();
    data.extend(&inner);
    let page = PageHeader {
        tx_id: 0x03,
        page_idx: 1,
        nr_pages: 3,
    };
    let mut ext = Vec::new();
    encode::extended_frame(47, 0x10, page, &data, &mut ext).unwrap();
    assert_eq!(ext[3], 0x90);
    assert_eq!(
        u16::from_le_bytes([ext[4], ext[5]]) as usize,
        data.len() + 5
    );

    let stream = [ext.clone(), inner.clone()].concat();
    let mut d = Decoder::new();
    d.push(&stream);
    let f = d.next_frame().unwrap();
    assert!(f.is_extended());
    assert_eq!((f.msg_id, f.class, f.raw_class()), (47, 0x10, 0x90));
    assert_eq!(f.page, Some(page));
    assert_eq!(f.payload, &data[..]);
    assert_eq!(f.bytes, &ext[..]);
    let f = d.next_frame().unwrap();
    assert_eq!(
        f.bytes,
        &inner[..],
        "the embedded frame is not reported on its own"
    );
    assert!(d.next_frame().is_none());
    let c = d.counters();
    assert_eq!(
        (c.frames_accepted, c.extended_frames, c.bytes_discarded),
        (2, 1, 0)
    );

    // Through the log layer the extended frame is skipped, not "unknown".
    let mut d = Decoder::new();
    let mut logs = 0;
    d.feed_logs(&stream, |_| logs += 1);
    assert_eq!((logs, d.counters().unknown_messages), (1, 0));
}

#[test]
fn extended_frame_with_length_below_5_or_bad_page_is_refused() {
    let good = log_frame(&Log::EkfEuler(worked_euler()));
    // CRC and ETX are right, but an extended LENGTH of 4 cannot hold the page header.
    let short = frame(47, 0x90, &[0x01, 0x00, 0x00, 0x01]);
    // PAGE_IDX 2 of NR_PAGES 2.
    let bad_page = frame(47, 0x90, &[0x01, 0x02, 0x00, 0x02, 0x00, 0xAB]);
    // LENGTH exactly 5: a page with no data is fine.
    let empty_page = frame(47, 0x90, &[0x01, 0x00, 0x00, 0x01, 0x00]);
    let stream = [
        short,
        good.clone(),
        bad_page,
        empty_page.clone(),
        good.clone(),
    ]
    .concat();
    let (frames, c) = decode_all(&[&stream], true);
    let frames: Vec<_> = frames.into_iter().map(|f| f.0).collect();
    assert_eq!(frames, vec![good.clone(), empty_page, good]);
    assert_eq!((c.bad_lengths, c.bad_pages, c.extended_frames), (1, 1, 1));
    assert!(
        encode::extended_frame(
            1,
            0x10,
            PageHeader {
                tx_id: 0,
                page_idx: 1,
                nr_pages: 1
            },
            &[],
            &mut Vec::new()
        )
        .is_err()
    );
    assert!(encode::frame(1, 0x10, &[0u8; 4087], &mut Vec::new()).is_err());
}

/// A stream with every kind of trouble in it.
fn nasty_stream() -> Vec<u8> {
    let good = mixed_frames(40);
    let mut s = Vec::new();
    for (i, f) in good.iter().enumerate() {
        match i % 7 {
            0 => s.extend(garbage(i as u64 + 1, 37)),
            1 => s.extend(&f[..f.len() / 2]),
            2 => {
                let mut b = f.clone();
                b[7] ^= 0x80;
                s.extend(b);
            }
            3 => s.extend([0xFF, 0x5A, 0x01, 0x00, 0x00, 0x01]),
            4 => s.push(0xFF),
            _ => {}
        }
        s.extend(f);
    }
    s.extend([0xFF, 0x5A, 0x06, 0x00, 0x28]);
    s
}

#[test]
fn any_split_gives_identical_output() {
    let stream = nasty_stream();
    for finish in [false, true] {
        let reference = decode_all(&[&stream], finish);
        // Without `finish`, the frames behind the last false sync are still awaited.
        let expected = if finish { 40 } else { 38 };
        assert_eq!(
            reference.0.len(),
            expected,
            "good frames found (finish: {finish})"
        );
        for size in [1, 2, 3, 5, 8, 13, 64, 100, 1000, 4095, 4096, 4097, 9000] {
            let chunks: Vec<&[u8]> = stream.chunks(size).collect();
            assert_eq!(decode_all(&chunks, finish), reference, "chunk size {size}");
        }
        // Irregular chunks, including empty pushes.
        let mut chunks = Vec::new();
        let mut rest = &stream[..];
        let mut k = 0usize;
        while !rest.is_empty() {
            let n = (k * 7919 % 53).min(rest.len());
            chunks.push(&rest[..n]);
            rest = &rest[n..];
            k += 1;
        }
        assert_eq!(decode_all(&chunks, finish), reference);
    }
    // Zero-copy reading path gives the same result.
    let reference = decode_all(&[&stream], false);
    let mut d = Decoder::new();
    let mut frames = Vec::new();
    for chunk in stream.chunks(77) {
        let spare = d.spare_capacity_mut();
        spare[..chunk.len()].copy_from_slice(chunk);
        d.commit(chunk.len());
        while let Some(f) = d.next_frame() {
            frames.push((f.bytes.to_vec(), f.page));
        }
    }
    assert_eq!((frames, d.counters()), reference);
}

#[test]
fn trailing_ff_is_kept_across_pushes() {
    let f = log_frame(&Log::EkfEuler(worked_euler()));
    let mut d = Decoder::new();
    d.push(&[0x00, 0x11, 0xFF]);
    assert!(d.next_frame().is_none());
    assert_eq!(d.buffered_len(), 1);
    d.push(&f[1..]);
    assert!(
        d.next_frame().is_some(),
        "FF from the previous push completed the sync"
    );
    assert_eq!(d.counters().bytes_discarded, 2);
}
