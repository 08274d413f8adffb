//! The control thread's side of the sensor hand-over allocates nothing: reading (and
//! writing) the latest-value slots and mapping an attitude through the mounting perform
//! zero heap allocations.

use crate::counting_alloc::allocations_during;

use rigd::config::ImuMounting;
use rigd::drivers::link::{LinkState, ReaderStatus};
use rigd::drivers::modbus::{DaqCounters, LvdtSample};
use rigd::drivers::sbg::mounting::Mounting;
use rigd::drivers::sbg::reader::AttitudeSample;
use rigd::slot::slot;

#[test]
fn slot_hand_over_and_mounting_do_not_allocate() {
    let (mut att_w, att_r) = slot::<AttitudeSample, 9>();
    let (mut lvdt_w, lvdt_r) = slot::<LvdtSample, 7>();
    let (mut daq_w, daq_r) = slot::<DaqCounters, 9>();
    let (mut status_w, status_r) = slot::<ReaderStatus, 6>();
    let mounting = Mounting::new(&ImuMounting::STANDARD);
    let mut seen = 0;
    let mut sum = 0.0;
    let (allocations, ()) = allocations_during(|| {
        for k in 0..10_000u64 {
            let [roll_rad, pitch_rad, yaw_rad] = mounting.boom_attitude(1e-4 * k as f64, 0.01, 1.5);
            att_w.write(
                AttitudeSample {
                    roll_rad,
                    pitch_rad,
                    yaw_rad,
                    roll_usable: true,
                    device_time_us: k * 5_000,
                    received_ns: k,
                    ..Default::default()
                },
                k,
            );
            lvdt_w.write(
                LvdtSample {
                    displacement_mm: k as f64,
                    valid: true,
                    ..Default::default()
                },
                k,
            );
            daq_w.write(
                DaqCounters {
                    polls: k,
                    ..Default::default()
                },
                k,
            );
            status_w.write(
                ReaderStatus {
                    link: LinkState::Connected,
                    ..Default::default()
                },
                k,
            );
            // What one control tick reads.
            if let Ok(Some(a)) = att_r.read_newer(seen) {
                seen = a.seq;
                sum += a.value.roll_rad;
            }
            sum += lvdt_r
                .read()
                .ok()
                .flatten()
                .map_or(0.0, |s| s.value.displacement_mm);
            sum += daq_r.read().ok().flatten().map_or(0, |s| s.value.polls) as f64;
            sum += f64::from(u8::from(status_r.read().ok().flatten().is_some()));
        }
    });
    assert!(sum > 0.0 && seen == 10_000);
    assert_eq!(
        allocations, 0,
        "{allocations} allocations in 10 000 hand-overs"
    );
}
