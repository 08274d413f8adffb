//! The steady-state sbgECom decode path allocates nothing: after the decoder exists,
//! pushing a realistic stream and pulling every frame and log performs zero heap
//! allocations.

use rigd::drivers::sbg::{Decoder, Log, encode};

#[path = "../it/support/sbg_fixtures.rs"]
#[allow(dead_code)] // the sbgECom tests' builders (tests/it/support): this test uses a few
mod sbg_fixtures;

use crate::counting_alloc::allocations_during;

#[test]
fn decode_path_does_not_allocate() {
    let mut stream = Vec::new();
    for k in 0..2_000u32 {
        let ts = k * 5_000;
        encode::log_frame(
            &Log::EkfEuler(sbg_fixtures::euler(ts, 0.001 * k as f32)),
            &mut stream,
        );
        if k % 4 == 0 {
            encode::log_frame(&Log::ShipMotion(sbg_fixtures::ship(ts, 0.1)), &mut stream);
        }
        if k % 200 == 0 {
            encode::log_frame(&Log::Status(sbg_fixtures::status(ts)), &mut stream);
            stream.extend(sbg_fixtures::garbage(u64::from(k) + 1, 40));
        }
    }
    let mut decoder = Decoder::new();
    let mut logs = 0usize;
    let mut roll_sum = 0.0;
    // Also the emulator side: encoding into a reused buffer.
    let mut out = Vec::with_capacity(4096);

    let (allocations, ()) = allocations_during(|| {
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
    });

    assert_eq!(allocations, 0, "allocations on the decode path");
    assert_eq!(logs, 2_000 + 500 + 10);
    assert!(roll_sum > 0.0);
}
