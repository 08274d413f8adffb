//! Start-up of all six drives to NMT operational, then the enable sequence to Operation
//! enabled, checked frame by frame against the notes (sections 2–5, 7.6).

use rigd::drivers::cia402::error::Waiting;
use rigd::drivers::cia402::{
    Error, MasterEvent, MasterPhase, PowerState, SdoAbortCode, StartupStage,
};
use rigd::hw::RigTime;

use super::util::*;

/// The SDO requests the master must send to node 1 of the reference rig (500 Hz; 17-bit
/// encoder on a 5 mm lead: 26 214 400 counts/m; stroke 1.40..2.00 m), written from the
/// notes' byte layout: command, index LE, sub-index, data LE.
const NODE1_SDO: [&str; 32] = [
    "601 [8] 40 00 10 00 00 00 00 00", // read 0x1000 device type
    "601 [8] 40 41 60 00 00 00 00 00", // read 0x6041 statusword: motor unpowered
    "601 [8] 2F 60 60 00 08 00 00 00", // 0x6060 = 8 (CSP)
    "601 [8] 40 61 60 00 00 00 00 00", // read 0x6061
    "601 [8] 2F C2 60 01 02 00 00 00", // 0x60C2:01 = 2
    "601 [8] 2F C2 60 02 FD 00 00 00", // 0x60C2:02 = -3 → 2 ms
    "601 [8] 23 06 10 00 D0 07 00 00", // 0x1006 = 2000 µs
    "601 [8] 2B 17 10 00 14 00 00 00", // 0x1017 = 20 ms
    "601 [8] 23 16 10 01 1E 00 7F 00", // 0x1016:01 = node 127, 30 ms
    "601 [8] 2B 07 60 00 03 00 00 00", // 0x6007 = 3 quick stop
    "601 [8] 2B 5A 60 00 02 00 00 00", // 0x605A = 2
    "601 [8] 23 65 60 00 00 00 02 00", // 0x6065 = 5 mm = 131072 counts
    "601 [8] 2B 66 60 00 14 00 00 00", // 0x6066 = 20 ms
    "601 [8] 23 7D 60 01 00 00 00 00", // 0x607D:01 = 0 (1.40 m)
    "601 [8] 23 7D 60 02 00 00 F0 00", // 0x607D:02 = 15728640 (2.00 m)
    "601 [8] 23 00 14 01 01 02 00 80", // RPDO1 COB-ID invalid
    "601 [8] 2F 00 16 00 00 00 00 00", // mapping count 0
    "601 [8] 23 00 16 01 10 00 40 60", // 0x60400010 controlword
    "601 [8] 23 00 16 02 20 00 7A 60", // 0x607A0020 target position
    "601 [8] 2F 00 16 00 02 00 00 00", // mapping count 2
    "601 [8] 2F 00 14 02 01 00 00 00", // transmission type 1
    "601 [8] 2B 00 14 05 14 00 00 00", // event timer 20 ms
    "601 [8] 23 00 14 01 01 02 00 00", // RPDO1 valid at 0x201
    "601 [8] 23 00 18 01 81 01 00 80", // TPDO1 COB-ID invalid
    "601 [8] 2F 00 1A 00 00 00 00 00",
    "601 [8] 23 00 1A 01 10 00 41 60", // 0x60410010 statusword
    "601 [8] 23 00 1A 02 20 00 64 60", // 0x60640020 position actual
    "601 [8] 2F 00 1A 00 02 00 00 00",
    "601 [8] 2F 00 18 02 01 00 00 00", // every SYNC
    "601 [8] 23 00 18 01 81 01 00 00", // TPDO1 valid at 0x181
    "601 [8] 23 01 18 01 81 02 00 80", // TPDO2 disabled
    "",
];

#[test]
fn all_six_start_with_the_exact_nmt_and_sdo_frames() {
    let mut rig = Rig::new();
    let ticks = rig.start();
    // ~32 SDO round trips of one tick each plus boot-up and NMT start.
    assert!(ticks < 60, "start-up took {ticks} ticks");
    assert!(rig.has_event(|e| *e == MasterEvent::StartupComplete));
    let log = rig.take_log();
    let expected: Vec<_> = NODE1_SDO
        .iter()
        .filter(|s| !s.is_empty())
        .map(|s| frame(s))
        .collect();
    assert_eq!(with_id(&log, 0x601), expected);
    // Every write was confirmed, every read answered with the value required.
    let responses = with_id(&log, 0x581);
    assert_eq!(responses.len(), expected.len());
    assert_eq!(responses[0], frame("581 [8] 43 00 10 00 92 01 02 00"));
    // Switch on disabled after boot-up (statusword 0x0040 in the low word).
    assert_eq!(responses[1].data()[..5], [0x4B, 0x41, 0x60, 0x00, 0x40]);
    assert_eq!(responses[3], frame("581 [8] 4F 61 60 00 08 00 00 00"));
    for (req, resp) in expected.iter().zip(&responses) {
        assert_eq!(req.data()[1..4], resp.data()[1..4], "response to {req}");
        if req.data()[0] != 0x40 {
            assert_eq!(resp.data()[0], 0x60, "download of {req} confirmed");
        }
    }
    // NMT: reset communication before anything else, start after the last SDO.
    let pos = |f: &rigd::hw::CanFrame| log.iter().position(|l| l.frame == *f).unwrap();
    for node in 1..=6u8 {
        let reset = frame(&format!("000 [2] 82 {node:02X}"));
        let boot = frame(&format!("{:03X} [1] 00", 0x700 + u16::from(node)));
        let start = frame(&format!("000 [2] 01 {node:02X}"));
        let first_sdo = with_id(&log, 0x600 + u16::from(node))[0];
        let last_sdo = *with_id(&log, 0x600 + u16::from(node)).last().unwrap();
        assert!(pos(&reset) < pos(&boot) && pos(&boot) < pos(&first_sdo));
        assert!(log.iter().rposition(|l| l.frame == last_sdo).unwrap() < pos(&start));
    }
    // The drives hold what was written.
    for d in rig.drives.drives() {
        assert_eq!(d.read_object(0x6061, 0), Ok(8));
        assert_eq!(d.read_object(0x1006, 0), Ok(2000));
        assert_eq!(d.read_object(0x60C2, 2), Ok(0xFD));
        assert_eq!(d.read_object(0x1016, 1), Ok((127 << 16) | 30));
        assert_eq!(d.read_object(0x1A00, 0), Ok(2));
        assert_eq!(d.read_object(0x1801, 1).map(|v| v >> 31), Ok(1));
        assert_eq!(
            d.nmt_state(),
            Some(rigd::drivers::cia402::NmtState::Operational)
        );
        assert_eq!(d.power_state(), PowerState::SwitchOnDisabled);
    }
    for leg in 0..6 {
        assert_eq!(rig.master.drive(leg).startup, StartupStage::Done);
        let fb = rig.master.leg_feedback(leg);
        assert!(fb.valid);
        assert!((fb.position_m - NEUTRAL_M).abs() < 1e-6);
    }
    assert_eq!(rig.drives.violations().count(), 0);
}

#[test]
fn enable_runs_shutdown_switch_on_enable_in_lock_step() {
    let mut rig = Rig::new();
    rig.start();
    rig.take_log();
    let ticks = rig.enable();
    assert!(ticks <= 6, "enable took {ticks} ticks");
    assert!(rig.has_event(|e| *e == MasterEvent::Enabled));
    let log = rig.take_log();
    for node in 1..=6 {
        assert_eq!(
            controlwords(&log, node),
            [0x0006, 0x0007, 0x000F],
            "node {node}"
        );
    }
    for (leg, d) in rig.drives.drives().iter().enumerate() {
        assert_eq!(d.power_state(), PowerState::OperationEnabled);
        let sw = rig.master.leg_feedback(leg).statusword.0;
        assert_eq!(sw & 0x006F, 0x0027);
        assert_ne!(sw & 0x1000, 0, "bit 12: follows the command");
    }
    // Before start-up completes, RPDOs carry 0x0000 (disable voltage).
    let mut rig = Rig::new();
    rig.start();
    let log = rig.take_log();
    assert!(controlwords(&log, 1).iter().all(|&c| c == 0));
    assert_eq!(rig.drives.violations().count(), 0);
}

#[test]
fn enabling_causes_no_jump() {
    let mut b = RigBuilder::new();
    b.initial_lengths_m = [1.50, 1.55, 1.62, 1.75, 1.83, 1.91];
    let initial = b.initial_lengths_m;
    let mut rig = b.build();
    rig.start();
    let before: Vec<i32> = rig
        .drives
        .drives()
        .iter()
        .map(|d| d.position_counts())
        .collect();
    rig.take_log();
    rig.enable();
    for _ in 0..200 {
        rig.tick(None);
    }
    let log = rig.take_log();
    for (leg, d) in rig.drives.drives().iter().enumerate() {
        assert_eq!(d.position_counts(), before[leg], "leg {}", leg + 1);
        // Every RPDO target equals the drive's own position: enabling commanded no motion.
        for f in with_id(&log, 0x201 + leg as u16) {
            let target = i32::from_le_bytes([f.data()[2], f.data()[3], f.data()[4], f.data()[5]]);
            assert_eq!(target, before[leg]);
        }
        assert!((rig.master.last_target_m(leg) - initial[leg]).abs() < 1e-7);
    }
    assert_eq!(
        rig.drives.violations().count(),
        0,
        "{:?}",
        rig.drives.violations().collect::<Vec<_>>()
    );
}

#[test]
fn sdo_abort_fails_start_up_with_node_and_object() {
    let mut b = RigBuilder::new();
    b.edit_drive = Box::new(|leg, d| {
        if leg == 2 {
            d.sdo_aborts.push(rigd::mock::SdoAbortRule {
                index: 0x60C2,
                subindex: Some(1),
                code: SdoAbortCode::ObjectDoesNotExist,
            });
        }
    });
    let mut rig = b.build();
    rig.master.start(rig.now());
    rig.run_until(200, |r| r.master.phase() != MasterPhase::Starting);
    let expected = Error::SdoAbort {
        node: 3,
        index: 0x60C2,
        subindex: 1,
        code: SdoAbortCode::ObjectDoesNotExist,
    };
    assert_eq!(
        rig.master.phase(),
        MasterPhase::Failed {
            leg: 2,
            error: expected
        }
    );
    assert!(rig.has_event(|e| *e
        == MasterEvent::StartupFailed {
            leg: 2,
            error: expected
        }));
    assert_eq!(
        expected.to_string(),
        "SDO abort 0x06020000 (object does not exist): node 3, object 0x60C2:01"
    );
    // The abort went over the wire as the notes' abort frame.
    let log = rig.take_log();
    assert!(with_id(&log, 0x583).contains(&frame("583 [8] 80 C2 60 01 00 00 02 06")));
    // All six were stopped: no NMT start to anyone.
    assert!(
        !log.iter()
            .any(|l| l.frame.id() == 0 && l.frame.data()[0] == 0x01)
    );
    assert_eq!(rig.master.drive(0).startup, StartupStage::Aborted);
    assert!(rig.master.enable(rig.now()).is_err());
}

#[test]
fn a_silent_drive_fails_start_up_with_an_sdo_timeout() {
    let mut rig = Rig::new();
    // Drive 2 boots (5 ms) and then says nothing more.
    rig.drives
        .drive_mut(1)
        .schedule(RigTime::from_millis(7), rigd::mock::DriveInjection::Silent);
    rig.master.start(rig.now());
    let ticks = rig.run_until(200, |r| r.master.phase() != MasterPhase::Starting);
    let MasterPhase::Failed { leg, error } = rig.master.phase() else {
        panic!("{:?}", rig.master.phase())
    };
    assert_eq!(leg, 1);
    assert_eq!(
        error,
        Error::SdoTimeout {
            node: 2,
            index: 0x1000,
            subindex: 0,
            timeout_ms: 100
        }
    );
    // 100 ms = 50 ticks after the request at ~4 ticks.
    assert!((50..60).contains(&ticks), "{ticks}");
}

#[test]
fn mode_display_lag_is_waited_for_and_bounded() {
    let mut b = RigBuilder::new();
    b.edit_drive = Box::new(|_, d| d.mode_display_delay_ns = 20_000_000);
    let mut rig = b.build();
    rig.start();
    // 0x6061 was read several times before it showed 8.
    let reads = with_id(&rig.take_log(), 0x601)
        .iter()
        .filter(|f| f.data()[..4] == [0x40, 0x61, 0x60, 0x00])
        .count();
    assert!(reads >= 10, "{reads}");

    let mut b = RigBuilder::new();
    b.edit_drive = Box::new(|leg, d| {
        if leg == 4 {
            d.mode_display_delay_ns = 10_000_000_000;
        }
    });
    let mut rig = b.build();
    rig.master.start(rig.now());
    rig.run_until(1000, |r| r.master.phase() != MasterPhase::Starting);
    assert_eq!(
        rig.master.phase(),
        MasterPhase::Failed {
            leg: 4,
            error: Error::SdoUnexpectedValue {
                node: 5,
                index: 0x6061,
                subindex: 0,
                value: 0,
                expected: 8
            }
        }
    );
}

#[test]
fn a_drive_that_never_boots_times_out() {
    let mut b = RigBuilder::new();
    b.edit_drive = Box::new(|leg, d| {
        if leg == 5 {
            d.boot_delay_ns = 60_000_000_000;
        }
    });
    let mut rig = b.build();
    rig.master.start(rig.now());
    rig.run_until(1200, |r| r.master.phase() != MasterPhase::Starting);
    assert_eq!(
        rig.master.phase(),
        MasterPhase::Failed {
            leg: 5,
            error: Error::Timeout {
                node: 6,
                what: Waiting::BootUp,
                timeout_ms: 2000
            }
        }
    );
}

#[test]
fn tpdo2_is_configured_when_asked_for() {
    let mut b = RigBuilder::new();
    b.edit_master = Box::new(|m| m.tpdo2_every_nth_sync = Some(4));
    let mut rig = b.build();
    rig.start();
    rig.enable();
    rig.take_log();
    let target = [NEUTRAL_M + 0.01; 6];
    for _ in 0..100 {
        rig.tick(Some(&target));
    }
    let log = rig.take_log();
    let n = with_id(&log, 0x281).len();
    assert!((24..=26).contains(&n), "TPDO2 every 4th of 100 SYNCs: {n}");
    let fb = rig.master.leg_feedback(0);
    let fe = fb.following_error_m.unwrap();
    assert!(fe.abs() < 0.001, "settled: {fe}");
    assert!(fb.velocity_m_per_s.unwrap().abs() < 0.01);
}

#[test]
fn a_drive_whose_motor_is_powered_is_not_configured() {
    // Started and enabled, then a start-up again (as a reset would, were the drives on):
    // each drive answers its statusword read with its power on, and nothing is written.
    let mut rig = Rig::started_and_enabled();
    rig.take_log();
    rig.master.start(rig.now());
    rig.run_until(200, |r| r.master.phase() != MasterPhase::Starting);
    let MasterPhase::Failed { leg, error } = rig.master.phase() else {
        panic!("{:?}", rig.master.phase())
    };
    let Error::PoweredAtStartup { node, statusword } = error else {
        panic!("{error:?}")
    };
    assert_eq!(usize::from(node), leg + 1);
    let state = rigd::drivers::cia402::Statusword(statusword)
        .state()
        .unwrap();
    assert!(
        matches!(
            state,
            PowerState::OperationEnabled | PowerState::QuickStopActive
        ),
        "{state:?}"
    );
    assert!(
        error.to_string().contains("must be switched off"),
        "{error}"
    );
    // The failed drive got its two reads and no write.
    let log = rig.take_log();
    let requests = with_id(&log, 0x600 + u16::from(node));
    assert!(requests.iter().all(|f| f.data()[0] == 0x40), "{requests:?}");
}

#[test]
fn a_drive_rebooting_while_the_others_still_start_fails_the_start_up() {
    let mut b = RigBuilder::new();
    b.edit_drive = Box::new(|leg, d| {
        if leg == 5 {
            d.boot_delay_ns = 400_000_000;
        }
    });
    let mut rig = b.build();
    rig.master.start(rig.now());
    rig.run_until(200, |r| r.master.drive(0).startup == StartupStage::Done);
    let now = rig.now();
    rig.drives
        .drive_mut(0)
        .inject(rigd::mock::DriveInjection::PowerCycle, now);
    rig.run_until(100, |r| r.master.phase() != MasterPhase::Starting);
    assert_eq!(
        rig.master.phase(),
        MasterPhase::Failed {
            leg: 0,
            error: Error::RebootedDuringStartup { node: 1 }
        }
    );
}
