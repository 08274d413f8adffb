//! The operator protocol: newline-delimited JSON over a Unix stream socket. The full
//! description, with an example exchange for every request, is `src/api/PROTOCOL.md`,
//! included below.
//!
//! Client → server: one request object per line, `{"id": N, "type": "...", ...}`; the
//! server answers each with exactly one `ok` or `error` line carrying the same `id`.
//! Server → client pushes (`telemetry`, `event`) carry no `id` and come only after
//! `subscribe`.
#![doc = include_str!("PROTOCOL.md")]

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::backend::{ApiError, ClientInfo, ErrorCode, RunRequest};
use super::fault::FaultRequest;
use super::types::{Event, RunInfo, StatusSnapshot, Telemetry};

/// Protocol version carried by `hello`. Bumped on any incompatible change.
pub const PROTOCOL_VERSION: u32 = 2;

/// Longest request line the server accepts, bytes (without the newline).
pub const MAX_REQUEST_LINE_BYTES: usize = 64 * 1024;

/// Default telemetry rate of a subscription, Hz.
pub const DEFAULT_TELEMETRY_RATE_HZ: f64 = 20.0;

/// Highest telemetry rate a subscription may ask for, Hz.
pub const MAX_TELEMETRY_RATE_HZ: f64 = 100.0;

/// Default and largest `limit` of `list_runs`.
pub const MAX_LIST_RUNS: usize = 1000;

/// A request, without its `id`. On the wire the variant is the `type` field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Request {
    /// Handshake: the client's protocol version and name.
    Hello {
        /// Protocol version the client speaks.
        protocol: u32,
        /// Free-text client name, e.g. `rigctl 0.1.0`.
        #[serde(default)]
        client: String,
    },
    /// Daemon status and who holds control.
    Status,
    /// Start a run (needs control; takes it if nobody holds it).
    StartRun {
        /// What to run.
        run: RunRequest,
    },
    /// Controlled park (needs control; takes it if nobody holds it).
    Stop,
    /// Emergency stop; accepted from any client.
    Estop,
    /// Re-arm after a latched fault (needs control; takes it if nobody holds it).
    ResetFault,
    /// Runs the daemon knows of.
    ListRuns {
        /// Newest runs to return (1..=1000, default 1000).
        #[serde(default)]
        limit: Option<usize>,
    },
    /// Start (or re-rate) the push stream of telemetry and events.
    Subscribe {
        /// Telemetry rate, Hz (0 < rate ≤ 100, default 20).
        #[serde(default)]
        rate_hz: Option<f64>,
    },
    /// Become the controlling client.
    TakeControl,
    /// Give control up.
    ReleaseControl,
    /// Mock rig only: switch a simulated fault (needs control; takes it if nobody holds it).
    InjectFault {
        /// The fault.
        fault: FaultRequest,
    },
}

/// Every request `type`, in protocol order.
pub const REQUEST_TYPES: [&str; 11] = [
    "hello",
    "status",
    "start_run",
    "stop",
    "estop",
    "reset_fault",
    "list_runs",
    "subscribe",
    "take_control",
    "release_control",
    "inject_fault",
];

impl Request {
    /// The request's `type`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Hello { .. } => "hello",
            Self::Status => "status",
            Self::StartRun { .. } => "start_run",
            Self::Stop => "stop",
            Self::Estop => "estop",
            Self::ResetFault => "reset_fault",
            Self::ListRuns { .. } => "list_runs",
            Self::Subscribe { .. } => "subscribe",
            Self::TakeControl => "take_control",
            Self::ReleaseControl => "release_control",
            Self::InjectFault { .. } => "inject_fault",
        }
    }

    /// True for requests that need control (all that move, re-arm or break the rig, except
    /// e-stop).
    pub fn needs_control(&self) -> bool {
        matches!(
            self,
            Self::StartRun { .. } | Self::Stop | Self::ResetFault | Self::InjectFault { .. }
        )
    }

    /// Encodes the request with `id` as one line, newline included.
    pub fn encode(&self, id: u64) -> Result<String, serde_json::Error> {
        let mut value = serde_json::to_value(self)?;
        if let Value::Object(map) = &mut value {
            map.insert("id".into(), Value::from(id));
        }
        let mut line = serde_json::to_string(&value)?;
        line.push('\n');
        Ok(line)
    }
}

/// A request line that could not be decoded: the error to answer with and the `id` to
/// echo, if one could be read.
#[derive(Debug, Clone, PartialEq)]
pub struct BadRequest {
    /// The request's `id`, when it was present and valid.
    pub id: Option<u64>,
    /// `malformed` or `unknown_request`.
    pub error: ApiError,
}

/// Decodes one request line (without its newline).
///
/// Order of checks: JSON syntax, an object, `id`, `type` (unknown → `unknown_request`), the
/// request's own fields (missing, mistyped, unknown or invalid → `malformed`).
pub fn decode_request(line: &[u8]) -> Result<(u64, Request), BadRequest> {
    let bad = |id, message: String| BadRequest {
        id,
        error: ApiError::malformed(message),
    };
    let value: Value =
        serde_json::from_slice(line).map_err(|e| bad(None, format!("not valid JSON: {e}")))?;
    let Value::Object(mut map) = value else {
        return Err(bad(None, "a request must be a JSON object".into()));
    };
    let id = match map.remove("id") {
        None => return Err(bad(None, "missing field `id`".into())),
        Some(v) => v
            .as_u64()
            .ok_or_else(|| bad(None, format!("`id` = {v} must be an integer 0..2^64-1")))?,
    };
    let type_name = match map.get("type") {
        None => return Err(bad(Some(id), "missing field `type`".into())),
        Some(Value::String(s)) => s.clone(),
        Some(v) => return Err(bad(Some(id), format!("`type` = {v} must be a string"))),
    };
    if !REQUEST_TYPES.contains(&type_name.as_str()) {
        return Err(BadRequest {
            id: Some(id),
            error: ApiError::new(
                ErrorCode::UnknownRequest,
                format!(
                    "unknown request type `{type_name}` (known: {})",
                    REQUEST_TYPES.join(", ")
                ),
            ),
        });
    }
    // serde ignores extra fields next to the tag of a unit variant; refuse them here.
    const NO_FIELDS: [&str; 6] = [
        "status",
        "stop",
        "estop",
        "reset_fault",
        "take_control",
        "release_control",
    ];
    if NO_FIELDS.contains(&type_name.as_str())
        && let Some(extra) = map.keys().find(|k| *k != "type")
    {
        return Err(bad(
            Some(id),
            format!("{type_name}: unknown field `{extra}`; this request takes no fields"),
        ));
    }
    let request: Request = serde_json::from_value(Value::Object(map))
        .map_err(|e| bad(Some(id), format!("{type_name}: {e}")))?;
    check_values(&request).map_err(|m| bad(Some(id), format!("{type_name}: {m}")))?;
    Ok((id, request))
}

/// Range checks serde cannot express.
fn check_values(request: &Request) -> Result<(), String> {
    match request {
        Request::Subscribe {
            rate_hz: Some(rate),
        } if !(rate.is_finite() && *rate > 0.0 && *rate <= MAX_TELEMETRY_RATE_HZ) => Err(format!(
            "rate_hz = {rate} must be greater than 0 and at most {MAX_TELEMETRY_RATE_HZ}"
        )),
        Request::ListRuns { limit: Some(n) } if !(1..=MAX_LIST_RUNS).contains(n) => {
            Err(format!("limit = {n} must be between 1 and {MAX_LIST_RUNS}"))
        }
        Request::InjectFault { fault } => fault.check().map_err(|m| format!("fault: {m}")),
        _ => Ok(()),
    }
}

/// A line from server to client.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ServerMessage {
    /// Success answer to request `id`; `result`'s shape depends on the request (see the
    /// reply types in this module).
    Ok {
        /// The request's `id`.
        id: u64,
        /// The payload.
        result: Value,
    },
    /// Error answer to request `id` (`null` when the line had no readable `id`).
    Error {
        /// The request's `id`, if it could be read.
        id: Option<u64>,
        /// The error.
        error: ApiError,
    },
    /// A decimated telemetry sample (after `subscribe`).
    Telemetry {
        /// Telemetry frames this connection lost so far because it read too slowly.
        dropped_frames: u64,
        /// Events this connection lost so far because it read too slowly.
        dropped_events: u64,
        /// The sample.
        sample: Telemetry,
    },
    /// An event (after `subscribe`).
    Event {
        /// The event.
        event: Event,
    },
}

impl ServerMessage {
    /// An `ok` answer with `payload` serialised as its `result`.
    pub fn ok(id: u64, payload: &impl Serialize) -> Self {
        match serde_json::to_value(payload) {
            Ok(result) => Self::Ok { id, result },
            Err(e) => Self::Error {
                id: Some(id),
                error: ApiError::internal(format!("cannot encode the answer: {e}")),
            },
        }
    }

    /// Encodes the message as one line, newline included.
    pub fn encode(&self) -> String {
        let mut line = serde_json::to_string(self).unwrap_or_else(|e| {
            // Only a payload with a non-string map key could fail; answer with what we know.
            format!(
                r#"{{"type":"error","id":null,"error":{{"code":"internal","message":"cannot encode a message: {}"}}}}"#,
                e.to_string().replace(['"', '\\'], "'")
            )
        });
        line.push('\n');
        line
    }

    /// Decodes one server line (without its newline).
    pub fn decode(line: &[u8]) -> Result<Self, serde_json::Error> {
        serde_json::from_slice(line)
    }
}

/// `result` of `hello`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HelloReply {
    /// Protocol version the server speaks.
    pub protocol: u32,
    /// Server name and version, e.g. `rigd 0.1.0`.
    pub server: String,
    /// Rig name.
    pub rig: String,
    /// This connection's client id.
    pub client_id: u64,
    /// Who holds control now.
    pub control: ControlInfo,
}

/// Who holds control, as seen by the asking client.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControlInfo {
    /// The controlling client, if any.
    pub holder: Option<ClientInfo>,
    /// True if the asking client is the holder.
    pub you: bool,
}

/// `result` of `status`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StatusReply {
    /// The daemon's status.
    pub status: StatusSnapshot,
    /// Who holds control.
    pub control: ControlInfo,
}

/// `result` of `list_runs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunList {
    /// Runs the daemon knows of in all.
    pub total: usize,
    /// The newest `limit` of them, oldest first.
    pub runs: Vec<RunInfo>,
}

/// `result` of `subscribe`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SubscribeReply {
    /// Telemetry rate granted, Hz.
    pub rate_hz: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn code(line: &str) -> (Option<u64>, ErrorCode, String) {
        let e = decode_request(line.as_bytes()).unwrap_err();
        (e.id, e.error.code, e.error.message)
    }

    #[test]
    fn every_request_type_encodes_and_decodes_to_itself() {
        let run = RunRequest::Signal(
            crate::api::SignalRun::new("drive-signals/x.toml", 0.5, None, None).unwrap(),
        );
        let all = [
            Request::Hello {
                protocol: 1,
                client: "t".into(),
            },
            Request::Status,
            Request::StartRun { run },
            Request::Stop,
            Request::Estop,
            Request::ResetFault,
            Request::ListRuns { limit: Some(3) },
            Request::Subscribe { rate_hz: None },
            Request::TakeControl,
            Request::ReleaseControl,
            Request::InjectFault {
                fault: crate::api::FaultRequest::DriveSilent { leg: 2 },
            },
        ];
        for (i, r) in all.iter().enumerate() {
            assert_eq!(r.type_name(), REQUEST_TYPES[i]);
            let line = r.encode(40 + i as u64).unwrap();
            assert!(line.ends_with('\n') && !line[..line.len() - 1].contains('\n'));
            let (id, back) = decode_request(line.trim_end().as_bytes()).unwrap();
            assert_eq!((id, &back), (40 + i as u64, r));
        }
    }

    #[test]
    fn decode_reports_the_first_problem_with_the_right_code() {
        assert_eq!(code("{not json").1, ErrorCode::Malformed);
        assert_eq!(code("[1,2]").1, ErrorCode::Malformed);
        let (id, c, m) = code(r#"{"type":"status"}"#);
        assert_eq!((id, c), (None, ErrorCode::Malformed));
        assert!(m.contains("`id`"), "{m}");
        assert_eq!(code(r#"{"id":-1,"type":"status"}"#).0, None);
        let (id, c, m) = code(r#"{"id":5,"type":"launch"}"#);
        assert_eq!((id, c), (Some(5), ErrorCode::UnknownRequest));
        assert!(m.contains("launch") && m.contains("start_run"), "{m}");
        let (id, c, m) = code(r#"{"id":6,"type":"start_run"}"#);
        assert_eq!((id, c), (Some(6), ErrorCode::Malformed));
        assert!(m.contains("missing field `run`"), "{m}");
        let (_, c, m) = code(r#"{"id":7,"type":"start_run","run":{"kind":"signal","spec":3}}"#);
        assert_eq!(c, ErrorCode::Malformed);
        assert!(m.contains("invalid type"), "{m}");
        let (_, _, m) = code(
            r#"{"id":8,"type":"start_run","run":{"kind":"signal","spec":"a","amplitud_scale":2}}"#,
        );
        assert!(m.contains("amplitud_scale"), "{m}");
        let (_, _, m) = code(r#"{"id":9,"type":"start_run","run":{"kind":"release"}}"#);
        assert!(m.contains("roll_deg"), "{m}");
        let (_, _, m) = code(
            r#"{"id":9,"type":"start_run","run":{"kind":"release","roll_deg":1,"lift_mm":2}}"#,
        );
        assert!(m.contains("not both"), "{m}");
        let (_, _, m) = code(r#"{"id":10,"type":"subscribe","rate_hz":1000}"#);
        assert!(m.contains("rate_hz"), "{m}");
        let (_, _, m) = code(r#"{"id":11,"type":"status","verbose":true}"#);
        assert!(m.contains("verbose"), "{m}");
        let (_, _, m) = code(
            r#"{"id":12,"type":"start_run","run":{"kind":"hold","pose":{"heave_m":0.1},"duration_s":-1}}"#,
        );
        assert!(m.contains("duration_s"), "{m}");
    }

    /// `result` decoded as the reply type of `request` and encoded again.
    fn typed_round_trip(request: &Request, result: &Value) -> Value {
        fn via<T: serde::de::DeserializeOwned + Serialize>(v: &Value) -> Value {
            let typed: T = serde_json::from_value(v.clone()).unwrap_or_else(|e| panic!("{e}: {v}"));
            serde_json::to_value(typed).unwrap()
        }
        use crate::api::CommandAck;
        match request {
            Request::Hello { .. } => via::<HelloReply>(result),
            Request::Status => via::<StatusReply>(result),
            Request::StartRun { .. }
            | Request::Stop
            | Request::Estop
            | Request::ResetFault
            | Request::InjectFault { .. } => via::<CommandAck>(result),
            Request::ListRuns { .. } => via::<RunList>(result),
            Request::Subscribe { .. } => via::<SubscribeReply>(result),
            Request::TakeControl | Request::ReleaseControl => via::<ControlInfo>(result),
        }
    }

    /// Every example exchange in PROTOCOL.md is what this code does: each `>` line decodes
    /// (or fails exactly as the `<` line after it says), and each `<` line decodes into a
    /// message that encodes back to the same JSON.
    #[test]
    fn the_examples_in_protocol_md_are_true() {
        let doc = include_str!("PROTOCOL.md");
        let lines: Vec<&str> = doc.lines().collect();
        let (mut requests, mut answers) = (0, 0);
        for (i, line) in lines.iter().enumerate() {
            if let Some(req) = line.strip_prefix("> ") {
                requests += 1;
                let answer = lines[i + 1].strip_prefix("< ").expect("an answer follows");
                let answer = ServerMessage::decode(answer.as_bytes()).unwrap();
                match (decode_request(req.as_bytes()), answer) {
                    (Ok((id, r)), ServerMessage::Ok { id: aid, result }) => {
                        assert_eq!(id, aid, "{req}");
                        assert_eq!(typed_round_trip(&r, &result), result, "answer to {req}");
                        let back: Value =
                            serde_json::from_str(r.encode(id).unwrap().trim()).unwrap();
                        let orig: Value = serde_json::from_str(req).unwrap();
                        assert_eq!(back, orig, "request does not round trip: {req}");
                    }
                    (Ok((id, _)), ServerMessage::Error { id: aid, error }) => {
                        assert_eq!(Some(id), aid, "{req}");
                        assert!(
                            !matches!(error.code, ErrorCode::Malformed | ErrorCode::UnknownRequest),
                            "doc says {req} is refused as {}, but it decodes",
                            error.code
                        );
                    }
                    (Err(bad), ServerMessage::Error { id, error }) => {
                        assert_eq!((bad.id, bad.error), (id, error), "{req}");
                    }
                    (Err(bad), ServerMessage::Ok { .. }) => {
                        panic!("doc says {req} is accepted, but: {}", bad.error)
                    }
                    (_, other) => panic!("not an answer: {other:?}"),
                }
            } else if let Some(msg) = line.strip_prefix("< ") {
                answers += 1;
                let decoded =
                    ServerMessage::decode(msg.as_bytes()).unwrap_or_else(|e| panic!("{e}: {msg}"));
                let back: Value = serde_json::from_str(decoded.encode().trim()).unwrap();
                let orig: Value = serde_json::from_str(msg).unwrap();
                assert_eq!(back, orig, "server line does not round trip: {msg}");
            }
        }
        assert!(
            requests >= 20 && answers >= requests,
            "{requests} {answers}"
        );
        for t in REQUEST_TYPES {
            let heading = format!("### `{t}`");
            assert!(doc.contains(&heading), "no section for {t}");
        }
    }

    #[test]
    fn server_messages_round_trip() {
        let msgs = [
            ServerMessage::ok(3, &SubscribeReply { rate_hz: 20.0 }),
            ServerMessage::Error {
                id: None,
                error: ApiError::refused("pre-flight failed", vec!["leg 3".into()]),
            },
            ServerMessage::Event {
                event: Event::Notice {
                    t_s: 1.5,
                    message: "hi".into(),
                },
            },
        ];
        for m in msgs {
            let line = m.encode();
            assert_eq!(
                ServerMessage::decode(line.trim_end().as_bytes()).unwrap(),
                m
            );
        }
    }
}
