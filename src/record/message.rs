//! The JSON messages of each MCAP channel, their JSON Schemas, topic and metadata names.
//!
//! Foxglove-friendly: every message is a shallow object with named per-leg fields (`l1_m` …
//! `l6_m`), SI units in the field names, and the tick's `cycle` and `tick_time_ns` so channels
//! can be joined exactly. The same structs serve the writer (encode) and the reader (decode),
//! and each struct's JSON Schema is generated from the same field list, so they cannot drift.
//!
//! Non-finite numbers are written as `null` (JSON has no NaN) and read back as NaN.

use std::borrow::Cow;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Channel topics.
pub mod topic {
    /// Motion-base state per tick ([`StateMsg`](super::StateMsg)).
    pub const RIG_STATE: &str = "/rig/state";
    /// Commanded platform pose ([`PoseMsg`](super::PoseMsg)).
    pub const POSE_COMMANDED: &str = "/pose/commanded";
    /// Platform pose from forward kinematics ([`MeasuredPoseMsg`](super::MeasuredPoseMsg)).
    pub const POSE_MEASURED: &str = "/pose/measured";
    /// Leg-length setpoints ([`LegsMsg`](super::LegsMsg)).
    pub const LEGS_SETPOINT: &str = "/legs/setpoint";
    /// Leg-length feedback ([`LegsMsg`](super::LegsMsg)).
    pub const LEGS_FEEDBACK: &str = "/legs/feedback";
    /// Following error per leg ([`LegsMsg`](super::LegsMsg)).
    pub const LEGS_FOLLOWING_ERROR: &str = "/legs/following_error";
    /// Per-leg drive states ([`DrivesMsg`](super::DrivesMsg)).
    pub const DRIVES_STATE: &str = "/drives/state";
    /// IMU sample used by the tick ([`ImuMsg`](super::ImuMsg)).
    pub const IMU: &str = "/imu";
    /// LVDT sample used by the tick ([`LvdtMsg`](super::LvdtMsg)).
    pub const LVDT: &str = "/lvdt";
    /// Suspension-model prediction beside the measurements ([`PredictionMsg`](super::PredictionMsg)).
    pub const MODEL_PREDICTION: &str = "/model/prediction";
    /// Live comparison figures, decimated ([`MetricsMsg`](super::MetricsMsg)).
    pub const METRICS_LIVE: &str = "/metrics/live";
    /// Loop timing per tick ([`TimingMsg`](super::TimingMsg)).
    pub const TIMING_LOOP: &str = "/timing/loop";
    /// Record-queue drop counter, decimated and on change ([`DropsMsg`](super::DropsMsg)).
    pub const RECORDER_DROPS: &str = "/recorder/drops";
    /// State changes, faults and operator commands ([`EventMsg`](super::EventMsg)).
    pub const EVENTS: &str = "/events";
    /// The same events as `foxglove.Log` for Foxglove's log panel ([`LogMsg`](super::LogMsg)).
    pub const LOG: &str = "/log";
}

/// Names of the MCAP metadata records.
pub mod metadata {
    /// The rig config TOML text (key `toml`).
    pub const RIG_CONFIG: &str = "rig_config";
    /// The drive-signal spec text (key `text`).
    pub const SIGNAL_SPEC: &str = "signal_spec";
    /// Software identity: `name`, `version`, and `git_describe` when known at build time.
    pub const SOFTWARE: &str = "software";
    /// Run identity and recorder settings, plus the caller's extra pairs.
    pub const RUN: &str = "run";
    /// Written at finish: the caller's summary pairs plus `recorder.*` counters.
    pub const RUN_SUMMARY: &str = "run_summary";
    /// `run` key: the suspension parameters the run's live model ran on: the set (`initial`,
    /// `optimum`; the run's own or the rig config's) and the config's overrides, as
    /// [`crate::config::SuspensionConfig::parameters_label`] names them.
    pub const RUN_PARAMETERS_KEY: &str = "suspension_parameters";
}

/// JSON type of a schema field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JsonType {
    /// An integer.
    Integer,
    /// A number, or `null` for a non-finite value.
    Number,
    /// `true` / `false`.
    Boolean,
    /// A string.
    String,
}

/// One field of a message schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    /// JSON key.
    pub name: &'static str,
    /// JSON type.
    pub json_type: JsonType,
    /// Whether every message carries it.
    pub required: bool,
    /// What it is, with its unit.
    pub description: &'static str,
}

/// A channel's message type: a schema name and a flat field list the JSON Schema is made of.
pub trait Message: Serialize + for<'de> Deserialize<'de> {
    /// The MCAP schema name.
    const SCHEMA_NAME: &'static str;
    /// The fields, in serialisation order.
    const FIELDS: &'static [Field];

    /// The JSON Schema (encoding `jsonschema`) of this message.
    fn json_schema() -> serde_json::Value {
        flat_schema(Self::SCHEMA_NAME, Self::FIELDS)
    }
}

/// A flat JSON Schema object from a field list.
fn flat_schema(title: &str, fields: &[Field]) -> serde_json::Value {
    let mut properties = serde_json::Map::new();
    let mut required = Vec::new();
    for f in fields {
        let ty = match f.json_type {
            JsonType::Integer => serde_json::json!("integer"),
            JsonType::Number => serde_json::json!(["number", "null"]),
            JsonType::Boolean => serde_json::json!("boolean"),
            JsonType::String => serde_json::json!("string"),
        };
        properties.insert(
            f.name.to_string(),
            serde_json::json!({ "type": ty, "description": f.description.trim() }),
        );
        if f.required {
            required.push(serde_json::json!(f.name));
        }
    }
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "type": "object",
        "properties": properties,
        "required": required,
    })
}

/// How one Rust field type maps onto JSON (private plumbing of [`message!`]).
trait JsonField: Sized {
    const JSON_TYPE: JsonType;
    fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error>;
    fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error>;
}

macro_rules! plain_json_field {
    ($t:ty, $j:expr) => {
        impl JsonField for $t {
            const JSON_TYPE: JsonType = $j;
            fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                self.serialize(s)
            }
            fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                <$t>::deserialize(d)
            }
        }
    };
}
plain_json_field!(u64, JsonType::Integer);
plain_json_field!(i64, JsonType::Integer);
plain_json_field!(u8, JsonType::Integer);
plain_json_field!(bool, JsonType::Boolean);

impl JsonField for f64 {
    const JSON_TYPE: JsonType = JsonType::Number;
    fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ser_f64(self, s)
    }
    fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        de_f64(d)
    }
}

impl JsonField for Cow<'static, str> {
    const JSON_TYPE: JsonType = JsonType::String;
    fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self)
    }
    fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d).map(Cow::Owned)
    }
}

pub(crate) fn ser_f64<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_none()
    }
}

pub(crate) fn de_f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Declares a flat message struct with all fields required, plus its [`Message`] impl.
macro_rules! message {
    (
        $(#[doc = $doc:literal])*
        $name:ident = $schema:literal {
            $( $(#[doc = $fdoc:literal])+ $field:ident : $ty:ty ),+ $(,)?
        }
    ) => {
        $(#[doc = $doc])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        pub struct $name {
            $(
                $(#[doc = $fdoc])+
                #[serde(serialize_with = "JsonField::ser", deserialize_with = "JsonField::de")]
                pub $field: $ty,
            )+
        }

        impl Message for $name {
            const SCHEMA_NAME: &'static str = $schema;
            const FIELDS: &'static [Field] = &[$(Field {
                name: stringify!($field),
                json_type: <$ty as JsonField>::JSON_TYPE,
                required: true,
                description: concat!($($fdoc),+),
            }),+];
        }
    };
}

message! {
    /// `/rig/state`: the motion-base state at each tick.
    StateMsg = "rigd.RigState" {
        /// Tick counter.
        cycle: u64,
        /// Tick time, ns since daemon start (injected clock).
        tick_time_ns: u64,
        /// Time since the run started, s.
        run_time_s: f64,
        /// State code (plottable).
        state_code: u8,
        /// State name.
        state: Cow<'static, str>,
    }
}

message! {
    /// `/pose/commanded`: the commanded platform pose, SI.
    PoseMsg = "rigd.Pose" {
        /// Tick counter.
        cycle: u64,
        /// Tick time, ns since daemon start.
        tick_time_ns: u64,
        /// Forward excursion, m.
        surge_m: f64,
        /// Leftward excursion, m.
        sway_m: f64,
        /// Upward excursion from neutral, m.
        heave_m: f64,
        /// Rotation about X, rad (positive lifts the left side).
        roll_rad: f64,
        /// Rotation about Y, rad (positive puts the nose down).
        pitch_rad: f64,
        /// Rotation about Z, rad.
        yaw_rad: f64,
    }
}

message! {
    /// `/pose/measured`: the platform pose by forward kinematics from leg feedback, SI.
    MeasuredPoseMsg = "rigd.MeasuredPose" {
        /// Tick counter.
        cycle: u64,
        /// Tick time, ns since daemon start.
        tick_time_ns: u64,
        /// Forward excursion, m.
        surge_m: f64,
        /// Leftward excursion, m.
        sway_m: f64,
        /// Upward excursion from neutral, m.
        heave_m: f64,
        /// Rotation about X, rad.
        roll_rad: f64,
        /// Rotation about Y, rad.
        pitch_rad: f64,
        /// Rotation about Z, rad.
        yaw_rad: f64,
        /// Whether forward kinematics converged this tick.
        fk_ok: bool,
    }
}

message! {
    /// `/legs/setpoint`, `/legs/feedback`, `/legs/following_error`: one value per leg, m.
    LegsMsg = "rigd.Legs" {
        /// Tick counter.
        cycle: u64,
        /// Tick time, ns since daemon start.
        tick_time_ns: u64,
        /// Leg 1, m.
        l1_m: f64,
        /// Leg 2, m.
        l2_m: f64,
        /// Leg 3, m.
        l3_m: f64,
        /// Leg 4, m.
        l4_m: f64,
        /// Leg 5, m.
        l5_m: f64,
        /// Leg 6, m.
        l6_m: f64,
    }
}

message! {
    /// `/drives/state`: each leg's drive state as code and name.
    DrivesMsg = "rigd.DriveStates" {
        /// Tick counter.
        cycle: u64,
        /// Tick time, ns since daemon start.
        tick_time_ns: u64,
        /// Leg 1 drive-state code.
        l1_code: u8,
        /// Leg 2 drive-state code.
        l2_code: u8,
        /// Leg 3 drive-state code.
        l3_code: u8,
        /// Leg 4 drive-state code.
        l4_code: u8,
        /// Leg 5 drive-state code.
        l5_code: u8,
        /// Leg 6 drive-state code.
        l6_code: u8,
        /// Leg 1 drive-state name.
        l1_state: Cow<'static, str>,
        /// Leg 2 drive-state name.
        l2_state: Cow<'static, str>,
        /// Leg 3 drive-state name.
        l3_state: Cow<'static, str>,
        /// Leg 4 drive-state name.
        l4_state: Cow<'static, str>,
        /// Leg 5 drive-state name.
        l5_state: Cow<'static, str>,
        /// Leg 6 drive-state name.
        l6_state: Cow<'static, str>,
    }
}

message! {
    /// `/imu`: the IMU sample the tick used.
    ImuMsg = "rigd.Imu" {
        /// Tick counter.
        cycle: u64,
        /// Tick time, ns since daemon start.
        tick_time_ns: u64,
        /// Boom roll, rad.
        roll_rad: f64,
        /// Boom pitch, rad.
        pitch_rad: f64,
        /// Whether the sample is usable.
        valid: bool,
        /// Sample age at the tick, s.
        age_s: f64,
    }
}

message! {
    /// `/lvdt`: the LVDT sample the tick used.
    LvdtMsg = "rigd.Lvdt" {
        /// Tick counter.
        cycle: u64,
        /// Tick time, ns since daemon start.
        tick_time_ns: u64,
        /// Boom-centre displacement, mm.
        disp_mm: f64,
        /// Whether the sample is usable.
        valid: bool,
        /// Sample age at the tick, s.
        age_s: f64,
    }
}

message! {
    /// `/model/prediction`: model output beside the measurement it predicts (same units), so
    /// one plot shows θ vs IMU roll and u vs LVDT. Measured values are null when invalid.
    PredictionMsg = "rigd.Prediction" {
        /// Tick counter.
        cycle: u64,
        /// Tick time, ns since daemon start.
        tick_time_ns: u64,
        /// Predicted boom roll θ, rad.
        boom_roll_rad: f64,
        /// Predicted boom-centre displacement u, m.
        centre_disp_m: f64,
        /// Measured boom roll (IMU), rad; null when the sample is invalid.
        imu_roll_rad: f64,
        /// Measured centre displacement (LVDT), m; null when the sample is invalid.
        lvdt_disp_m: f64,
    }
}

message! {
    /// `/metrics/live`: running and windowed comparison of measured and predicted motion.
    MetricsMsg = "rigd.LiveMetrics" {
        /// Tick counter.
        cycle: u64,
        /// Tick time, ns since daemon start.
        tick_time_ns: u64,
        /// RMS measured roll since run start, rad.
        roll_rms_measured_rad: f64,
        /// RMS predicted roll since run start, rad.
        roll_rms_predicted_rad: f64,
        /// Windowed RMS measured roll, rad.
        roll_window_rms_measured_rad: f64,
        /// Windowed RMS predicted roll, rad.
        roll_window_rms_predicted_rad: f64,
        /// RMSE predicted vs measured roll, rad.
        roll_rmse_rad: f64,
        /// Correlation predicted vs measured roll.
        roll_correlation: f64,
        /// RMS measured displacement since run start, m.
        disp_rms_measured_m: f64,
        /// RMS predicted displacement since run start, m.
        disp_rms_predicted_m: f64,
        /// Windowed RMS measured displacement, m.
        disp_window_rms_measured_m: f64,
        /// Windowed RMS predicted displacement, m.
        disp_window_rms_predicted_m: f64,
        /// RMSE predicted vs measured displacement, m.
        disp_rmse_m: f64,
        /// Correlation predicted vs measured displacement.
        disp_correlation: f64,
    }
}

message! {
    /// `/timing/loop`: how the tick kept its deadline.
    TimingMsg = "rigd.LoopTiming" {
        /// Tick counter.
        cycle: u64,
        /// Tick time, ns since daemon start.
        tick_time_ns: u64,
        /// Wake-up lateness after the deadline, ns.
        lateness_ns: i64,
        /// Tick compute time, ns: a wall-clock measurement of the host, so it differs
        /// between two identical simulated runs (nothing else does but the UTC start).
        compute_ns: u64,
        /// Deadline overruns since start.
        overruns: u64,
    }
}

message! {
    /// `/recorder/drops`: records the queue had dropped, as the control thread last read it.
    DropsMsg = "rigd.RecorderDrops" {
        /// Tick counter.
        cycle: u64,
        /// Tick time, ns since daemon start.
        tick_time_ns: u64,
        /// Records dropped so far.
        queue_drops: u64,
    }
}

/// A fixed text as a message field (borrowed, so encoding does not allocate).
pub(crate) fn text(s: &'static str) -> Cow<'static, str> {
    Cow::Borrowed(s)
}

pub use super::event_msg::{
    EventMsg, LOG_LEVEL_ERROR, LOG_LEVEL_INFO, LOG_LEVEL_WARNING, LogMsg, LogTime, RecordedEvent,
};

#[cfg(test)]
mod tests {
    use super::super::types::{
        ImuSample, LiveMetrics, LoopTiming, LvdtSample, NamedCode, Prediction, TickRecord,
    };
    use super::*;

    fn tick() -> TickRecord {
        TickRecord {
            cycle: 1234,
            tick_time_ns: 2_468_000_000,
            run_time_s: 1.5,
            state: NamedCode::new(3, "running"),
            commanded_pose: [0.01, -0.02, 0.03, 0.1, -0.05, 0.002],
            measured_pose: [0.011, -0.019, 0.029, 0.099, -0.051, 0.0021],
            fk_ok: true,
            leg_setpoint_m: [1.1, 1.2, 1.3, 1.4, 1.5, 1.6],
            leg_feedback_m: [1.11, 1.21, 1.31, 1.41, 1.51, 1.61],
            following_error_m: [-0.01; 6],
            drive_state: [NamedCode::new(39, "operation_enabled"); 6],
            imu: ImuSample {
                roll_rad: 0.0123,
                pitch_rad: -0.004,
                valid: false,
                age_s: f64::INFINITY,
            },
            lvdt: LvdtSample {
                disp_mm: 61.8,
                valid: true,
                age_s: 0.004,
            },
            prediction: Prediction {
                boom_roll_rad: 0.0105,
                centre_disp_m: 0.0606,
            },
            metrics: LiveMetrics {
                roll_correlation: f64::NAN,
                ..LiveMetrics::default()
            },
            timing: LoopTiming {
                lateness_ns: -1200,
                compute_ns: 85_000,
                overruns: 2,
            },
            queue_drops: 5,
        }
    }

    /// The serialised object has exactly the schema's fields, each of the schema's type.
    fn check<M: Message>(msg: &M) {
        let v = serde_json::to_value(msg).unwrap();
        let obj = v.as_object().unwrap();
        let names: Vec<&str> = M::FIELDS.iter().map(|f| f.name).collect();
        let keys: Vec<&str> = obj.keys().map(String::as_str).collect();
        for k in &keys {
            assert!(names.contains(k), "{}: {k} not in schema", M::SCHEMA_NAME);
        }
        for f in M::FIELDS {
            let Some(value) = obj.get(f.name) else {
                assert!(!f.required, "{}: {} missing", M::SCHEMA_NAME, f.name);
                continue;
            };
            let ok = match f.json_type {
                JsonType::Integer => value.is_u64() || value.is_i64(),
                JsonType::Number => value.is_number() || value.is_null(),
                JsonType::Boolean => value.is_boolean(),
                JsonType::String => value.is_string(),
            };
            assert!(ok, "{}: {} = {value}", M::SCHEMA_NAME, f.name);
        }
        let schema = M::json_schema();
        assert_eq!(schema["type"], "object");
        assert_eq!(schema["title"], M::SCHEMA_NAME);
        let props = schema["properties"].as_object().unwrap();
        assert_eq!(props.len(), M::FIELDS.len());
        for f in M::FIELDS {
            assert!(
                !props[f.name]["description"].as_str().unwrap().is_empty(),
                "{}: {} undocumented",
                M::SCHEMA_NAME,
                f.name
            );
        }
    }

    fn round_trip<M: Message + PartialEq + std::fmt::Debug>(msg: &M) -> M {
        let bytes = serde_json::to_vec(msg).unwrap();
        serde_json::from_slice(&bytes).unwrap()
    }

    #[test]
    fn every_message_matches_its_schema() {
        let t = tick();
        check(&StateMsg::from_tick(&t));
        check(&PoseMsg::from_tick(&t));
        check(&MeasuredPoseMsg::from_tick(&t));
        check(&LegsMsg::from_array(
            t.cycle,
            t.tick_time_ns,
            t.leg_setpoint_m,
        ));
        check(&DrivesMsg::from_tick(&t));
        check(&ImuMsg::from_tick(&t));
        check(&LvdtMsg::from_tick(&t));
        check(&PredictionMsg::from_tick(&t));
        check(&MetricsMsg::from_tick(&t));
        check(&TimingMsg::from_tick(&t));
        check(&DropsMsg::from_tick(&t));
    }

    #[test]
    fn every_event_kind_matches_the_event_schema() {
        use super::super::types::{Event, EventKind};
        let code = NamedCode::new(1, "x");
        for kind in [
            EventKind::StateChange {
                from: code,
                to: code,
                reason: code,
            },
            EventKind::Fault {
                rule_id: "SAF-001",
                reaction: code,
                leg_index: Some(5),
                value: 1.0,
                limit: f64::NAN,
                detail: "leg overtravel",
            },
            EventKind::Command {
                command: "park",
                accepted: true,
                detail: "",
            },
        ] {
            let e = Event {
                cycle: 1,
                tick_time_ns: 2,
                kind,
            };
            let msg = EventMsg::from_event(&e);
            check(&msg);
            assert_eq!(round_trip(&msg).cycle, 1);
            let v = serde_json::to_value(&msg).unwrap();
            assert_eq!(v["kind"], kind.name());
        }
    }

    #[test]
    fn per_leg_fields_are_named_and_ordered() {
        let t = tick();
        let v = serde_json::to_value(LegsMsg::from_array(0, 0, t.leg_setpoint_m)).unwrap();
        assert_eq!(v["l1_m"], 1.1);
        assert_eq!(v["l6_m"], 1.6);
        let d = serde_json::to_value(DrivesMsg::from_tick(&t)).unwrap();
        assert_eq!(d["l3_code"], 39);
        assert_eq!(d["l3_state"], "operation_enabled");
    }

    #[test]
    fn values_survive_json_exactly_and_non_finite_become_null() {
        let t = tick();
        let pose = round_trip(&PoseMsg::from_tick(&t));
        assert_eq!(pose.pose(), t.commanded_pose);
        let m = round_trip(&MeasuredPoseMsg::from_tick(&t));
        assert_eq!((m.pose(), m.fk_ok), (t.measured_pose, true));
        let timing = round_trip(&TimingMsg::from_tick(&t));
        assert_eq!(timing.lateness_ns, -1200);
        // Infinite age: JSON null, read back as NaN.
        let imu_json = serde_json::to_value(ImuMsg::from_tick(&t)).unwrap();
        assert!(imu_json["age_s"].is_null());
        assert!(round_trip(&ImuMsg::from_tick(&t)).age_s.is_nan());
        assert!(
            round_trip(&MetricsMsg::from_tick(&t))
                .roll_correlation
                .is_nan()
        );
    }

    #[test]
    fn prediction_sits_beside_valid_measurements_in_the_same_unit() {
        let t = tick();
        let p = PredictionMsg::from_tick(&t);
        assert_eq!(p.centre_disp_m, 0.0606);
        assert!((p.lvdt_disp_m - 0.0618).abs() < 1e-15);
        // IMU invalid in this tick → no measured roll beside the prediction.
        assert!(p.imu_roll_rad.is_nan());
    }
}
