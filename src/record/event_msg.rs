//! The `/events` message (one flat object per state change, fault or command, tagged by
//! `kind`) and the `foxglove.Log` message that mirrors each event for Foxglove's log panel.

use std::borrow::Cow;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::message::{Field, JsonType, Message, de_f64, ser_f64, text};
use super::types::{Event, EventKind};

/// `/events`: one event, written as a shallow object: `cycle`, `tick_time_ns`, `kind` and the
/// kind's own fields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventMsg {
    /// Tick counter at which it happened.
    pub cycle: u64,
    /// Tick time, ns since daemon start.
    pub tick_time_ns: u64,
    /// What happened.
    #[serde(flatten)]
    pub event: RecordedEvent,
}

/// An event as recorded (owned texts when read back). Legs are numbered 1…6 here, as in the
/// `l1_m … l6_m` fields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RecordedEvent {
    /// The state machine moved.
    StateChange {
        /// Code of the state before.
        from_code: u8,
        /// Name of the state before.
        from: Cow<'static, str>,
        /// Code of the state after.
        to_code: u8,
        /// Name of the state after.
        to: Cow<'static, str>,
        /// Code of the reason.
        reason_code: u8,
        /// Name of the reason.
        reason: Cow<'static, str>,
    },
    /// A supervisor rule tripped.
    Fault {
        /// Rule ID, e.g. `SAF-003`.
        rule_id: Cow<'static, str>,
        /// Code of the reaction.
        reaction_code: u8,
        /// Name of the reaction.
        reaction: Cow<'static, str>,
        /// Leg number 1…6, absent for rules that are not per leg.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        leg: Option<u8>,
        /// Value that tripped the rule.
        #[serde(serialize_with = "ser_f64", deserialize_with = "de_f64")]
        value: f64,
        /// Limit it was compared with.
        #[serde(serialize_with = "ser_f64", deserialize_with = "de_f64")]
        limit: f64,
        /// Short description.
        detail: Cow<'static, str>,
    },
    /// An operator command.
    Command {
        /// The command.
        command: Cow<'static, str>,
        /// Whether it was accepted.
        accepted: bool,
        /// Why refused, or a note.
        detail: Cow<'static, str>,
    },
}

impl EventMsg {
    /// The message for an event.
    pub fn from_event(e: &Event) -> Self {
        let event = match e.kind {
            EventKind::StateChange { from, to, reason } => RecordedEvent::StateChange {
                from_code: from.code,
                from: text(from.name),
                to_code: to.code,
                to: text(to.name),
                reason_code: reason.code,
                reason: text(reason.name),
            },
            EventKind::Fault {
                rule_id,
                reaction,
                leg_index,
                value,
                limit,
                detail,
            } => RecordedEvent::Fault {
                rule_id: text(rule_id),
                reaction_code: reaction.code,
                reaction: text(reaction.name),
                leg: leg_index.map(|i| i.saturating_add(1)),
                value,
                limit,
                detail: text(detail),
            },
            EventKind::Command {
                command,
                accepted,
                detail,
            } => RecordedEvent::Command {
                command: text(command),
                accepted,
                detail: text(detail),
            },
        };
        Self {
            cycle: e.cycle,
            tick_time_ns: e.tick_time_ns,
            event,
        }
    }
}

const fn opt(name: &'static str, json_type: JsonType, description: &'static str) -> Field {
    Field {
        name,
        json_type,
        required: false,
        description,
    }
}

impl Message for EventMsg {
    const SCHEMA_NAME: &'static str = "rigd.Event";
    const FIELDS: &'static [Field] = &[
        Field {
            name: "cycle",
            json_type: JsonType::Integer,
            required: true,
            description: "Tick counter.",
        },
        Field {
            name: "tick_time_ns",
            json_type: JsonType::Integer,
            required: true,
            description: "Tick time, ns since daemon start.",
        },
        Field {
            name: "kind",
            json_type: JsonType::String,
            required: true,
            description: "state_change, fault or command.",
        },
        opt(
            "from_code",
            JsonType::Integer,
            "state_change: code of the state before.",
        ),
        opt("from", JsonType::String, "state_change: state before."),
        opt(
            "to_code",
            JsonType::Integer,
            "state_change: code of the state after.",
        ),
        opt("to", JsonType::String, "state_change: state after."),
        opt(
            "reason_code",
            JsonType::Integer,
            "state_change: code of the reason.",
        ),
        opt("reason", JsonType::String, "state_change: reason."),
        opt(
            "rule_id",
            JsonType::String,
            "fault: supervisor rule ID, e.g. SAF-003.",
        ),
        opt(
            "reaction_code",
            JsonType::Integer,
            "fault: code of the reaction.",
        ),
        opt("reaction", JsonType::String, "fault: reaction."),
        opt(
            "leg",
            JsonType::Integer,
            "fault: leg number 1..6 for per-leg rules.",
        ),
        opt(
            "value",
            JsonType::Number,
            "fault: value that tripped the rule.",
        ),
        opt(
            "limit",
            JsonType::Number,
            "fault: limit it was compared with.",
        ),
        opt(
            "command",
            JsonType::String,
            "command: the operator command.",
        ),
        opt(
            "accepted",
            JsonType::Boolean,
            "command: whether it was accepted.",
        ),
        opt(
            "detail",
            JsonType::String,
            "fault/command: short description.",
        ),
    ];
}

/// `foxglove.Log` level INFO.
pub const LOG_LEVEL_INFO: u8 = 2;
/// `foxglove.Log` level WARNING.
pub const LOG_LEVEL_WARNING: u8 = 3;
/// `foxglove.Log` level ERROR.
pub const LOG_LEVEL_ERROR: u8 = 4;

/// `foxglove.Log` time stamp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct LogTime {
    /// Whole seconds since the Unix epoch.
    pub sec: u32,
    /// Nanoseconds within the second.
    pub nsec: u32,
}

impl LogTime {
    /// From nanoseconds since the Unix epoch (seconds saturate in 2106).
    pub fn from_unix_ns(ns: u64) -> Self {
        Self {
            sec: u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// `/log`: a `foxglove.Log` message, one per event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogMsg {
    /// When it happened (the event's log time).
    pub timestamp: LogTime,
    /// 2 INFO, 3 WARNING, 4 ERROR.
    pub level: u8,
    /// Readable text of the event.
    pub message: String,
    /// Source: `rigd.control`.
    pub name: Cow<'static, str>,
    /// Unused (empty).
    pub file: Cow<'static, str>,
    /// Unused (0).
    pub line: u32,
}

impl LogMsg {
    /// Schema name, as Foxglove knows it.
    pub const SCHEMA_NAME: &'static str = "foxglove.Log";

    /// The log message for an event at `log_time_ns` (Unix ns). `message` is a reusable buffer.
    pub fn from_event(e: &Event, log_time_ns: u64, mut message: String) -> Self {
        message.clear();
        let level = describe(e, &mut message);
        Self {
            timestamp: LogTime::from_unix_ns(log_time_ns),
            level,
            message,
            name: Cow::Borrowed("rigd.control"),
            file: Cow::Borrowed(""),
            line: 0,
        }
    }

    /// The `foxglove.Log` JSON Schema.
    pub fn json_schema() -> serde_json::Value {
        serde_json::json!({
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": Self::SCHEMA_NAME,
            "description": "A log message",
            "type": "object",
            "properties": {
                "timestamp": {
                    "type": "object",
                    "title": "time",
                    "description": "Time of the event",
                    "properties": {
                        "sec": { "type": "integer", "minimum": 0 },
                        "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 }
                    }
                },
                "level": {
                    "title": "foxglove.LogLevel",
                    "description": "Log level",
                    "oneOf": [
                        { "title": "UNKNOWN", "const": 0 },
                        { "title": "DEBUG", "const": 1 },
                        { "title": "INFO", "const": 2 },
                        { "title": "WARNING", "const": 3 },
                        { "title": "ERROR", "const": 4 },
                        { "title": "FATAL", "const": 5 }
                    ]
                },
                "message": { "type": "string", "description": "Log message" },
                "name": { "type": "string", "description": "Process or node name" },
                "file": { "type": "string", "description": "Filename" },
                "line": { "type": "integer", "minimum": 0, "description": "Line number in the file" }
            }
        })
    }
}

/// Writes a readable line for an event and returns its log level.
fn describe(e: &Event, out: &mut String) -> u8 {
    // Writing into a String cannot fail; the results are ignored for that reason.
    match e.kind {
        EventKind::StateChange { from, to, reason } => {
            let _ = write!(out, "state {} -> {} ({})", from.name, to.name, reason.name);
            LOG_LEVEL_INFO
        }
        EventKind::Fault {
            rule_id,
            reaction,
            leg_index,
            value,
            limit,
            detail,
        } => {
            let _ = write!(out, "fault {rule_id} {detail}: value {value} limit {limit}");
            if let Some(i) = leg_index {
                let _ = write!(out, " leg {}", u16::from(i) + 1);
            }
            let _ = write!(out, "; reaction {}", reaction.name);
            LOG_LEVEL_ERROR
        }
        EventKind::Command {
            command,
            accepted,
            detail,
        } => {
            let verdict = if accepted { "accepted" } else { "refused" };
            let _ = write!(out, "command {command} {verdict}");
            if !detail.is_empty() {
                let _ = write!(out, ": {detail}");
            }
            if accepted {
                LOG_LEVEL_INFO
            } else {
                LOG_LEVEL_WARNING
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::types::NamedCode;

    fn fault() -> Event {
        Event {
            cycle: 7,
            tick_time_ns: 14_000_000,
            kind: EventKind::Fault {
                rule_id: "SAF-003",
                reaction: NamedCode::new(2, "park_cat1"),
                leg_index: Some(2),
                value: 0.25,
                limit: 0.05,
                detail: "IMU sample too old",
            },
        }
    }

    #[test]
    fn fault_is_flat_json_with_one_based_leg() {
        let v = serde_json::to_value(EventMsg::from_event(&fault())).unwrap();
        assert_eq!(v["kind"], "fault");
        assert_eq!(v["rule_id"], "SAF-003");
        assert_eq!(v["leg"], 3);
        assert_eq!(v["value"], 0.25);
        assert_eq!(v["cycle"], 7);
        assert!(v.get("from").is_none());
    }

    #[test]
    fn events_round_trip_including_nan_and_no_leg() {
        let mut e = fault();
        if let EventKind::Fault {
            leg_index, value, ..
        } = &mut e.kind
        {
            *leg_index = None;
            *value = f64::NAN;
        }
        let json = serde_json::to_vec(&EventMsg::from_event(&e)).unwrap();
        let back: EventMsg = serde_json::from_slice(&json).unwrap();
        match back.event {
            RecordedEvent::Fault {
                leg, value, limit, ..
            } => {
                assert_eq!(leg, None);
                assert!(value.is_nan());
                assert_eq!(limit, 0.05);
            }
            other => panic!("wrong kind {other:?}"),
        }
    }

    #[test]
    fn log_levels_and_text() {
        let log = LogMsg::from_event(&fault(), 1_700_000_000_123_456_789, String::new());
        assert_eq!(log.level, LOG_LEVEL_ERROR);
        assert_eq!(
            log.timestamp,
            LogTime {
                sec: 1_700_000_000,
                nsec: 123_456_789
            }
        );
        assert!(log.message.contains("SAF-003"), "{}", log.message);
        assert!(log.message.contains("leg 3"), "{}", log.message);
        let refused = Event {
            cycle: 1,
            tick_time_ns: 0,
            kind: EventKind::Command {
                command: "engage",
                accepted: false,
                detail: "not parked",
            },
        };
        let log = LogMsg::from_event(&refused, 0, String::new());
        assert_eq!(log.level, LOG_LEVEL_WARNING);
        assert_eq!(log.message, "command engage refused: not parked");
    }
}
