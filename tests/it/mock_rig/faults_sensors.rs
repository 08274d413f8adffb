//! Sensor faults through the mock rig's one schedule API, each observed where the driver
//! layer reports it: the IMU reader's link status, decoder counters and attitude samples,
//! and the LVDT reader's poll counters, link status and samples.

use rigd::drivers::link::{LinkError, LinkState};
use rigd::drivers::modbus::{ExceptionCode, LinkFailureKind, PollFault};
use rigd::hw::RigTime;
use rigd::mock::{MockFault, MockRigError};

use super::util::*;

/// The shipped mock rig (noisy sensors, so live values never repeat), idle drives,
/// emulators and readers running, first samples in.
fn started() -> SensorBench {
    let mut s = SensorBench::new(Bench::new());
    s.wait_for_samples();
    s
}

fn in_ms(s: &SensorBench, ms: u64) -> RigTime {
    s.b.now().add_nanos(ms * 1_000_000)
}

#[test]
fn fault_imu_unplugged_is_a_lost_link_then_a_reconnect_on_replug() {
    let mut s = started();
    let port = s.ports.imu.clone();
    let at = in_ms(&s, 50);
    s.b.rig.schedule(at, MockFault::ImuUnplug).unwrap();
    s.b.rig
        .schedule(at.add_nanos(600_000_000), MockFault::ImuReplug)
        .unwrap();
    let lost = s.run_until(1.0, |s| {
        let st = s.imu_status();
        st.link == LinkState::Reconnecting && st.silent
    });
    assert!(lost, "{:?}", s.imu_status());
    let st = s.imu_status();
    assert_eq!(st.disconnects, 1);
    assert!(
        matches!(
            st.last_error,
            LinkError::EndOfFile | LinkError::NotFound | LinkError::Io
        ),
        "{st:?}"
    );
    assert!(
        std::fs::symlink_metadata(&port).is_err(),
        "device link gone"
    );
    // Reopening fails while the adapter is away.
    assert!(s.run_until(0.5, |s| s.imu_status().open_failures >= 1));
    assert_eq!(s.imu_status().last_error, LinkError::NotFound);
    // Replugged behind the same path: connected again, fresh samples.
    let writes = s.imu.attitude.writes();
    let back = s.run_until(3.0, |s| {
        let st = s.imu_status();
        st.link == LinkState::Connected && !st.silent && s.imu.attitude.writes() > writes
    });
    assert!(back, "{:?}", s.imu_status());
    assert_eq!(s.imu_status().connects, 2);
    assert_eq!(s.b.rig.imu_emulator_stats().unwrap().plugs, 2);
    assert_eq!(s.b.rig.sensor_ports().unwrap().imu, port);
    s.stop();
}

#[test]
fn fault_imu_garbage_is_counted_as_discarded_bytes_and_resyncs() {
    let mut s = started();
    let before = s.imu_counters();
    s.b.rig
        .inject(MockFault::ImuGarbage {
            probability: 0.3,
            max_len: 12,
        })
        .unwrap();
    let writes = s.imu.attitude.writes();
    s.run(0.5, |_| {});
    let c = s.imu_counters();
    assert!(c.bytes_discarded > before.bytes_discarded + 20, "{c:?}");
    assert!(c.resyncs > before.resyncs + 5, "{c:?}");
    assert!(s.b.rig.imu_emulator_stats().unwrap().garbage_bytes > 20);
    // Good frames still come through between the bursts.
    assert!(s.imu.attitude.writes() > writes + 30);
    assert_eq!(s.imu_status().link, LinkState::Connected);
    s.stop();
}

#[test]
fn fault_imu_crc_errors_are_counted_at_the_injected_rate() {
    let mut s = started();
    let before = s.imu_counters();
    let sent_before = s.b.rig.imu_emulator_stats().unwrap();
    s.b.rig
        .inject(MockFault::ImuCrcErrors { probability: 0.2 })
        .unwrap();
    s.run(0.6, |_| {});
    s.b.rig
        .inject(MockFault::ImuCrcErrors { probability: 0.0 })
        .unwrap();
    s.run(0.1, |_| {});
    let c = s.imu_counters();
    let e = s.b.rig.imu_emulator_stats().unwrap();
    let corrupted = e.frames_corrupted - sent_before.frames_corrupted;
    let sent = e.frames_sent - sent_before.frames_sent;
    assert!(corrupted > 10, "{e:?}");
    let rate = corrupted as f64 / sent as f64;
    assert!((0.1..0.3).contains(&rate), "corruption rate {rate}");
    // Every corrupted frame the reader saw is refused by its CRC, none slips through.
    let crc = c.crc_errors - before.crc_errors;
    assert!(crc > 0 && crc <= corrupted, "{crc} of {corrupted}");
    assert!(crc as f64 >= 0.8 * corrupted as f64, "{crc} of {corrupted}");
    s.stop();
}

#[test]
fn fault_invalid_attitude_marks_samples_unusable_until_cleared() {
    let mut s = started();
    assert!(s.attitude().roll_usable);
    let at = in_ms(&s, 100);
    s.b.rig
        .schedule(at, MockFault::ImuInvalidAttitude(true))
        .unwrap();
    s.b.rig
        .schedule(
            at.add_nanos(300_000_000),
            MockFault::ImuInvalidAttitude(false),
        )
        .unwrap();
    assert!(s.run_until(0.5, |s| !s.attitude().roll_usable));
    let bad = latest(&s.imu.attitude).unwrap();
    // Switched at the scheduled rig time, not before.
    assert!(
        bad.value.received_ns >= at.as_nanos(),
        "{bad:?} before {at}"
    );
    assert!(!bad.value.solution_status.attitude_valid());
    assert!(s.run_until(1.0, |s| s.attitude().roll_usable));
    s.stop();
}

#[test]
fn fault_imu_stuck_freezes_the_values_while_time_stamps_go_on() {
    let mut s = started();
    s.run(0.1, |_| {});
    assert!(
        s.attitude().unchanged_samples < 2,
        "live noisy values change"
    );
    s.b.rig.inject(MockFault::ImuStuck(true)).unwrap();
    assert!(s.run_until(1.0, |s| s.attitude().unchanged_samples >= 40));
    let a = s.attitude();
    s.run(0.1, |_| {});
    let b = s.attitude();
    assert_eq!(a.roll_rad, b.roll_rad);
    assert!(b.device_time_us > a.device_time_us, "time stamps go on");
    s.b.rig.inject(MockFault::ImuStuck(false)).unwrap();
    assert!(s.run_until(1.0, |s| s.attitude().unchanged_samples == 0));
    s.stop();
}

#[test]
fn fault_daq_timeout_is_a_link_failure_then_silence_and_a_reopen() {
    let mut s = started();
    let before = s.daq_counters();
    s.b.rig.inject(MockFault::DaqTimeout(true)).unwrap();
    assert!(s.run_until(1.5, |s| s.daq_counters().timeouts >= before.timeouts + 10));
    let c = s.daq_counters();
    assert_eq!(c.last_fault, PollFault::Link(LinkFailureKind::Timeout));
    assert_eq!(c.exceptions, before.exceptions);
    assert!(s.lvdt_status().silent);
    // Ten timeouts in a row close and reopen the port.
    assert!(s.run_until(1.0, |s| s.lvdt_status().disconnects >= 1));
    s.b.rig.inject(MockFault::DaqTimeout(false)).unwrap();
    let readings = s.daq_counters().readings;
    assert!(s.run_until(2.0, |s| {
        let st = s.lvdt_status();
        st.link == LinkState::Connected && !st.silent && s.daq_counters().readings > readings + 3
    }));
    assert!(s.b.rig.daq_emulator_stats().unwrap().unanswered >= 10);
    s.stop();
}

#[test]
fn fault_daq_exception_is_the_device_refusing_not_a_link_failure() {
    let mut s = started();
    let before = s.daq_counters();
    s.b.rig.inject(MockFault::DaqException(Some(0x04))).unwrap();
    assert!(s.run_until(1.0, |s| s.daq_counters().exceptions
        >= before.exceptions + 10));
    let c = s.daq_counters();
    assert_eq!(
        c.last_fault,
        PollFault::Exception(ExceptionCode::SERVER_DEVICE_FAILURE)
    );
    assert_eq!(c.link_failures(), before.link_failures());
    // No valid reading: silent, but the link stays up (the device is alive and said no).
    assert!(s.run_until(0.5, |s| s.lvdt_status().silent));
    let st = s.lvdt_status();
    assert_eq!(st.link, LinkState::Connected);
    assert_eq!(st.disconnects, 0);
    s.b.rig.inject(MockFault::DaqException(None)).unwrap();
    assert!(s.run_until(1.0, |s| !s.lvdt_status().silent));
    s.stop();
}

#[test]
fn fault_lvdt_stuck_shows_as_unchanged_polls() {
    let mut s = started();
    s.run(0.1, |_| {});
    assert!(
        s.lvdt_sample().unchanged_polls < 3,
        "live noisy values change"
    );
    s.b.rig.inject(MockFault::LvdtStuck(true)).unwrap();
    assert!(s.run_until(1.0, |s| s.lvdt_sample().unchanged_polls >= 20));
    assert!(
        s.lvdt_sample().valid,
        "a stuck value still looks valid on its own"
    );
    s.b.rig.inject(MockFault::LvdtStuck(false)).unwrap();
    assert!(s.run_until(1.0, |s| s.lvdt_sample().unchanged_polls == 0));
    s.stop();
}

#[test]
fn sensor_faults_need_the_emulators() {
    let mut b = Bench::new();
    assert!(matches!(
        b.rig.inject(MockFault::ImuUnplug),
        Err(MockRigError::SensorsNotStarted { .. })
    ));
    // Scheduled ones that come due without emulators are skipped and counted.
    b.rig
        .schedule(RigTime::from_millis(4), MockFault::DaqTimeout(true))
        .unwrap();
    b.run(5);
    assert_eq!(b.rig.sensor_faults_skipped(), 1);
    assert_eq!(b.rig.faults_applied(), 0);
    assert!(matches!(
        b.rig.inject(MockFault::ImuCrcErrors { probability: 1.5 }),
        Err(MockRigError::InvalidOption { .. })
    ));
}

/// A frozen sensor whose link drops and comes back is still frozen: the readers keep the
/// last value and its repeat count across the reconnect, so the daemon's frozen-sensor
/// time (SAF-010 / SAF-012 via `safety.*_frozen_ms`) does not restart at a reopen. Each
/// count is read at the first sample after the reconnect, where a count restarted by the
/// reconnect would be 0 or 1.
#[test]
fn a_stuck_sensor_keeps_its_unchanged_count_across_a_reconnect() {
    let mut s = started();
    s.b.rig.inject(MockFault::ImuStuck(true)).unwrap();
    s.b.rig.inject(MockFault::LvdtStuck(true)).unwrap();
    assert!(s.run_until(1.0, |s| s.attitude().unchanged_samples >= 40
        && s.lvdt_sample().unchanged_polls >= 20));
    // IMU: unplugged and replugged (a new pty behind the same path).
    let at = in_ms(&s, 10);
    s.b.rig.schedule(at, MockFault::ImuUnplug).unwrap();
    s.b.rig
        .schedule(at.add_nanos(300_000_000), MockFault::ImuReplug)
        .unwrap();
    assert!(s.run_until(1.0, |s| s.imu_status().disconnects >= 1));
    let imu_before = s.attitude().unchanged_samples;
    let writes = s.imu.attitude.writes();
    assert!(s.run_until(3.0, |s| s.imu_status().connects >= 2
        && s.imu.attitude.writes() > writes));
    let imu_after = s.attitude().unchanged_samples;
    assert!(imu_after > imu_before, "{imu_before} → {imu_after}");
    // DAQ: silent until the reader reopens the port, then answering again.
    s.b.rig.inject(MockFault::DaqTimeout(true)).unwrap();
    assert!(s.run_until(2.0, |s| s.lvdt_status().disconnects >= 1));
    let lvdt_before = s.lvdt_sample().unchanged_polls;
    let readings = s.daq_counters().readings;
    s.b.rig.inject(MockFault::DaqTimeout(false)).unwrap();
    assert!(s.run_until(3.0, |s| s.daq_counters().readings > readings));
    let lvdt_after = s.lvdt_sample().unchanged_polls;
    assert!(lvdt_after > lvdt_before, "{lvdt_before} → {lvdt_after}");
    s.stop();
}
