//! The control tick allocates nothing, in any state: a counting global allocator watches
//! start-up, engage, a run, a stop and park, a sensor fault with its controlled park, a drive
//! fault with its quick stop, an e-stop, fault resets, a bus-off and a setpoint-rule trip — tens
//! of thousands of ticks, together with the mock drives and the boom truth stepping beside
//! them.

#[path = "../it/control/util.rs"]
#[allow(dead_code)] // the control tests' bench (tests/it/control): this test uses part of it
mod util;

use crate::counting_alloc::allocations_during;
use rigd::control::{Command, ControlState, PreparedRun, RunKind};
use rigd::kinematics::Pose;
use rigd::mock::DriveInjection;

#[test]
fn the_tick_allocates_nothing_in_any_state() {
    let mut b = util::Bench::new();
    b.reports.reserve(200_000);
    b.events.reserve(10_000);
    // Runs are prepared (and boxed) outside the counted section, as the daemon does.
    // The first on its own suspension parameter set: the engage switches the model to it,
    // and the next engage back to the config's.
    let runs: Vec<Box<PreparedRun>> = (0..4)
        .map(|k| {
            let run = b.sine_run(6.0, 0.4, 0.02, 0.01);
            Box::new(if k == 0 {
                run.with_model_params(rigd::physics::SuspensionParams::optimum())
                    .unwrap()
            } else {
                run
            })
        })
        .collect();
    let dt = b.cfg.control_period_s();
    let bad = Box::new(PreparedRun::bypass_preflight(
        b.cl.run_rig(),
        RunKind::Signal,
        (0..5000)
            .map(|k| Pose {
                heave_m: if k >= 200 { 0.01 } else { 0.0 } + 0.0 * dt,
                ..Pose::NEUTRAL
            })
            .collect(),
    ));
    let mut runs = runs.into_iter();
    let master_endpoint = b.cl.io().transport().id();

    let (allocations, ticks) = allocations_during(|| {
        let start = b.reports.len();
        // Start-up to Parked.
        b.until_state(3000, ControlState::Parked);
        b.step(20);
        // A run, stopped half-way: engage, fade-in, steady, controlled park.
        b.send(Command::StartRun(runs.next().unwrap()));
        b.until_state(6000, ControlState::Running);
        b.step(1500);
        b.send(Command::Stop);
        b.until_state(8000, ControlState::Parked);
        // A sensor fault mid-run: controlled park, latched, reset.
        b.send(Command::StartRun(runs.next().unwrap()));
        b.until_state(6000, ControlState::Running);
        b.step(300);
        b.feed.lvdt_on = false;
        b.until_state(8000, ControlState::Fault);
        b.feed.lvdt_on = true;
        b.step(10);
        b.send(Command::ResetFault);
        b.until_state(1000, ControlState::Parked);
        // A drive fault mid-run: quick stop, fault reset of the drive.
        b.send(Command::StartRun(runs.next().unwrap()));
        b.until_state(6000, ControlState::Running);
        b.step(300);
        let now = b.now();
        b.drives
            .drive_mut(2)
            .inject(DriveInjection::Fault { code: 0x3220 }, now);
        b.until_state(100, ControlState::Fault);
        b.step(1500);
        b.send(Command::ResetFault);
        b.until_state(2000, ControlState::Parked);
        // The quick stop left the platform mid-stroke: back to park.
        b.step(5);
        b.send(Command::Stop);
        b.until_state(10, ControlState::Parking);
        b.until_state(8000, ControlState::Parked);
        // A run that bypassed pre-flight: SAF-002 trips.
        b.step(5);
        b.send(Command::StartRun(bad));
        b.until_state(6000, ControlState::Running);
        b.until_state(8000, ControlState::Fault);
        b.step(2000);
        b.send(Command::ResetFault);
        b.until_state(1000, ControlState::Parked);
        b.step(5);
        b.send(Command::Stop);
        b.step(8000);
        // E-stop mid-run, reset.
        b.send(Command::StartRun(runs.next().unwrap()));
        b.until_state(6000, ControlState::Running);
        b.step(200);
        b.send(Command::EStop);
        b.step(50);
        b.send(Command::ResetFault);
        b.until_state(1000, ControlState::Parked);
        // Bus-off while parked, recovered, reset.
        b.bus.inject_bus_off(master_endpoint);
        b.step(20);
        b.bus.recover(master_endpoint);
        b.step(200);
        b.send(Command::ResetFault);
        b.step(500);
        b.reports.len() - start
    });
    assert!(ticks > 20_000, "{ticks}");
    assert_eq!(allocations, 0, "{allocations} allocations in {ticks} ticks");
    // The scenario really went through the states it claims.
    let states = b.states();
    for s in [
        ControlState::Engaging,
        ControlState::Running,
        ControlState::Parking,
        ControlState::Fault,
        ControlState::EStopped,
    ] {
        assert!(states.contains(&s), "{s:?} never reached: {states:?}");
    }
}
