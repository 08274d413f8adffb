//! Operator scenarios: engage and park, every shipped drive signal, both release tests, a
//! hold, e-stop and reset, stop, a pre-flight refusal, a daemon killed mid-run.

use rigd::api::{
    Client, ErrorCode, FilePose, HoldRun, Push, ReleaseRun, ReleaseTarget, RigState, RunInfo,
    RunOutcome, RunRequest, SignalRun,
};
use rigd::kinematics::{Hexapod, Pose};
use rigd::signal::SignalSpec;

use crate::check;
use crate::rig::{self, RigUnderTest, connect, skipped};
use crate::scenario;
use crate::wait;

/// Starts `run`; panics with the daemon's answer if it is refused.
pub async fn start(client: &mut Client, run: RunRequest) -> RunInfo {
    let ack = client
        .start_run(run.clone())
        .await
        .unwrap_or_else(|e| panic!("start_run {run:?}: {e}"));
    ack.run
        .unwrap_or_else(|| panic!("start_run answered without the run: {}", ack.message))
}

/// A signal run of a shipped spec at scale 1.
pub fn signal(rig: &dyn RigUnderTest, file: &str) -> RunRequest {
    let spec = rig.signals_dir().join(file);
    RunRequest::Signal(
        SignalRun::new(spec.display().to_string(), 1.0, None, None).expect("signal run"),
    )
}

/// A hold of `pose` for `duration_s`.
pub fn hold(pose: FilePose, duration_s: f64) -> RunRequest {
    RunRequest::Hold(HoldRun::new(pose, duration_s).expect("hold run"))
}

/// Leg lengths of the rig's park pose, m.
fn park_legs_m(rig: &dyn RigUnderTest) -> [f64; 6] {
    let cfg = check::rig_config(&rig.config_path());
    Hexapod::from_config(&cfg).inverse(&Pose::from_array(cfg.park_pose))
}

/// Plays `run` to its end; expects `completed`, then parked with no fault. Returns the run.
async fn play_to_completion(
    client: &mut Client,
    rig: &dyn RigUnderTest,
    run: RunRequest,
) -> RunInfo {
    wait::ready(client, rig).await;
    let started = start(client, run).await;
    let ended = wait::run_ended(client, rig, &started.name, started.total_s + 30.0).await;
    assert_eq!(
        ended.outcome,
        RunOutcome::Completed,
        "run {} ended {:?}; status: {:#?}",
        ended.name,
        ended.outcome,
        client.status().await.map(|s| s.status)
    );
    wait::at_rest(client, rig, RigState::Disabled).await;
    ended
}

fn recording_of(run: &RunInfo) -> String {
    run.recording_path
        .clone()
        .unwrap_or_else(|| panic!("run {} has no recording", run.name))
}

/// The run's recording, read and checked complete ([`check::complete`]), with its path and
/// the rig's config.
fn complete_recording(
    rig: &dyn RigUnderTest,
    run: &RunInfo,
) -> (
    String,
    rigd::record::reader::Recording,
    rigd::config::RigConfig,
) {
    let path = recording_of(run);
    let cfg = check::rig_config(&rig.config_path());
    let rec = check::load(&path);
    check::complete(&rec, &cfg);
    (path, rec, cfg)
}

/// Engage, hold neutral for 2 s, park: the state machine passes engaging → running →
/// parking → disabled (events), the legs end at the park pose's lengths, and the recording
/// is complete.
async fn engage_and_park(rig: &mut dyn RigUnderTest) {
    let mut client = connect(rig).await;
    wait::ready(&mut client, rig).await;
    client.subscribe(Some(5.0)).await.expect("subscribe");
    let started = start(&mut client, hold(FilePose::default(), 2.0)).await;
    let mut states = Vec::new();
    let deadline = std::time::Instant::now() + wait::budget(rig, started.total_s + 30.0);
    let ended = loop {
        let push = tokio::time::timeout_at(deadline.into(), client.next_push())
            .await
            .unwrap_or_else(|_| panic!("no run_ended event; states so far {states:?}"))
            .expect("push stream");
        match push {
            Some(Push::Event(rigd::api::Event::StateChanged { to, .. })) => states.push(to),
            Some(Push::Event(rigd::api::Event::RunEnded { run, .. }))
                if run.name == started.name =>
            {
                break run;
            }
            Some(_) => {}
            None => panic!("the daemon closed the connection; states {states:?}"),
        }
    };
    assert_eq!(ended.outcome, RunOutcome::Completed);
    let s = wait::at_rest(&mut client, rig, RigState::Disabled).await;
    assert!(s.fault.is_none(), "{:?}", s.fault);
    // The run's state changes, in order (later ones may follow the run_ended event).
    let order = [RigState::Engaging, RigState::Running];
    let mut at = 0;
    for st in &states {
        if at < order.len() && *st == order[at] {
            at += 1;
        }
    }
    assert_eq!(at, order.len(), "state changes {states:?} miss {order:?}");
    let park = park_legs_m(rig);
    for d in &s.drives {
        let l = d.length_m.expect("leg length after park");
        let want = park[usize::from(d.leg) - 1];
        assert!(
            (l - want).abs() < 2e-3,
            "leg {} at {l} m after park, park pose needs {want} m",
            d.leg
        );
    }
    let (path, rec, _) = complete_recording(rig, &ended);
    for state in ["engaging", "running", "parking"] {
        assert!(
            check::ticks_in(&rec, state).count() > 0,
            "{path}: no {state} ticks"
        );
    }
    // A hold of neutral: every running tick commands neutral.
    for t in check::ticks_in(&rec, "running") {
        assert!(t.commanded.heave_m.abs() < 1e-9 && t.commanded.roll_rad.abs() < 1e-9);
    }
}
scenario!(engage_and_park, engage_and_park);

/// Plays one shipped drive signal whole: completed, parked, a complete recording whose
/// running part has one tick per trajectory sample, and a report with figures and plots.
async fn drive_signal(rig: &mut dyn RigUnderTest, file: &str) {
    let mut client = connect(rig).await;
    let ended = play_to_completion(&mut client, rig, signal(rig, file)).await;
    let cfg = check::rig_config(&rig.config_path());
    let samples = SignalSpec::load(&rig::repo_root().join("drive-signals").join(file))
        .and_then(|s| s.build_at(cfg.control_rate_hz))
        .unwrap_or_else(|e| panic!("{file}: {e}"))
        .len();
    let path = recording_of(&ended);
    let rec = check::load(&path);
    check::complete(&rec, &cfg);
    let running = check::ticks_in(&rec, "running").count();
    assert!(
        running.abs_diff(samples) <= 1,
        "{path}: {running} running ticks for a trajectory of {samples} samples"
    );
    assert!(
        check::faults(&rec).is_empty(),
        "{path}: {:?}",
        check::faults(&rec)
    );
    let report = check::report(&path);
    check::figures_present(&report, &path);
    assert!(
        report.warnings().is_empty(),
        "{path}: {:?}",
        report.warnings()
    );
    assert_eq!(report.json["drops"]["missing_ticks"], 0, "{path}");
}

macro_rules! drive_signals {
    ($($name:ident => $file:literal),+ $(,)?) => {
        /// The shipped signals that have a scenario.
        pub const SIGNAL_FILES: &[&str] = &[$($file),+];
        $(
            async fn $name(rig: &mut dyn RigUnderTest) {
                drive_signal(rig, $file).await;
            }
            scenario!($name, $name);
        )+
    };
}

drive_signals! {
    signal_heave_sine_1hz => "heave-sine-1hz.toml",
    signal_roll_sine_0_5hz => "roll-sine-0.5hz.toml",
    signal_heave_sweep => "heave-sweep-0.1-3hz.toml",
    signal_roll_sweep => "roll-sweep-0.1-3hz.toml",
    signal_iso8608_class_c => "iso8608-class-c-7kmh.toml",
    signal_iso8608_class_d => "iso8608-class-d-7kmh.toml",
    signal_hongze_replay => "hongze-synthetic-replay.toml",
}

/// Every `drive-signals/*.toml` has a scenario above, and every scenario's file exists.
#[test]
fn every_shipped_drive_signal_has_a_scenario() {
    let mut shipped: Vec<String> = std::fs::read_dir(rig::repo_root().join("drive-signals"))
        .expect("drive-signals/")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    shipped.sort();
    let mut covered: Vec<String> = SIGNAL_FILES.iter().map(|s| s.to_string()).collect();
    covered.sort();
    assert_eq!(
        shipped, covered,
        "drive signals without a scenario, or scenarios without a file"
    );
}

/// A step-release test: completed, the boom displaced as asked before the release (from
/// the IMU or the LVDT in the recording), a report on the release window.
async fn release(rig: &mut dyn RigUnderTest, target: ReleaseTarget) {
    let mut client = connect(rig).await;
    let run = RunRequest::Release(ReleaseRun::new(target, Some(10.0)).expect("release run"));
    let ended = play_to_completion(&mut client, rig, run).await;
    let (path, rec, _) = complete_recording(rig, &ended);
    assert!(
        check::faults(&rec).is_empty(),
        "{path}: {:?}",
        check::faults(&rec)
    );
    let running: Vec<_> = check::ticks_in(&rec, "running").collect();
    assert!(!running.is_empty(), "{path}: no running ticks");
    match target {
        ReleaseTarget::RollDeg(deg) => {
            let peak = running
                .iter()
                .filter(|t| t.imu.valid)
                .map(|t| t.imu.roll_rad.to_degrees())
                .fold(0.0_f64, |m, r| if r.abs() > m.abs() { r } else { m });
            assert!(
                (peak - deg).abs() < 0.1 * deg.abs() + 0.2,
                "{path}: boom roll peaked at {peak}° for a {deg}° release"
            );
        }
        ReleaseTarget::LiftMm(mm) => {
            let peak = running
                .iter()
                .filter(|t| t.lvdt.valid)
                .map(|t| t.lvdt.disp_mm)
                .fold(0.0_f64, |m, d| if d.abs() > m.abs() { d } else { m });
            assert!(
                (peak.abs() - mm.abs()).abs() < 0.1 * mm.abs() + 2.0,
                "{path}: boom centre displaced {peak} mm for a {mm} mm release"
            );
        }
    }
    let report = check::report(&path);
    check::figures_present(&report, &path);
    assert_eq!(report.json["window"]["basis"], "release", "{path}");
}

async fn release_tilt(rig: &mut dyn RigUnderTest) {
    release(rig, ReleaseTarget::RollDeg(5.7)).await;
}
scenario!(release_tilt, release_tilt);

async fn release_lift(rig: &mut dyn RigUnderTest) {
    release(rig, ReleaseTarget::LiftMm(50.0)).await;
}
scenario!(release_lift, release_lift);

/// Hold heave +50 mm, roll 2° for 3 s: every running tick commands the pose, and the
/// measured pose (FK of the leg feedback) settles on it within 1 mm and 0.05°.
async fn hold_at_pose(rig: &mut dyn RigUnderTest) {
    let mut client = connect(rig).await;
    let pose = FilePose {
        heave_m: 0.05,
        roll_deg: 2.0,
        ..FilePose::default()
    };
    let ended = play_to_completion(&mut client, rig, hold(pose, 3.0)).await;
    let (path, rec, cfg) = complete_recording(rig, &ended);
    let running: Vec<_> = check::ticks_in(&rec, "running").collect();
    let hold_ticks = (3.0 * cfg.control_rate_hz) as usize;
    assert!(
        running.len().abs_diff(hold_ticks) <= 1,
        "{path}: {} running ticks for a 3 s hold",
        running.len()
    );
    for t in &running {
        assert!(
            (t.commanded.heave_m - 0.05).abs() < 1e-9,
            "{path}: commanded {:?}",
            t.commanded
        );
        assert!((t.commanded.roll_rad.to_degrees() - 2.0).abs() < 1e-9);
    }
    // The second half: the legs have followed the engage move's end.
    for t in &running[running.len() / 2..] {
        assert!(t.measured.fk_ok, "{path}: FK failed at cycle {}", t.cycle());
        assert!(
            (t.measured.heave_m - 0.05).abs() < 1e-3,
            "{path}: measured heave {} m at cycle {}",
            t.measured.heave_m,
            t.cycle()
        );
        assert!(
            (t.measured.roll_rad.to_degrees() - 2.0).abs() < 0.05,
            "{path}: measured roll {}° at cycle {}",
            t.measured.roll_rad.to_degrees(),
            t.cycle()
        );
    }
}
scenario!(hold_at_pose, hold_at_pose);

/// The real-time path end to end: the mock daemon on the system clock, its IMU and DAQ
/// emulators on pseudo-terminals read by the same serial reader tasks as on the lab machine.
/// A 4 s hold completes with a complete recording and no fault, and while it holds
/// `status` gives both sensors at about their configured 200 Hz.
async fn realtime_serial_path(rig: &mut dyn RigUnderTest) {
    let mut client = connect(rig).await;
    wait::ready(&mut client, rig).await;
    let pose = FilePose {
        heave_m: 0.03,
        ..FilePose::default()
    };
    let started = start(&mut client, hold(pose, 4.0)).await;
    let s = wait::running_for(&mut client, rig, started.total_s + 30.0, 2.0).await;
    for (name, rate) in [
        ("imu", s.sensors.imu.rate_hz),
        ("lvdt", s.sensors.lvdt.rate_hz),
    ] {
        let rate = rate.unwrap_or_else(|| panic!("{name}: no rate in {s:#?}"));
        assert!((150.0..=205.0).contains(&rate), "{name}: {rate} Hz");
    }
    let ended = wait::run_ended(&mut client, rig, &started.name, started.total_s + 30.0).await;
    assert_eq!(ended.outcome, RunOutcome::Completed, "{ended:#?}");
    // Complete and in sequence; on the system clock a tick starts when the host wakes it,
    // so tick times are a period apart give or take the wake-up lateness.
    let path = recording_of(&ended);
    let rec = check::load(&path);
    assert!(
        !rec.truncated && rec.warnings.is_empty(),
        "{path}: {:?}",
        rec.warnings
    );
    for w in rec.ticks.windows(2) {
        assert_eq!(
            w[1].cycle(),
            w[0].cycle() + 1,
            "{path}: gap after cycle {}",
            w[0].cycle()
        );
    }
    let drops = rec.drops.last().map_or(0, |d| d.msg.queue_drops);
    assert_eq!(drops, 0, "{path}: {drops} record(s) dropped");
    assert!(
        check::faults(&rec).is_empty(),
        "{path}: {:?}",
        check::faults(&rec)
    );
}
scenario!(realtime_serial_path, realtime_serial_path, clock = system);

/// E-stop 3 s into the heave sine: fault `estop` latched, drives off, the run `estopped`,
/// SAF-016 in the recording; `reset_fault` re-arms to parked and nothing restarts.
async fn estop_then_reset(rig: &mut dyn RigUnderTest) {
    let mut client = connect(rig).await;
    wait::ready(&mut client, rig).await;
    let started = start(&mut client, signal(rig, "heave-sine-1hz.toml")).await;
    wait::running_for(&mut client, rig, started.total_s, 3.0).await;
    client.estop().await.expect("estop");
    let s = wait::at_rest(&mut client, rig, RigState::Fault).await;
    let fault = s.fault.expect("a latched fault after the e-stop");
    assert_eq!(fault.code, "estop", "{fault:?}");
    let ended = wait::run_ended(&mut client, rig, &started.name, 30.0).await;
    assert_eq!(ended.outcome, RunOutcome::Estopped);
    client.reset_fault().await.expect("reset_fault");
    let s = wait::until(
        &mut client,
        "parked after the reset",
        wait::budget(rig, 10.0),
        wait::parked_ready,
    )
    .await;
    assert!(s.run.is_none());
    let runs = client.list_runs(None).await.expect("list_runs");
    assert!(
        runs.runs.iter().all(|r| r.outcome != RunOutcome::Active),
        "a run is active after the reset: {:?}",
        runs.runs
    );
    let path = recording_of(&ended);
    let cfg = check::rig_config(&rig.config_path());
    let rec = check::load(&path);
    assert!(!rec.truncated, "{path}: {:?}", rec.warnings);
    check::no_gaps(&rec, &cfg);
    let faults = check::faults(&rec);
    assert!(
        faults.iter().any(|(_, id, _)| id == "SAF-016"),
        "{path}: {faults:?}"
    );
    check::ends_with_drives_off(&rec, &path);
}
scenario!(estop_then_reset, estop_then_reset);

/// Stop 3 s into the heave sine: ramp out, park, disabled without a fault, the run listed
/// as `stopped`, a complete recording that ends parked.
async fn stop_mid_run(rig: &mut dyn RigUnderTest) {
    let mut client = connect(rig).await;
    wait::ready(&mut client, rig).await;
    let started = start(&mut client, signal(rig, "heave-sine-1hz.toml")).await;
    wait::running_for(&mut client, rig, started.total_s, 3.0).await;
    client.stop().await.expect("stop");
    let ended = wait::run_ended(&mut client, rig, &started.name, 60.0).await;
    assert_eq!(ended.outcome, RunOutcome::Stopped);
    assert!(ended.elapsed_s < started.total_s, "{ended:?}");
    let s = wait::at_rest(&mut client, rig, RigState::Disabled).await;
    assert!(s.fault.is_none(), "{:?}", s.fault);
    let listed = client.list_runs(None).await.expect("list_runs");
    let r = listed
        .runs
        .iter()
        .find(|r| r.name == started.name)
        .expect("the stopped run is listed");
    assert_eq!(r.outcome, RunOutcome::Stopped);
    let (path, rec, _) = complete_recording(rig, &ended);
    assert!(
        check::faults(&rec).is_empty(),
        "{path}: {:?}",
        check::faults(&rec)
    );
    assert!(
        check::ticks_in(&rec, "parking").count() > 0,
        "{path}: no parking"
    );
    check::ends_with_drives_off(&rec, &path);
}
scenario!(stop_mid_run, stop_mid_run);

/// The roll sine scaled ×10 (30° > the 15° pose limit): refused by pre-flight with reasons;
/// nothing moves, no run is added.
async fn preflight_refusal(rig: &mut dyn RigUnderTest) {
    let mut client = connect(rig).await;
    let before = wait::ready(&mut client, rig).await;
    let runs_before = client.list_runs(None).await.expect("list_runs").total;
    let spec = rig.signals_dir().join("roll-sine-0.5hz.toml");
    let run = RunRequest::Signal(
        SignalRun::new(spec.display().to_string(), 10.0, None, None).expect("signal run"),
    );
    let err = client
        .start_run(run)
        .await
        .expect_err("a ×10 roll sine must be refused");
    let api = err
        .api_error()
        .unwrap_or_else(|| panic!("not a daemon answer: {err}"));
    assert_eq!(api.code, ErrorCode::Refused, "{api}");
    assert!(!api.reasons.is_empty(), "refused without reasons: {api}");
    let s = client.status().await.expect("status").status;
    assert!(wait::parked_ready(&s), "{s:#?}");
    for (a, b) in before.drives.iter().zip(&s.drives) {
        if let (Some(la), Some(lb)) = (a.length_m, b.length_m) {
            assert!(
                (la - lb).abs() < 1e-4,
                "leg {} moved from {la} to {lb} m",
                b.leg
            );
        }
    }
    let runs_after = client.list_runs(None).await.expect("list_runs").total;
    assert_eq!(runs_after, runs_before, "a refused run was listed");
}
scenario!(preflight_refusal, preflight_refusal);

/// A daemon SIGKILLed mid-run: the restarted daemon lists the run as unfinished, and its
/// recording is readable by `rigctl report` with a warning that it was cut short.
async fn killed_mid_run(rig: &mut dyn RigUnderTest) {
    let mut client = connect(rig).await;
    wait::ready(&mut client, rig).await;
    let started = start(&mut client, hold(FilePose::default(), 60.0)).await;
    // Long enough for the recorder to have flushed chunks (≤ 1 s each).
    wait::running_for(&mut client, rig, started.total_s, 3.0).await;
    drop(client);
    if skipped(rig.kill_and_restart()) {
        return;
    }
    let mut client = connect(rig).await;
    wait::ready(&mut client, rig).await;
    // The restarted daemon reads its recording folder in the background: poll.
    let r = wait::listed(&mut client, rig, &started.name).await;
    assert_eq!(r.outcome, RunOutcome::Unfinished, "{r:?}");
    let path = r
        .recording_path
        .clone()
        .expect("the killed run's recording");
    let rec = check::load(&path);
    assert!(
        rec.truncated,
        "{path}: a killed daemon's recording has no footer"
    );
    assert!(!rec.ticks.is_empty(), "{path}: no ticks read back");
    let report = check::report(&path);
    assert!(
        report.warnings().iter().any(|w| w.contains("cut short")),
        "{path}: no cut-short warning in {:?}",
        report.warnings()
    );
}
scenario!(killed_mid_run, killed_mid_run);
