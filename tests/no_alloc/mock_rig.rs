//! `MockRig::step` allocates nothing: a counting global allocator watches 5 000 ticks of the
//! master and the rig with a moving platform (FK, boom truth, sensor truth), a boom release,
//! and drive and bus faults from the rig's schedule — and the same with the sensors in
//! lock-step (IMU frames and Modbus RTU polls through simulated lines into the real
//! decoders), with sensor faults.

use crate::counting_alloc::allocations_during;

use rigd::config::RigConfig;
use rigd::drivers::cia402::{Cia402Master, MasterConfig, MasterPhase, PowerMode};
use rigd::hw::{Clock, MockClock};
use rigd::kinematics::{Hexapod, Pose};
use rigd::mock::{BoomRelease, CanNode, MockFault, MockRig, MockRigOptions};

#[test]
fn five_thousand_rig_steps_without_an_allocation() {
    steps_without_an_allocation(false);
}

#[test]
fn five_thousand_rig_steps_with_lockstep_sensors_without_an_allocation() {
    steps_without_an_allocation(true);
}

#[allow(clippy::unwrap_used)] // test set-up: a failure stops the test there
fn steps_without_an_allocation(lockstep: bool) {
    let cfg =
        RigConfig::from_toml_str("mock", include_str!("../../rig-configs/mock-rig.toml")).unwrap();
    let mut options = MockRigOptions::from_config(&cfg).unwrap();
    options.initial_pose = Pose::NEUTRAL;
    let mut rig = MockRig::new(&cfg, options).unwrap();
    let sensors = lockstep.then(|| rig.start_lockstep_sensors().unwrap());
    let mut master = Cia402Master::new(
        rig.take_can_endpoint().unwrap(),
        MasterConfig::from_rig(&cfg),
    )
    .unwrap();
    let hexapod = Hexapod::from_config(&cfg);
    let clock = MockClock::new();
    let period = 2_000_000;
    let tick = |master: &mut Cia402Master<_>, rig: &mut MockRig, k: u64| {
        let now = clock.now();
        master.poll(now);
        while master.pop_event().is_some() {}
        let t = k as f64 * 0.002;
        let pose = Pose {
            heave_m: 0.03 * (t * 2.0).sin(),
            roll_rad: 0.03 * (t * 1.3).sin(),
            ..Pose::NEUTRAL
        };
        let _ = master.write_targets(&hexapod.inverse(&pose));
        master.send_cycle(now);
        rig.step(now);
        clock.advance_nanos(period);
    };
    master.start(clock.now());
    while master.phase() == MasterPhase::Starting {
        tick(&mut master, &mut rig, 0);
    }
    master.enable(clock.now()).unwrap();
    while master.mode() != PowerMode::Enabled {
        tick(&mut master, &mut rig, 0);
    }
    // Faults scheduled before counting (scheduling may allocate).
    let t0 = clock.now();
    rig.schedule(
        t0.add_nanos(3_000_000_000),
        MockFault::DriveFault {
            leg: 3,
            code: 0x2310,
        },
    )
    .unwrap();
    rig.schedule(
        t0.add_nanos(6_000_000_000),
        MockFault::CanBusOff {
            node: CanNode::Master,
        },
    )
    .unwrap();
    rig.schedule(
        t0.add_nanos(6_200_000_000),
        MockFault::CanBusRecover {
            node: CanNode::Master,
        },
    )
    .unwrap();
    if lockstep {
        for (at_s, fault) in [
            (1.0, MockFault::ImuCrcErrors { probability: 0.3 }),
            (1.5, MockFault::ImuCrcErrors { probability: 0.0 }),
            (2.0, MockFault::DaqTimeout(true)),
            (2.1, MockFault::DaqTimeout(false)),
            (4.0, MockFault::ImuUnplug),
            (4.2, MockFault::ImuReplug),
            (7.0, MockFault::DaqException(Some(0x04))),
            (7.1, MockFault::DaqException(None)),
        ] {
            rig.schedule(t0.add_nanos((at_s * 1e9) as u64), fault)
                .unwrap();
        }
    }

    let (allocations, ()) = allocations_during(|| {
        for k in 0..5_000 {
            if k == 1_000 {
                rig.release(BoomRelease::Roll { roll_rad: 0.05 }).unwrap();
            }
            tick(&mut master, &mut rig, k);
        }
    });
    assert_eq!(allocations, 0);
    if let Some(s) = &sensors {
        // The readers kept delivering to the end (after the unplug and the DAQ faults).
        let end_ns = clock.now().as_nanos();
        let imu = s.imu.attitude.read().unwrap().unwrap().value.received_ns;
        let lvdt = s.lvdt.sample.read().unwrap().unwrap().value.received_ns;
        assert!(end_ns - imu < 10_000_000, "imu last at {imu}, now {end_ns}");
        assert!(
            end_ns - lvdt < 10_000_000,
            "lvdt last at {lvdt}, now {end_ns}"
        );
        let daq = s.lvdt.counters.read().unwrap().unwrap().value;
        assert!(daq.timeouts > 0 && daq.exceptions > 0, "{daq:?}");
    }
    // The counter itself works.
    let (allocations, _) = allocations_during(|| std::hint::black_box(vec![1u8; 4]));
    assert!(allocations > 0);
    assert_eq!(rig.faults_applied(), if lockstep { 11 } else { 3 });
    assert_eq!(rig.platform().fk_failures(), 0);
    assert!(rig.truth().boom.theta_rad.abs() > 0.0);
}
