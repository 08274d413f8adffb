//! Every injectable mock fault, injected 5 s into the heave sine, one scenario each: the run
//! ends in the safe state of the rule that trips (or plays on, for a fault the readers
//! tolerate), within the time the fault table in `hil-tests/README.md` states; the rule is
//! named in the status and in the recording; the recording is readable. Then the fault is
//! switched off, reset, and the rig must be parked and ready again.
//!
//! The table is the reference: [`table`] parses it, [`fault_table_lists_every_case`] fails
//! on a missing or extra row, and each scenario checks its measured times against its row.

use std::collections::BTreeMap;
use std::time::Duration;

use rigd::api::{Client, FaultRequest, RigState, RunOutcome, RunRequest, SignalRun};
use rigd::mock::drive::DriveInjection;
use rigd::mock::rig::{CanNode, MockFault};
use rigd::record::reader::Recording;

use crate::basic::start;
use crate::check;
use crate::rig::{self, RigUnderTest, connect, skipped};
use crate::scenario;
use crate::sine_spec::{Sine, sine_spec};
use crate::wait;

/// The signal every fault is injected into: heave 20 mm at 0.5 Hz with roll 1° at 0.3 Hz
/// for 40 s with 2 s fades (legs at up to ≈ 0.07 m/s, following error ≈ 1 mm on the mock's
/// 15 Hz drive loops), so no fault trips the following-error rule just by making feedback a
/// cycle older.
fn fault_spec() -> String {
    sine_spec(40.0, 2.0, &PROBE_SINES)
}

/// The probe's sines: the fault probe's and the soak's.
pub const PROBE_SINES: [Sine; 2] = [
    Sine::Heave {
        amplitude_m: 0.02,
        frequency_hz: 0.5,
    },
    Sine::Roll {
        amplitude_deg: 1.0,
        frequency_hz: 0.3,
    },
];
/// Run time at which the fault is injected, s.
const INJECT_AFTER_S: f64 = 5.0;
/// How long a tolerated fault must leave the run alone, rig time.
const TOLERATED_FOR_S: f64 = 5.0;

/// The probe spec, written once per test process into the temp dir (the daemon reads it).
fn fault_signal() -> RunRequest {
    let path =
        std::env::temp_dir().join(format!("rigd-hil-fault-probe-{}.toml", std::process::id()));
    std::fs::write(&path, fault_spec()).expect("fault probe spec");
    RunRequest::Signal(
        SignalRun::new(path.display().to_string(), 1.0, None, None).expect("signal run"),
    )
}

/// One fault scenario: the fault, the switches that clear it, and which legs the master can
/// no longer hear once it is on (their drive state in the recording is the last one heard).
pub struct FaultCase {
    /// Scenario and table-row name.
    pub name: &'static str,
    /// Injected 5 s into the run.
    pub fault: FaultRequest,
    /// Injected after the safe state, before `reset_fault` (recovery).
    pub clear: &'static [FaultRequest],
    /// Legs (1…6) whose drive the master cannot hear while the fault is on.
    pub unheard: &'static [usize],
    /// Every leg unheard (the daemon's own controller bus-off).
    pub all_unheard: bool,
    /// `reset_fault` before the clear switches must leave the rig in Fault (the cause
    /// persists): SAFETY.md "a reset while the cause persists stays in Fault".
    pub persists: bool,
}

/// 0x3220 DC-link under-voltage; 0x4310 drive temperature.
const UNDER_VOLTAGE: u16 = 0x3220;
const OVER_TEMPERATURE: u16 = 0x4310;
/// 10 mm on the 26 214.4 counts/mm encoder scaling of mock-rig.toml.
const TEN_MM_COUNTS: i32 = 262_144;

const fn case(
    name: &'static str,
    fault: FaultRequest,
    clear: &'static [FaultRequest],
) -> FaultCase {
    FaultCase {
        name,
        fault,
        clear,
        unheard: &[],
        all_unheard: false,
        persists: false,
    }
}

/// The cases, one per fault the mock can switch on. [`case_for`] proves the list covers
/// every `MockFault` and `DriveInjection` variant.
pub const FAULT_CASES: &[FaultCase] = &[
    case(
        "drive_fault",
        FaultRequest::DriveFault {
            leg: 2,
            code: UNDER_VOLTAGE,
        },
        &[],
    ),
    FaultCase {
        persists: true,
        ..case(
            "drive_persistent_fault",
            FaultRequest::DrivePersistentFault {
                leg: 3,
                code: OVER_TEMPERATURE,
            },
            &[FaultRequest::DriveClearFault { leg: 3 }],
        )
    },
    FaultCase {
        unheard: &[4],
        ..case(
            "drive_silent",
            FaultRequest::DriveSilent { leg: 4 },
            &[FaultRequest::DriveResume { leg: 4 }],
        )
    },
    // A rebooted drive comes back pre-operational, unconfigured: the reset starts all six
    // again as at boot, and the rig parks ready.
    FaultCase {
        unheard: &[6],
        ..case(
            "drive_power_cycle",
            FaultRequest::DrivePowerCycle { leg: 6 },
            &[],
        )
    },
    case(
        "drive_dropped_rpdos",
        FaultRequest::DriveDropRpdos { leg: 1, count: 5 },
        &[],
    ),
    case(
        "drive_encoder_jump",
        FaultRequest::DriveEncoderJump {
            leg: 2,
            counts: TEN_MM_COUNTS,
        },
        &[],
    ),
    FaultCase {
        all_unheard: true,
        ..case(
            "can_bus_off_master",
            FaultRequest::CanBusOff { leg: None },
            &[FaultRequest::CanBusRecover { leg: None }],
        )
    },
    FaultCase {
        unheard: &[3],
        ..case(
            "can_bus_off_drive",
            FaultRequest::CanBusOff { leg: Some(3) },
            &[FaultRequest::CanBusRecover { leg: Some(3) }],
        )
    },
    case(
        "imu_unplug",
        FaultRequest::ImuUnplug {},
        &[FaultRequest::ImuReplug {}],
    ),
    case(
        "imu_garbage",
        FaultRequest::ImuGarbage {
            probability: 1.0,
            max_len: 64,
        },
        &[FaultRequest::ImuGarbage {
            probability: 0.0,
            max_len: 64,
        }],
    ),
    case(
        "imu_crc_errors",
        FaultRequest::ImuCrcErrors { probability: 1.0 },
        &[FaultRequest::ImuCrcErrors { probability: 0.0 }],
    ),
    case(
        "imu_invalid_attitude",
        FaultRequest::ImuInvalidAttitude { on: true },
        &[FaultRequest::ImuInvalidAttitude { on: false }],
    ),
    case(
        "imu_stuck",
        FaultRequest::ImuStuck { on: true },
        &[FaultRequest::ImuStuck { on: false }],
    ),
    case(
        "daq_timeout",
        FaultRequest::DaqTimeout { on: true },
        &[FaultRequest::DaqTimeout { on: false }],
    ),
    case(
        "daq_exception",
        FaultRequest::DaqException { code: Some(0x04) },
        &[FaultRequest::DaqException { code: None }],
    ),
    case(
        "lvdt_stuck",
        FaultRequest::LvdtStuck { on: true },
        &[FaultRequest::LvdtStuck { on: false }],
    ),
];

/// The case that switches `f` on; `None` for a switch that only turns a fault off. An
/// exhaustive match: a new `MockFault` or `DriveInjection` variant does not compile until
/// it has a case here (and so a scenario and a table row).
pub fn case_for(f: &MockFault) -> Option<&'static str> {
    // `DriveInjection::Fault` and `Silent` are what `MockFault::DriveFault` and
    // `DriveSilent` do (the wire has one kind for each), so they share those cases.
    Some(match f {
        MockFault::DriveFault { .. } => "drive_fault",
        MockFault::DriveSilent { .. } => "drive_silent",
        MockFault::DriveResume { .. } => return None,
        MockFault::Drive { injection, .. } => match injection {
            DriveInjection::Fault { .. } => "drive_fault",
            DriveInjection::PersistentFault { .. } => "drive_persistent_fault",
            DriveInjection::ClearFault | DriveInjection::Resume => return None,
            DriveInjection::Silent => "drive_silent",
            DriveInjection::DropRpdos { .. } => "drive_dropped_rpdos",
            DriveInjection::EncoderJump { .. } => "drive_encoder_jump",
            DriveInjection::PowerCycle => "drive_power_cycle",
        },
        MockFault::CanBusOff {
            node: CanNode::Master,
        } => "can_bus_off_master",
        MockFault::CanBusOff {
            node: CanNode::Drive(_),
        } => "can_bus_off_drive",
        MockFault::CanBusRecover { .. } | MockFault::ImuReplug => return None,
        MockFault::ImuUnplug => "imu_unplug",
        MockFault::ImuGarbage { probability, .. } if *probability > 0.0 => "imu_garbage",
        MockFault::ImuCrcErrors { probability } if *probability > 0.0 => "imu_crc_errors",
        MockFault::ImuGarbage { .. } | MockFault::ImuCrcErrors { .. } => return None,
        MockFault::ImuInvalidAttitude(on) => on.then_some("imu_invalid_attitude")?,
        MockFault::ImuStuck(on) => on.then_some("imu_stuck")?,
        MockFault::DaqTimeout(on) => on.then_some("daq_timeout")?,
        MockFault::DaqException(code) => code.map(|_| "daq_exception")?,
        MockFault::LvdtStuck(on) => on.then_some("lvdt_stuck")?,
    })
}

/// One row of the README's fault table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Scenario name.
    pub name: String,
    /// Rule id (`SAF-007`), or `none` for a fault the readers tolerate.
    pub rule: String,
    /// `quick_stop`, `controlled_park`, `disable_now`, or `none`.
    pub reaction: String,
    /// Stated longest injection → trip, ms (`-` for none).
    pub max_trip_ms: Option<f64>,
    /// Stated longest injection → safe state, s (`-` for none).
    pub max_safe_s: Option<f64>,
    /// Measured injection → trip, ms, as last recorded in the table.
    pub measured_trip_ms: Option<f64>,
    /// Measured injection → safe state, s, as last recorded in the table.
    pub measured_safe_s: Option<f64>,
}

const TABLE_START: &str = "<!-- fault-table:start -->";
const TABLE_END: &str = "<!-- fault-table:end -->";

fn number(cell: &str, what: &str, name: &str) -> Option<f64> {
    let c = cell.trim().trim_matches('`');
    if c == "-" || c == "—" {
        return None;
    }
    Some(
        c.parse()
            .unwrap_or_else(|e| panic!("fault table row {name}: {what} `{c}`: {e}")),
    )
}

/// The fault table of `hil-tests/README.md`, by scenario name.
pub fn table() -> BTreeMap<String, Row> {
    let path = rig::repo_root().join("hil-tests/README.md");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let start = text
        .find(TABLE_START)
        .expect("README: fault-table start marker");
    let end = text
        .find(TABLE_END)
        .expect("README: fault-table end marker");
    let mut rows = BTreeMap::new();
    for line in text[start..end].lines().filter(|l| l.starts_with('|')) {
        let cells: Vec<&str> = line
            .trim()
            .trim_matches('|')
            .split('|')
            .map(str::trim)
            .collect();
        if cells
            .first()
            .is_some_and(|c| *c == "scenario" || c.starts_with("---"))
        {
            continue;
        }
        assert_eq!(
            cells.len(),
            9,
            "fault table: 9 columns expected in `{line}`"
        );
        let name = cells[0].trim_matches('`').to_string();
        let row = Row {
            rule: cells[2].trim_matches('`').to_string(),
            reaction: cells[3].trim_matches('`').to_string(),
            max_trip_ms: number(cells[4], "max trip", &name),
            max_safe_s: number(cells[5], "max safe", &name),
            measured_trip_ms: number(cells[6], "measured trip", &name),
            measured_safe_s: number(cells[7], "measured safe", &name),
            name: name.clone(),
        };
        assert!(
            rows.insert(name.clone(), row).is_none(),
            "fault table: row {name} twice"
        );
    }
    rows
}

/// The table has exactly one row per case, every case is the one [`case_for`] names for its
/// fault, a row with a rule states both limits, and the recorded measurements keep within
/// them.
#[test]
fn fault_table_lists_every_case() {
    let rows = table();
    let cases: Vec<&str> = FAULT_CASES.iter().map(|c| c.name).collect();
    let named: Vec<&str> = rows.keys().map(String::as_str).collect();
    let mut sorted = cases.clone();
    sorted.sort_unstable();
    assert_eq!(named, sorted, "README fault table rows ≠ fault scenarios");
    for c in FAULT_CASES {
        c.fault
            .check()
            .unwrap_or_else(|e| panic!("case {}: {e}", c.name));
        assert_eq!(
            case_for(&c.fault.to_mock()),
            Some(c.name),
            "case {} injects another case's fault",
            c.name
        );
        for off in c.clear {
            assert_eq!(
                case_for(&off.to_mock()),
                None,
                "case {}: {off:?} is not an off switch",
                c.name
            );
        }
        let r = &rows[c.name];
        let reactions = ["quick_stop", "controlled_park", "disable_now"];
        if r.rule == "none" {
            assert_eq!(r.reaction, "none", "row {}", r.name);
        } else {
            assert!(
                r.rule.starts_with("SAF-"),
                "row {}: rule {}",
                r.name,
                r.rule
            );
            assert!(
                reactions.contains(&r.reaction.as_str()),
                "row {}: {}",
                r.name,
                r.reaction
            );
            let (Some(max_trip), Some(max_safe)) = (r.max_trip_ms, r.max_safe_s) else {
                panic!("row {}: a rule needs both stated limits", r.name)
            };
            let (Some(trip), Some(safe)) = (r.measured_trip_ms, r.measured_safe_s) else {
                panic!("row {}: no measurement recorded", r.name)
            };
            assert!(
                trip <= max_trip,
                "row {}: measured trip {trip} ms > {max_trip} ms",
                r.name
            );
            assert!(
                safe <= max_safe,
                "row {}: measured safe {safe} s > {max_safe} s",
                r.name
            );
        }
    }
    // Each row's reaction is the one SAFETY.md gives its rule.
    let safety =
        std::fs::read_to_string(rig::repo_root().join("src/control/SAFETY.md")).expect("SAFETY.md");
    for r in rows.values().filter(|r| r.rule != "none") {
        let line = safety
            .lines()
            .find(|l| l.starts_with(&format!("| {} |", r.rule)))
            .unwrap_or_else(|| panic!("row {}: {} is not in SAFETY.md", r.name, r.rule));
        // `\|` inside a cell is an escaped bar, not a column.
        let cells: Vec<String> = line
            .replace("\\|", "¦")
            .split('|')
            .map(|c| c.trim().to_string())
            .collect();
        let reaction = cells.get(4).map_or("", String::as_str);
        assert_eq!(
            reaction, r.reaction,
            "row {}: SAFETY.md gives {} {reaction}",
            r.name, r.rule
        );
    }
}

/// Injects `fault` through the API's mock-only `inject_fault`.
async fn inject(client: &mut Client, fault: FaultRequest) {
    client
        .inject_fault(fault)
        .await
        .unwrap_or_else(|e| panic!("inject_fault {fault:?}: {e}"));
}

/// Rig time of the injection: the recording's `inject_fault` command event.
fn injected_at_ns(rec: &Recording) -> u64 {
    rec.events
        .iter()
        .find_map(|e| match &e.msg.event {
            rigd::record::message::RecordedEvent::Command {
                command, accepted, ..
            } if command == "inject_fault" && *accepted => Some(e.msg.tick_time_ns),
            _ => None,
        })
        .unwrap_or_else(|| panic!("{}: no inject_fault event recorded", rec.path.display()))
}

/// First tick at or after `from_ns` in the reaction's safe state: disable_now — the state
/// machine in fault (controlword 0 sent that tick, the drives' own watchdogs stop the legs
/// the master cannot reach); quick_stop and controlled_park — in fault with every drive the
/// master can hear unpowered.
fn safe_at_ns(rec: &Recording, case: &FaultCase, reaction: &str, from_ns: u64) -> Option<u64> {
    rec.ticks
        .iter()
        .filter(|t| t.state.tick_time_ns >= from_ns && t.state.state == "fault")
        .find(|t| {
            reaction == "disable_now"
                || case.all_unheard
                || check::drive_states(t)
                    .iter()
                    .enumerate()
                    .filter(|(ix, _)| !case.unheard.contains(&(ix + 1)))
                    .all(|(_, s)| !wait::drive_powered(s))
        })
        .map(|t| t.state.tick_time_ns)
}

/// Runs one fault case.
async fn fault_case(rig: &mut dyn RigUnderTest, name: &str) {
    if skipped(rig.fault_injection()) {
        return;
    }
    let case = FAULT_CASES
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no fault case {name}"));
    let rows = table();
    let row = rows
        .get(name)
        .unwrap_or_else(|| panic!("no row {name} in the README's fault table"));
    let cfg = check::rig_config(&rig.config_path());
    let mut client = connect(rig).await;
    wait::ready(&mut client, rig).await;
    let started = start(&mut client, fault_signal()).await;
    wait::running_for(&mut client, rig, started.total_s, INJECT_AFTER_S).await;
    inject(&mut client, case.fault).await;

    if row.rule == "none" {
        tolerated(&mut client, rig, case, &started).await;
        return;
    }
    let s = wait::until(
        &mut client,
        &format!("{name}: a latched {}", row.rule),
        wait::budget(rig, 30.0),
        |s| s.state == RigState::Fault && s.run.is_none(),
    )
    .await;
    let fault = s.fault.clone().expect("status names the fault");
    assert_eq!(
        fault.code, row.rule,
        "{name}: status fault {fault:?} in {s:#?}"
    );
    let ended = wait::run_ended(&mut client, rig, &started.name, 30.0).await;
    assert_eq!(ended.outcome, RunOutcome::Faulted, "{name}: {ended:?}");
    // Once the reaction is over the recording is closed: read it.
    let path = ended.recording_path.clone().expect("recording");
    wait::until(
        &mut client,
        "the recording closed",
        wait::budget(rig, 10.0),
        |s| s.recording_path.is_none(),
    )
    .await;
    let rec = check::load(&path);
    assert!(!rec.truncated, "{path}: {:?}", rec.warnings);
    check::no_gaps(&rec, &cfg);
    let at = injected_at_ns(&rec);
    let faults = check::faults(&rec);
    let (trip_ns, rule, reaction) = faults
        .iter()
        .find(|(t, _, _)| *t >= at)
        .cloned()
        .unwrap_or_else(|| panic!("{path}: no fault event after the injection: {faults:?}"));
    assert_eq!(rule, row.rule, "{path}: first fault after the injection");
    assert_eq!(reaction, row.reaction, "{path}: reaction of {rule}");
    let safe_ns = safe_at_ns(&rec, case, &row.reaction, trip_ns).unwrap_or_else(|| {
        panic!(
            "{path}: the safe state of {} is never reached",
            row.reaction
        )
    });
    let trip_ms = (trip_ns - at) as f64 * 1e-6;
    let safe_s = (safe_ns - at) as f64 * 1e-9;
    println!("fault {name}: {rule} {reaction}: trip {trip_ms:.1} ms, safe state {safe_s:.3} s");
    let max_trip = row.max_trip_ms.expect("stated trip limit");
    let max_safe = row.max_safe_s.expect("stated safe-state limit");
    assert!(
        trip_ms <= max_trip,
        "{name}: trip after {trip_ms} ms > {max_trip} ms"
    );
    assert!(
        safe_s <= max_safe,
        "{name}: safe state after {safe_s} s > {max_safe} s"
    );
    let report = check::report(&path);
    assert!(
        report.json["events"].to_string().contains(&row.rule),
        "{path}: the report's events do not name {}",
        row.rule
    );
    recover(&mut client, rig, case).await;
}

/// A fault the readers tolerate: the run plays on without a fault for a while, then runs to
/// its end once the fault is switched off.
async fn tolerated(
    client: &mut Client,
    rig: &dyn RigUnderTest,
    case: &FaultCase,
    started: &rigd::api::RunInfo,
) {
    let at = client.status().await.expect("status").status;
    let from = at.run.as_ref().map_or(0.0, |r| r.elapsed_s);
    let s = wait::until(
        client,
        &format!(
            "{}: the run {TOLERATED_FOR_S} s past the injection",
            case.name
        ),
        wait::budget(rig, TOLERATED_FOR_S),
        |s| {
            s.fault.is_some()
                || s.run
                    .as_ref()
                    .is_none_or(|r| r.elapsed_s >= from + TOLERATED_FOR_S)
        },
    )
    .await;
    assert!(
        s.fault.is_none(),
        "{}: tolerated fault tripped {:?}",
        case.name,
        s.fault
    );
    assert!(
        s.run.is_some(),
        "{}: the run ended early: {s:#?}",
        case.name
    );
    for f in case.clear {
        inject(client, *f).await;
    }
    let ended = wait::run_ended(client, rig, &started.name, started.total_s).await;
    assert_eq!(
        ended.outcome,
        RunOutcome::Completed,
        "{}: {ended:?}",
        case.name
    );
    let path = ended.recording_path.clone().expect("recording");
    wait::at_rest(client, rig, RigState::Disabled).await;
    let rec = check::load(&path);
    assert!(
        check::faults(&rec).is_empty(),
        "{path}: {:?}",
        check::faults(&rec)
    );
    injected_at_ns(&rec);
}

/// Switch the fault off, reset, and expect the rig parked and ready again (a persistent
/// drive fault first survives one reset).
async fn recover(client: &mut Client, rig: &dyn RigUnderTest, case: &FaultCase) {
    if case.persists {
        let _ = client.reset_fault().await;
        let s = wait::until(
            client,
            "reset with the cause present",
            wait::budget(rig, 5.0),
            |s| s.state == RigState::Fault,
        )
        .await;
        assert!(
            s.fault.is_some(),
            "{}: the reset cleared a persisting fault",
            case.name
        );
    }
    for f in case.clear {
        inject(client, *f).await;
    }
    // A reset needs the drives heard and disabled again: retry until it is accepted and
    // the rig is parked (state-based; each attempt is a request, not a sleep).
    let deadline = std::time::Instant::now() + wait::budget(rig, 30.0);
    loop {
        let _ = client.reset_fault().await;
        let s = client.status().await.expect("status").status;
        if wait::parked_ready(&s) {
            break;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "{}: not parked and ready after the fault was cleared and reset: {s:#?}",
            case.name
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

macro_rules! fault_scenarios {
    ($($name:ident),+ $(,)?) => {
        $(
            async fn $name(rig: &mut dyn RigUnderTest) {
                fault_case(rig, stringify!($name)).await;
            }
            scenario!($name, $name);
        )+

        /// Every case has a scenario above.
        #[test]
        fn every_fault_case_has_a_scenario() {
            let mut declared = vec![$(stringify!($name)),+];
            declared.sort_unstable();
            let mut cases: Vec<&str> = FAULT_CASES.iter().map(|c| c.name).collect();
            cases.sort_unstable();
            assert_eq!(declared, cases);
        }
    };
}

fault_scenarios!(
    drive_fault,
    drive_persistent_fault,
    drive_silent,
    drive_power_cycle,
    drive_dropped_rpdos,
    drive_encoder_jump,
    can_bus_off_master,
    can_bus_off_drive,
    imu_unplug,
    imu_garbage,
    imu_crc_errors,
    imu_invalid_attitude,
    imu_stuck,
    daq_timeout,
    daq_exception,
    lvdt_stuck,
);
