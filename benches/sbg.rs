//! sbgECom decoder throughput over a realistic mixed stream: 10 s of EKF_EULER at 200 Hz,
//! SHIP_MOTION at 50 Hz, STATUS at 1 Hz, an NMEA sentence per second and a burst of random
//! garbage (with false syncs) every 2 s.
//!
//! Run: `cargo bench --bench sbg`. Target ≥ 200 MB/s; the link itself delivers ≤ 0.2 MB/s.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rigd::drivers::sbg::status::{
    AidingStatus, ComStatus, ComStatus2, GeneralStatus, ShipMotionStatus, SolutionStatus,
};
use rigd::drivers::sbg::{Decoder, EkfEuler, Log, ShipMotion, Status, decode_capture, encode};

fn stream() -> Vec<u8> {
    let mut out = Vec::new();
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    for k in 0..2_000u32 {
        let ts = k * 5_000;
        let t = f64::from(ts) * 1e-6;
        encode::log_frame(
            &Log::EkfEuler(EkfEuler {
                time_stamp_us: ts,
                roll_rad: 0.02 * (2.0 * t).sin(),
                pitch_rad: 0.01 * (1.3 * t).cos(),
                yaw_rad: 1.5,
                roll_acc_rad: 0.001,
                pitch_acc_rad: 0.001,
                yaw_acc_rad: 0.005,
                solution_status: SolutionStatus(0x0000_2D34),
                mag_declination_rad: 0.05,
                mag_inclination_rad: 1.1,
            }),
            &mut out,
        );
        if k % 4 == 0 {
            encode::log_frame(
                &Log::ShipMotion(ShipMotion {
                    time_stamp_us: ts,
                    heave_period_s: 6.0,
                    surge_m: 0.0,
                    sway_m: 0.0,
                    heave_m: 0.05 * (1.1 * t).sin(),
                    accel_x_m_per_s2: 0.0,
                    accel_y_m_per_s2: 0.0,
                    accel_z_m_per_s2: 0.1,
                    vel_x_m_per_s: 0.0,
                    vel_y_m_per_s: 0.0,
                    vel_z_m_per_s: 0.02,
                    status: ShipMotionStatus(0x13),
                }),
                &mut out,
            );
        }
        if k % 200 == 0 {
            encode::log_frame(
                &Log::Status(Status {
                    time_stamp_us: ts,
                    general: GeneralStatus(0x7F),
                    com_2: ComStatus2(0),
                    com: ComStatus(0x7FFF),
                    aiding: AidingStatus(0x107),
                    up_time_s: k / 200,
                    cpu_usage_percent: 30,
                }),
                &mut out,
            );
            out.extend_from_slice(
                b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n",
            );
        }
        if k % 400 == 7 {
            for _ in 0..256 {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                out.push(match x % 16 {
                    0 => 0xFF,
                    1 => 0x5A,
                    2 => 0x33,
                    _ => (x >> 32) as u8,
                });
            }
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let bytes = stream();
    let mut g = c.benchmark_group("sbg");
    g.throughput(Throughput::Bytes(bytes.len() as u64));

    // Serial-read-sized chunks, frames only.
    g.bench_function("frames_chunks_64", |b| {
        let mut d = Decoder::new();
        b.iter(|| {
            let mut n = 0usize;
            for chunk in bytes.chunks(64) {
                d.feed(chunk, |f| n += f.payload.len());
            }
            black_box(n)
        })
    });
    // The IMU reader's path: frames and typed logs.
    g.bench_function("logs_chunks_64", |b| {
        let mut d = Decoder::new();
        b.iter(|| {
            let mut roll = 0.0;
            for chunk in bytes.chunks(64) {
                d.feed_logs(chunk, |l| {
                    if let Ok(Log::EkfEuler(e)) = l {
                        roll += e.roll_rad;
                    }
                });
            }
            black_box(roll)
        })
    });
    // Whole buffer at once.
    g.bench_function("logs_one_push", |b| {
        let mut d = Decoder::new();
        b.iter(|| {
            let mut n = 0usize;
            d.feed_logs(&bytes, |l| n += usize::from(l.is_ok()));
            black_box(n)
        })
    });
    // The offline capture helper (allocates its log vector).
    g.bench_function("decode_capture", |b| {
        b.iter(|| black_box(decode_capture(&bytes).logs.len()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
