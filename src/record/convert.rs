//! Building each channel's message from a [`TickRecord`], and the accessors that turn
//! messages read back into arrays again.

use super::message::{
    DrivesMsg, DropsMsg, ImuMsg, LegsMsg, LvdtMsg, MeasuredPoseMsg, MetricsMsg, PoseMsg,
    PredictionMsg, StateMsg, TimingMsg, text,
};
use super::types::TickRecord;

impl StateMsg {
    /// From a tick record.
    pub fn from_tick(t: &TickRecord) -> Self {
        Self {
            cycle: t.cycle,
            tick_time_ns: t.tick_time_ns,
            run_time_s: t.run_time_s,
            state_code: t.state.code,
            state: text(t.state.name),
        }
    }
}

impl PoseMsg {
    /// The commanded pose of a tick record.
    pub fn from_tick(t: &TickRecord) -> Self {
        let p = t.commanded_pose;
        Self {
            cycle: t.cycle,
            tick_time_ns: t.tick_time_ns,
            surge_m: p[0],
            sway_m: p[1],
            heave_m: p[2],
            roll_rad: p[3],
            pitch_rad: p[4],
            yaw_rad: p[5],
        }
    }

    /// The pose as an SI array in [`POSE_FIELDS`](super::POSE_FIELDS) order.
    pub fn pose(&self) -> [f64; 6] {
        [
            self.surge_m,
            self.sway_m,
            self.heave_m,
            self.roll_rad,
            self.pitch_rad,
            self.yaw_rad,
        ]
    }
}

impl MeasuredPoseMsg {
    /// The measured pose of a tick record.
    pub fn from_tick(t: &TickRecord) -> Self {
        let p = t.measured_pose;
        Self {
            cycle: t.cycle,
            tick_time_ns: t.tick_time_ns,
            surge_m: p[0],
            sway_m: p[1],
            heave_m: p[2],
            roll_rad: p[3],
            pitch_rad: p[4],
            yaw_rad: p[5],
            fk_ok: t.fk_ok,
        }
    }

    /// The pose as an SI array in [`POSE_FIELDS`](super::POSE_FIELDS) order.
    pub fn pose(&self) -> [f64; 6] {
        [
            self.surge_m,
            self.sway_m,
            self.heave_m,
            self.roll_rad,
            self.pitch_rad,
            self.yaw_rad,
        ]
    }
}

impl LegsMsg {
    /// One value per leg (index 0 = leg 1) at a tick.
    pub fn from_array(cycle: u64, tick_time_ns: u64, l: [f64; 6]) -> Self {
        Self {
            cycle,
            tick_time_ns,
            l1_m: l[0],
            l2_m: l[1],
            l3_m: l[2],
            l4_m: l[3],
            l5_m: l[4],
            l6_m: l[5],
        }
    }

    /// The six values, index 0 = leg 1.
    pub fn legs_m(&self) -> [f64; 6] {
        [
            self.l1_m, self.l2_m, self.l3_m, self.l4_m, self.l5_m, self.l6_m,
        ]
    }
}

impl DrivesMsg {
    /// The drive states of a tick record.
    pub fn from_tick(t: &TickRecord) -> Self {
        let d = t.drive_state;
        Self {
            cycle: t.cycle,
            tick_time_ns: t.tick_time_ns,
            l1_code: d[0].code,
            l2_code: d[1].code,
            l3_code: d[2].code,
            l4_code: d[3].code,
            l5_code: d[4].code,
            l6_code: d[5].code,
            l1_state: text(d[0].name),
            l2_state: text(d[1].name),
            l3_state: text(d[2].name),
            l4_state: text(d[3].name),
            l5_state: text(d[4].name),
            l6_state: text(d[5].name),
        }
    }

    /// Codes, index 0 = leg 1.
    pub fn codes(&self) -> [u8; 6] {
        [
            self.l1_code,
            self.l2_code,
            self.l3_code,
            self.l4_code,
            self.l5_code,
            self.l6_code,
        ]
    }

    /// Names, index 0 = leg 1.
    pub fn names(&self) -> [&str; 6] {
        [
            &self.l1_state,
            &self.l2_state,
            &self.l3_state,
            &self.l4_state,
            &self.l5_state,
            &self.l6_state,
        ]
    }
}

impl ImuMsg {
    /// The IMU sample of a tick record.
    pub fn from_tick(t: &TickRecord) -> Self {
        Self {
            cycle: t.cycle,
            tick_time_ns: t.tick_time_ns,
            roll_rad: t.imu.roll_rad,
            pitch_rad: t.imu.pitch_rad,
            valid: t.imu.valid,
            age_s: t.imu.age_s,
        }
    }
}

impl LvdtMsg {
    /// The LVDT sample of a tick record.
    pub fn from_tick(t: &TickRecord) -> Self {
        Self {
            cycle: t.cycle,
            tick_time_ns: t.tick_time_ns,
            disp_mm: t.lvdt.disp_mm,
            valid: t.lvdt.valid,
            age_s: t.lvdt.age_s,
        }
    }
}

impl PredictionMsg {
    /// The prediction of a tick record, beside its valid measurements.
    pub fn from_tick(t: &TickRecord) -> Self {
        Self {
            cycle: t.cycle,
            tick_time_ns: t.tick_time_ns,
            boom_roll_rad: t.prediction.boom_roll_rad,
            centre_disp_m: t.prediction.centre_disp_m,
            imu_roll_rad: if t.imu.valid {
                t.imu.roll_rad
            } else {
                f64::NAN
            },
            lvdt_disp_m: if t.lvdt.valid {
                t.lvdt.disp_mm * 1e-3
            } else {
                f64::NAN
            },
        }
    }
}

impl MetricsMsg {
    /// The live metrics of a tick record.
    pub fn from_tick(t: &TickRecord) -> Self {
        let m = t.metrics;
        Self {
            cycle: t.cycle,
            tick_time_ns: t.tick_time_ns,
            roll_rms_measured_rad: m.roll_rms_measured_rad,
            roll_rms_predicted_rad: m.roll_rms_predicted_rad,
            roll_window_rms_measured_rad: m.roll_window_rms_measured_rad,
            roll_window_rms_predicted_rad: m.roll_window_rms_predicted_rad,
            roll_rmse_rad: m.roll_rmse_rad,
            roll_correlation: m.roll_correlation,
            disp_rms_measured_m: m.disp_rms_measured_m,
            disp_rms_predicted_m: m.disp_rms_predicted_m,
            disp_window_rms_measured_m: m.disp_window_rms_measured_m,
            disp_window_rms_predicted_m: m.disp_window_rms_predicted_m,
            disp_rmse_m: m.disp_rmse_m,
            disp_correlation: m.disp_correlation,
        }
    }
}

impl TimingMsg {
    /// The loop timing of a tick record.
    pub fn from_tick(t: &TickRecord) -> Self {
        Self {
            cycle: t.cycle,
            tick_time_ns: t.tick_time_ns,
            lateness_ns: t.timing.lateness_ns,
            compute_ns: t.timing.compute_ns,
            overruns: t.timing.overruns,
        }
    }
}

impl DropsMsg {
    /// The drop counter of a tick record.
    pub fn from_tick(t: &TickRecord) -> Self {
        Self {
            cycle: t.cycle,
            tick_time_ns: t.tick_time_ns,
            queue_drops: t.queue_drops,
        }
    }
}
