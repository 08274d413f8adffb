//! The control loop's state as the API's DTOs ([`crate::api`]; PROTOCOL.md): the state
//! names, the latched fault (an e-stop is the API's `fault` with code `estop`), the live
//! comparison in degrees and millimetres, and the telemetry of one tick.

use crate::api::{
    self, Comparison, DriveStatus, FaultInfo, FilePose, RigState, RunInfo, RunProgress,
    SensorFreshness, SensorStatus,
};
use crate::config::{LEGS, RigConfig};
use crate::control::{self, ControlState, FaultRecord, Phase, SeriesComparison, TickSnapshot};
use crate::control::{DriveState, SensorReading};

/// Millimetres per metre.
const MM_PER_M: f64 = 1000.0;

/// The API state of a control state and phase. The control loop's Running is split into the
/// API's `ramp_in` / `running` / `ramp_out` by its fade phases; an e-stop is `fault`.
pub fn rig_state(state: ControlState, phase: Phase) -> RigState {
    match state {
        ControlState::Initialising => RigState::Init,
        ControlState::Parked => RigState::Disabled,
        ControlState::Engaging => RigState::Engaging,
        ControlState::Running => match phase {
            Phase::FadeIn => RigState::RampIn,
            Phase::FadeOut => RigState::RampOut,
            _ => RigState::Running,
        },
        ControlState::Parking if phase == Phase::QuickStopping => RigState::QuickStop,
        ControlState::Parking => RigState::Parking,
        ControlState::Fault | ControlState::EStopped => RigState::Fault,
    }
}

/// The API fault of the control snapshot: the latched supervisor fault, or code `estop`
/// while e-stopped. `None` outside Fault/EStopped.
pub fn fault_info(s: &control::StatusSnapshot) -> Option<FaultInfo> {
    match s.state {
        ControlState::EStopped => Some(FaultInfo {
            code: "estop".to_string(),
            reason: "operator e-stop: drives disabled".to_string(),
            at_s: s.fault.map_or(s.time, |f| f.at).as_secs_f64(),
            stop_category: 0,
        }),
        // Initialising with a fault: the drives are being restarted by a reset.
        ControlState::Fault | ControlState::Initialising => s.fault.map(|f| fault_of(&f)),
        _ => None,
    }
}

/// The API fault of a supervisor trip: code = the rule id, reason = its title and figures.
pub fn fault_of(f: &FaultRecord) -> FaultInfo {
    let rule = f.rule.rule();
    let leg = f
        .leg
        .map(|l| format!("leg {}: ", u16::from(l) + 1))
        .unwrap_or_default();
    let figures = if f.value.is_finite() && f.limit.is_finite() {
        format!(" ({} vs limit {})", f.value, f.limit)
    } else {
        String::new()
    };
    FaultInfo {
        code: f.id().to_string(),
        reason: format!("{leg}{}{figures}", rule.title),
        at_s: f.at.as_secs_f64(),
        stop_category: f.reaction.stop_category(),
    }
}

/// The API comparison of the control loop's figures (rad → deg, m → mm); `None` before the
/// first compared sample.
pub fn comparison(roll: &SeriesComparison, disp: &SeriesComparison) -> Option<Comparison> {
    if roll.samples == 0 && disp.samples == 0 {
        return None;
    }
    Some(Comparison {
        samples: roll.samples.max(disp.samples),
        roll_rms_measured_deg: roll.rms_measured.to_degrees(),
        roll_rms_predicted_deg: roll.rms_predicted.to_degrees(),
        disp_rms_measured_mm: disp.rms_measured * MM_PER_M,
        disp_rms_predicted_mm: disp.rms_predicted * MM_PER_M,
        roll_rmse_deg: roll.rmse.to_degrees(),
        disp_rmse_mm: disp.rmse * MM_PER_M,
        roll_correlation: roll.correlation,
        disp_correlation: disp.correlation,
    })
}

/// A pose in file units (m, deg) from SI pose order.
pub fn file_pose(p: &[f64; 6]) -> FilePose {
    FilePose {
        surge_m: p[0],
        sway_m: p[1],
        heave_m: p[2],
        roll_deg: p[3].to_degrees(),
        pitch_deg: p[4].to_degrees(),
        yaw_deg: p[5].to_degrees(),
    }
}

/// The API loop timing of the control loop's statistics.
pub fn loop_timing(cfg: &RigConfig, t: &control::LatenessStats) -> api::LoopTiming {
    api::LoopTiming {
        rate_hz: cfg.control_rate_hz,
        ticks: t.ticks,
        p50_us: t.p50_ns as f64 * 1e-3,
        p99_us: t.p99_ns as f64 * 1e-3,
        max_us: t.max_ns as f64 * 1e-3,
        overruns: t.overruns,
    }
}

/// One tick's telemetry; `run_total_s` is the active run's planned length, if any.
pub fn telemetry(
    t: &TickSnapshot,
    live: &control::LiveFigures,
    run_total_s: Option<f64>,
) -> api::Telemetry {
    let active = matches!(t.state, ControlState::Engaging | ControlState::Running);
    api::Telemetry {
        t_s: t.time.as_secs_f64(),
        cycle: t.cycle,
        state: rig_state(t.state, t.phase),
        run_elapsed_s: run_total_s.filter(|_| active).map(|_| t.run_time_s),
        run_total_s: run_total_s.filter(|_| active),
        commanded: file_pose(&t.commanded_pose),
        measured: file_pose(&t.measured_pose),
        boom_roll_measured_deg: t.imu_roll.valid.then(|| t.imu_roll.value.to_degrees()),
        boom_roll_predicted_deg: t.predicted_roll_rad.to_degrees(),
        disp_measured_mm: t.lvdt_disp.valid.then_some(t.lvdt_disp.value * MM_PER_M),
        disp_predicted_mm: t.predicted_disp_m * MM_PER_M,
        comparison: comparison(&live.roll, &live.disp),
    }
}

/// The API status of the control loop's snapshot `s`, the latest tick (drives and sensors)
/// and the active run with its playout length.
pub fn api_status(
    cfg: &RigConfig,
    s: &control::StatusSnapshot,
    tick: Option<&TickSnapshot>,
    active: Option<&(RunInfo, f64)>,
) -> api::StatusSnapshot {
    let run = active.map(|(info, _)| RunProgress {
        name: info.name.clone(),
        kind: info.kind,
        source: info.source.clone(),
        elapsed_s: info.elapsed_s,
        total_s: info.total_s,
        comparison: comparison(&s.live.roll, &s.live.disp),
    });
    let drives = (0..LEGS)
        .map(|i| drive_status(cfg, i, tick))
        .collect::<Vec<_>>();
    let sensor = |r: Option<&SensorReading>| SensorStatus {
        live: r.is_some_and(|r| r.valid),
        age_ms: r
            .map(|r| r.age_s)
            .filter(|a| a.is_finite())
            .map(|a| a * 1e3),
        rate_hz: r.map(|r| r.rate_hz).filter(|h| h.is_finite()),
    };
    api::StatusSnapshot {
        rig: cfg.name.clone(),
        t_s: s.time.as_secs_f64(),
        state: rig_state(s.state, s.phase),
        fault: fault_info(s),
        run,
        drives,
        sensors: SensorFreshness {
            imu: sensor(tick.map(|t| &t.imu_roll)),
            lvdt: sensor(tick.map(|t| &t.lvdt_disp)),
        },
        loop_timing: loop_timing(cfg, &s.timing),
        recording_path: active.and_then(|(info, _)| info.recording_path.clone()),
    }
}

fn drive_status(cfg: &RigConfig, i: usize, tick: Option<&TickSnapshot>) -> DriveStatus {
    let state = tick.map_or(DriveState::Unknown, |t| t.drive_state[i]);
    let finite = |v: f64| v.is_finite().then_some(v);
    DriveStatus {
        leg: i as u8 + 1,
        node_id: cfg.legs.get(i).map_or(0, |l| l.node_id),
        state: state.name().to_string(),
        length_m: tick.and_then(|t| finite(t.leg_feedback_m[i])),
        following_error_mm: tick
            .filter(|_| state == DriveState::Enabled)
            .and_then(|t| finite(t.following_error_m[i] * MM_PER_M)),
        fault: (state == DriveState::Fault).then(|| "drive in fault".to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estop_is_the_api_fault_with_code_estop() {
        let mut s = control::StatusSnapshot::INITIAL;
        s.state = ControlState::EStopped;
        assert_eq!(rig_state(s.state, s.phase), RigState::Fault);
        let f = fault_info(&s).unwrap_or_else(|| panic!("no fault"));
        assert_eq!(f.code, "estop");
        s.state = ControlState::Parked;
        assert_eq!(fault_info(&s), None);
        assert_eq!(rig_state(s.state, s.phase), RigState::Disabled);
    }

    #[test]
    fn running_phases_split_into_ramps() {
        assert_eq!(
            rig_state(ControlState::Running, Phase::FadeIn),
            RigState::RampIn
        );
        assert_eq!(
            rig_state(ControlState::Running, Phase::Steady),
            RigState::Running
        );
        assert_eq!(
            rig_state(ControlState::Running, Phase::FadeOut),
            RigState::RampOut
        );
    }

    #[test]
    fn comparison_converts_units() {
        let roll = SeriesComparison {
            samples: 10,
            rms_measured: std::f64::consts::PI / 180.0,
            rmse: 0.5 * std::f64::consts::PI / 180.0,
            ..SeriesComparison::default()
        };
        let disp = SeriesComparison {
            samples: 10,
            rms_measured: 0.012,
            ..SeriesComparison::default()
        };
        let c = comparison(&roll, &disp).unwrap_or_else(|| panic!("none"));
        assert!((c.roll_rms_measured_deg - 1.0).abs() < 1e-12);
        assert!((c.roll_rmse_deg - 0.5).abs() < 1e-12);
        assert!((c.disp_rms_measured_mm - 12.0).abs() < 1e-12);
        assert_eq!(
            comparison(&SeriesComparison::default(), &SeriesComparison::default()),
            None
        );
    }
}
