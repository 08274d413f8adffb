//! `MockRig::step` allocates nothing: a counting global allocator (its own test binary)
//! watches 5 000 ticks of the master and the rig with a moving platform (FK, boom truth,
//! sensor truth), a boom release, and drive and bus faults from the rig's schedule.

// A global allocator cannot be written without `unsafe`; this test binary is the only place.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use rigd::config::RigConfig;
use rigd::drivers::cia402::{Cia402Master, MasterConfig, MasterPhase, PowerMode};
use rigd::hw::{Clock, MockClock};
use rigd::kinematics::{Hexapod, Pose};
use rigd::mock::{BoomRelease, CanNode, MockFault, MockRig, MockRigOptions};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    // Only the test's own thread counts: the test harness allocates on its threads meanwhile.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn counting() -> bool {
    COUNTING.try_with(Cell::get).unwrap_or(false)
}

// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if counting() {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if counting() {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn five_thousand_rig_steps_without_an_allocation() {
    let cfg =
        RigConfig::from_toml_str("mock", include_str!("../rig-configs/mock-rig.toml")).unwrap();
    let mut options = MockRigOptions::from_config(&cfg).unwrap();
    options.initial_pose = Pose::NEUTRAL;
    let mut rig = MockRig::new(&cfg, options).unwrap();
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

    COUNTING.set(true);
    for k in 0..5_000 {
        if k == 1_000 {
            rig.release(BoomRelease::Roll { roll_rad: 0.05 }).unwrap();
        }
        tick(&mut master, &mut rig, k);
    }
    COUNTING.set(false);
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst), 0);
    // The counter itself works.
    COUNTING.set(true);
    std::hint::black_box(vec![1u8; 4]);
    COUNTING.set(false);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > 0);
    assert_eq!(rig.faults_applied(), 3);
    assert_eq!(rig.platform().fk_failures(), 0);
    assert!(rig.truth().boom.theta_rad.abs() > 0.0);
}
