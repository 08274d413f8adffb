//! The CiA 402 master's per-tick calls and the mock drives' step allocate nothing: a counting
//! global allocator watches 10 000 enabled ticks with moving targets, EMCY traffic and a
//! bus-off episode.

use crate::counting_alloc::allocations_during;

use rigd::config::RigConfig;
use rigd::drivers::cia402::{Cia402Master, MasterConfig, MasterPhase, PowerMode};
use rigd::hw::{Clock, MockClock};
use rigd::mock::{DriveInjection, Injection, MockCanBus, MockDriveSet};

#[test]
fn ten_thousand_ticks_without_an_allocation() {
    let cfg =
        RigConfig::from_toml_str("mock", include_str!("../../rig-configs/mock-rig.toml")).unwrap();
    let bus = MockCanBus::new();
    let master_ep = bus.endpoint("master");
    let master_id = master_ep.id();
    let mut master = Cia402Master::new(master_ep, MasterConfig::from_rig(&cfg)).unwrap();
    let mut drives = MockDriveSet::from_rig(&bus, &cfg, &[1.70; 6]);
    let clock = MockClock::new();
    let period = 2_000_000;
    let tick = |master: &mut Cia402Master<_>, drives: &mut MockDriveSet, k: u64| {
        let now = clock.now();
        master.poll(now);
        while master.pop_event().is_some() {}
        let l = 1.70 + 0.02 * (k as f64 * 0.002 * std::f64::consts::PI).sin();
        let _ = master.write_targets(&[l; 6]);
        master.send_cycle(now);
        drives.step(now);
        clock.advance_nanos(period);
    };
    master.start(clock.now());
    let mut k = 0;
    while master.phase() == MasterPhase::Starting {
        tick(&mut master, &mut drives, 0);
    }
    master.enable(clock.now()).unwrap();
    while master.mode() != PowerMode::Enabled {
        tick(&mut master, &mut drives, 0);
    }
    // Faults along the way (scheduled before counting: scheduling may allocate).
    let t0 = clock.now();
    drives.schedule(
        t0.add_nanos(4_000_000_000),
        Injection::Drive {
            leg: 2,
            fault: DriveInjection::Fault { code: 0x3220 },
        },
    );
    drives.schedule(
        t0.add_nanos(8_000_000_000),
        Injection::BusOff {
            endpoint: master_id,
        },
    );
    drives.schedule(
        t0.add_nanos(8_100_000_000),
        Injection::BusRecover {
            endpoint: master_id,
        },
    );

    let (allocations, ()) = allocations_during(|| {
        for _ in 0..10_000 {
            k += 1;
            tick(&mut master, &mut drives, k);
        }
    });
    assert_eq!(allocations, 0);
    // The counter itself works.
    let (allocations, _) = allocations_during(|| std::hint::black_box(vec![k; 4]));
    assert!(allocations > 0);
    assert!(clock.now() > t0.add_nanos(19_000_000_000));
    assert_eq!(
        drives.drive(2).power_state(),
        rigd::drivers::cia402::PowerState::Fault
    );
    assert!(master.counters().send_failures > 0, "bus-off happened");
}
