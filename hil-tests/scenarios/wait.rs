//! State-based waits: poll the daemon's status (or run list) until a condition holds, with a
//! wall-clock timeout. No scenario sleeps for a fixed time.

use std::time::{Duration, Instant};

use rigd::api::{Client, RigState, RunInfo, RunOutcome, StatusSnapshot};

use crate::rig::RigUnderTest;

/// Time between two polls.
const POLL: Duration = Duration::from_millis(10);

/// Wall-clock budget for something that takes `rig_s` seconds of rig time on `rig`, plus a
/// fixed margin for start-up work (pre-flight, plans) on a loaded machine.
pub fn budget(rig: &dyn RigUnderTest, rig_s: f64) -> Duration {
    Duration::from_secs_f64(rig_s.max(0.0) * rig.wall_per_rig_s() + 60.0)
}

/// Polls `status` until `pred` holds; panics after `timeout` with `what` and the last status.
pub async fn until(
    client: &mut Client,
    what: &str,
    timeout: Duration,
    mut pred: impl FnMut(&StatusSnapshot) -> bool,
) -> StatusSnapshot {
    let deadline = Instant::now() + timeout;
    loop {
        let s = client
            .status()
            .await
            .unwrap_or_else(|e| panic!("status while waiting for {what}: {e}"))
            .status;
        if pred(&s) {
            return s;
        }
        assert!(
            Instant::now() < deadline,
            "timed out after {timeout:?} waiting for {what}; last status: {s:#?}"
        );
        tokio::time::sleep(POLL).await;
    }
}

/// True while a drive's state is one with power on the motor.
pub fn drive_powered(state: &str) -> bool {
    state.contains("enabled") && !state.contains("disabled") || state.contains("quick_stop")
}

/// Every drive reports a state without power.
pub fn drives_off(s: &StatusSnapshot) -> bool {
    !s.drives.is_empty() && s.drives.iter().all(|d| !drive_powered(&d.state))
}

/// Parked: drives disabled, no fault, no run, both sensors live (engaging would be allowed).
pub fn parked_ready(s: &StatusSnapshot) -> bool {
    s.state == RigState::Disabled
        && s.fault.is_none()
        && s.run.is_none()
        && drives_off(s)
        && s.sensors.imu.live
        && s.sensors.lvdt.live
}

/// Waits until the rig is parked and ready to engage.
pub async fn ready(client: &mut Client, rig: &dyn RigUnderTest) -> StatusSnapshot {
    until(
        client,
        "parked with live sensors",
        budget(rig, 30.0),
        parked_ready,
    )
    .await
}

/// Waits until the current run has played at least `elapsed_s` in state `running`.
pub async fn running_for(
    client: &mut Client,
    rig: &dyn RigUnderTest,
    run_total_s: f64,
    elapsed_s: f64,
) -> StatusSnapshot {
    until(
        client,
        &format!("the run running for {elapsed_s} s"),
        budget(rig, run_total_s),
        |s| {
            s.state == RigState::Running && s.run.as_ref().is_some_and(|r| r.elapsed_s >= elapsed_s)
        },
    )
    .await
}

/// Waits until the run named `name` has ended (any outcome but `active`) and returns it.
pub async fn run_ended(
    client: &mut Client,
    rig: &dyn RigUnderTest,
    name: &str,
    rig_s: f64,
) -> RunInfo {
    listed_where(client, budget(rig, rig_s), name, "ended", |r| {
        r.outcome != RunOutcome::Active
    })
    .await
}

/// Waits until the run named `name` is listed (any outcome) and returns it.
pub async fn listed(client: &mut Client, rig: &dyn RigUnderTest, name: &str) -> RunInfo {
    listed_where(client, budget(rig, 10.0), name, "listed", |_| true).await
}

/// Polls `list_runs` until the run named `name` is listed and `accept`s, within `timeout`.
async fn listed_where(
    client: &mut Client,
    timeout: Duration,
    name: &str,
    what: &str,
    accept: impl Fn(&RunInfo) -> bool,
) -> RunInfo {
    let deadline = Instant::now() + timeout;
    loop {
        let list = client
            .list_runs(None)
            .await
            .unwrap_or_else(|e| panic!("list_runs while waiting for {name} to be {what}: {e}"));
        if let Some(r) = list.runs.iter().find(|r| r.name == name)
            && accept(r)
        {
            return r.clone();
        }
        assert!(
            Instant::now() < deadline,
            "run {name} not {what} after {timeout:?}; runs: {:#?}",
            list.runs
        );
        tokio::time::sleep(POLL).await;
    }
}

/// Waits for the state after a run: no run active, the state machine at rest in `state`
/// with every drive unpowered.
pub async fn at_rest(
    client: &mut Client,
    rig: &dyn RigUnderTest,
    state: RigState,
) -> StatusSnapshot {
    until(
        client,
        &format!("state {state} with the drives off"),
        budget(rig, 30.0),
        |s| s.state == state && s.run.is_none() && drives_off(s),
    )
    .await
}
