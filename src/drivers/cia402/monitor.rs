//! Decoding of bus traffic for `rigctl can monitor`: NMT, SYNC, EMCY, heartbeat, SDO and the
//! PDOs of the configured drives (with this master's mapping and each leg's scaling), one
//! line of text or one JSON object per frame. Not real-time: formatting allocates.

use std::fmt;

use serde_json::{Value, json};

use crate::config::{LEGS, RigConfig};
use crate::hw::CanFrame;

use super::cob::{CobKind, NodeId};
use super::emcy::Emergency;
use super::nmt::{NmtCommand, NmtState, NmtTarget, decode_heartbeat, decode_nmt};
use super::pdo::{Rpdo1, Tpdo1, Tpdo2};
use super::power::{Command, Controlword, PowerState, Statusword};
use super::scaling::LegScaling;
use super::sdo::{SdoRequest, SdoResponse};

/// Which nodes are legs, and their scaling.
#[derive(Debug, Clone, Default)]
pub struct MonitorContext {
    legs: Vec<(NodeId, LegScaling)>,
}

impl MonitorContext {
    /// The six drives of a rig config.
    pub fn from_rig(cfg: &RigConfig) -> Self {
        let legs = cfg
            .legs
            .iter()
            .filter_map(|l| {
                NodeId::new(l.node_id).map(|n| (n, LegScaling::new(l, cfg.limits.leg_min_length_m)))
            })
            .take(LEGS)
            .collect();
        Self { legs }
    }

    fn leg(&self, node: NodeId) -> Option<(usize, &LegScaling)> {
        self.legs
            .iter()
            .enumerate()
            .find(|(_, (n, _))| *n == node)
            .map(|(i, (_, s))| (i, s))
    }
}

/// A decoded frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Decoded {
    /// NMT command.
    Nmt {
        /// The command, if the byte is one.
        command: Option<NmtCommand>,
        /// Target node, 0 = all.
        node: u8,
    },
    /// SYNC.
    Sync {
        /// Counter byte, if any.
        counter: Option<u8>,
    },
    /// Emergency.
    Emcy {
        /// Sender.
        node: NodeId,
        /// Decoded, if long enough.
        emergency: Option<Emergency>,
    },
    /// TPDO1 of a leg: statusword + position actual.
    Feedback {
        /// Sender.
        node: NodeId,
        /// Leg index (0-based).
        leg: usize,
        /// Statusword.
        statusword: Statusword,
        /// Decoded state (`None`: matches no state).
        state: Option<PowerState>,
        /// Position actual, counts.
        position_counts: i32,
        /// As a leg length, m.
        position_m: f64,
    },
    /// RPDO1 of a leg: controlword + target.
    Setpoint {
        /// Receiver.
        node: NodeId,
        /// Leg index.
        leg: usize,
        /// Controlword.
        controlword: Controlword,
        /// Target, counts.
        target_counts: i32,
        /// As a leg length, m.
        target_m: f64,
    },
    /// TPDO2 of a leg: following error + velocity actual.
    Tracking {
        /// Sender.
        node: NodeId,
        /// Leg index.
        leg: usize,
        /// Following error, m.
        following_error_m: f64,
        /// Velocity, m/s.
        velocity_m_per_s: f64,
    },
    /// Any other PDO.
    Pdo {
        /// True for a TPDO (node → master).
        transmit: bool,
        /// PDO number 1..=4.
        number: u8,
        /// Node.
        node: NodeId,
    },
    /// SDO request to a node.
    SdoRequest {
        /// Server node.
        node: NodeId,
        /// Decoded request.
        request: Option<SdoRequest>,
    },
    /// SDO response from a node.
    SdoResponse {
        /// Server node.
        node: NodeId,
        /// Decoded response.
        response: Option<SdoResponse>,
    },
    /// Heartbeat or boot-up.
    Heartbeat {
        /// Sender.
        node: NodeId,
        /// State, if the byte is one.
        state: Option<NmtState>,
    },
    /// TIME, LSS or outside the pre-defined connection set.
    Other {
        /// What it is.
        what: &'static str,
    },
}

/// Decodes one frame.
pub fn decode(frame: &CanFrame, ctx: &MonitorContext) -> Decoded {
    let d = frame.data();
    match CobKind::of(frame.id()) {
        CobKind::Nmt => match decode_nmt(d) {
            Some((command, target)) => Decoded::Nmt {
                command: Some(command),
                node: match target {
                    NmtTarget::All => 0,
                    NmtTarget::Node(n) => n.get(),
                },
            },
            None => Decoded::Nmt {
                command: None,
                node: d.get(1).copied().unwrap_or(0),
            },
        },
        CobKind::Sync => Decoded::Sync {
            counter: d.first().copied(),
        },
        CobKind::Emcy(node) => Decoded::Emcy {
            node,
            emergency: Emergency::decode(d).ok(),
        },
        CobKind::Tpdo(n, node) => {
            let leg = ctx.leg(node);
            match (n, leg, Tpdo1::decode(d), Tpdo2::decode(d)) {
                (1, Some((leg, s)), Some(t), _) => Decoded::Feedback {
                    node,
                    leg,
                    statusword: t.statusword,
                    state: t.statusword.state().ok(),
                    position_counts: t.position_actual,
                    position_m: s.length_m_from_counts(t.position_actual),
                },
                (2, Some((leg, s)), _, Some(t)) => Decoded::Tracking {
                    node,
                    leg,
                    following_error_m: s
                        .distance_m_from_counts(f64::from(t.following_error_actual)),
                    velocity_m_per_s: s.velocity_m_per_s_from_counts(f64::from(t.velocity_actual)),
                },
                _ => Decoded::Pdo {
                    transmit: true,
                    number: n,
                    node,
                },
            }
        }
        CobKind::Rpdo(n, node) => match (n, ctx.leg(node), Rpdo1::decode(d)) {
            (1, Some((leg, s)), Some(r)) => Decoded::Setpoint {
                node,
                leg,
                controlword: r.controlword,
                target_counts: r.target_position,
                target_m: s.length_m_from_counts(r.target_position),
            },
            _ => Decoded::Pdo {
                transmit: false,
                number: n,
                node,
            },
        },
        CobKind::SdoRequest(node) => Decoded::SdoRequest {
            node,
            request: SdoRequest::decode(d).ok(),
        },
        CobKind::SdoResponse(node) => Decoded::SdoResponse {
            node,
            response: SdoResponse::decode(d).ok(),
        },
        CobKind::Heartbeat(node) => Decoded::Heartbeat {
            node,
            state: decode_heartbeat(d),
        },
        CobKind::Time => Decoded::Other { what: "TIME" },
        CobKind::LssMaster | CobKind::LssSlave => Decoded::Other { what: "LSS" },
        CobKind::Other => Decoded::Other { what: "unknown" },
    }
}

fn command_name(cw: Controlword) -> &'static str {
    match cw.command(Controlword(0)) {
        Some(Command::Shutdown) => "shutdown",
        Some(Command::SwitchOn) => "switch on",
        Some(Command::EnableOperation) => "enable operation",
        Some(Command::DisableVoltage) => "disable voltage",
        Some(Command::QuickStop) => "quick stop",
        Some(Command::FaultReset) => "fault reset",
        None => "no command",
    }
}

impl fmt::Display for Decoded {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Nmt {
                command: Some(c),
                node,
            } => write!(f, "NMT {} node {node}", c.name()),
            Self::Nmt { command: None, .. } => f.write_str("NMT (unknown command)"),
            Self::Sync { counter: None } => f.write_str("SYNC"),
            Self::Sync { counter: Some(c) } => write!(f, "SYNC counter {c}"),
            Self::Emcy {
                node,
                emergency: Some(e),
            } => write!(f, "{e} node {node}"),
            Self::Emcy { node, .. } => write!(f, "EMCY (too short) node {node}"),
            Self::Feedback {
                node,
                leg,
                statusword,
                state,
                position_counts,
                position_m,
            } => write!(
                f,
                "TPDO1 node {node} (leg {}): statusword {statusword} {}, position {position_counts} counts = {position_m:.6} m",
                leg + 1,
                state.map_or("(no state)", PowerState::name)
            ),
            Self::Setpoint {
                node,
                leg,
                controlword,
                target_counts,
                target_m,
            } => write!(
                f,
                "RPDO1 node {node} (leg {}): controlword {controlword} {}, target {target_counts} counts = {target_m:.6} m",
                leg + 1,
                command_name(*controlword)
            ),
            Self::Tracking {
                node,
                leg,
                following_error_m,
                velocity_m_per_s,
            } => write!(
                f,
                "TPDO2 node {node} (leg {}): following error {following_error_m:.6} m, velocity {velocity_m_per_s:.6} m/s",
                leg + 1
            ),
            Self::Pdo {
                transmit,
                number,
                node,
            } => write!(
                f,
                "{}PDO{number} node {node}",
                if *transmit { "T" } else { "R" }
            ),
            Self::SdoRequest { node, request } => match request {
                Some(SdoRequest::Download { addr, value, .. }) => {
                    write!(f, "SDO write {addr} = {value} (0x{value:X}) node {node}")
                }
                Some(SdoRequest::Upload { addr }) => write!(f, "SDO read {addr} node {node}"),
                None => write!(f, "SDO request (malformed) node {node}"),
            },
            Self::SdoResponse { node, response } => match response {
                Some(SdoResponse::Downloaded { addr }) => {
                    write!(f, "SDO write {addr} confirmed node {node}")
                }
                Some(SdoResponse::Uploaded { addr, value, .. }) => {
                    write!(f, "SDO read {addr} = {value} (0x{value:X}) node {node}")
                }
                Some(SdoResponse::Aborted { addr, code }) => {
                    write!(f, "SDO abort {code} for {addr} node {node}")
                }
                None => write!(f, "SDO response (unsupported) node {node}"),
            },
            Self::Heartbeat { node, state } => match state {
                Some(NmtState::BootUp) => write!(f, "boot-up node {node}"),
                Some(s) => write!(f, "heartbeat {} node {node}", s.name()),
                None => write!(f, "heartbeat (unknown state) node {node}"),
            },
            Self::Other { what } => f.write_str(what),
        }
    }
}

/// One text line: seconds since the monitor started, the raw frame, the decoding.
pub fn format_line(t_s: f64, frame: &CanFrame, decoded: &Decoded) -> String {
    format!("{t_s:10.6}  {:<30} {decoded}", frame.to_string())
}

/// One JSON object per frame: raw fields plus the decoded ones.
pub fn to_json(t_s: f64, frame: &CanFrame, decoded: &Decoded) -> Value {
    let data: Vec<String> = frame.data().iter().map(|b| format!("{b:02X}")).collect();
    let mut v = json!({
        "t_s": t_s,
        "id": format!("0x{:03X}", frame.id()),
        "data": data.join(" "),
        "text": decoded.to_string(),
    });
    let fields = match decoded {
        Decoded::Nmt { command, node } => json!({
            "kind": "nmt", "command": command.map(NmtCommand::name), "node": node }),
        Decoded::Sync { counter } => json!({ "kind": "sync", "counter": counter }),
        Decoded::Emcy { node, emergency } => json!({
            "kind": "emcy", "node": node.get(),
            "code": emergency.map(|e| e.code),
            "register": emergency.map(|e| e.register.0),
            "meaning": emergency.map(|e| e.meaning()),
        }),
        Decoded::Feedback {
            node,
            leg,
            statusword,
            state,
            position_counts,
            position_m,
        } => json!({
            "kind": "tpdo1", "node": node.get(), "leg": leg + 1,
            "statusword": statusword.0, "state": state.map(PowerState::name),
            "following_error": statusword.following_error(),
            "position_counts": position_counts, "position_m": position_m,
        }),
        Decoded::Setpoint {
            node,
            leg,
            controlword,
            target_counts,
            target_m,
        } => json!({
            "kind": "rpdo1", "node": node.get(), "leg": leg + 1,
            "controlword": controlword.0, "command": command_name(*controlword),
            "target_counts": target_counts, "target_m": target_m,
        }),
        Decoded::Tracking {
            node,
            leg,
            following_error_m,
            velocity_m_per_s,
        } => json!({
            "kind": "tpdo2", "node": node.get(), "leg": leg + 1,
            "following_error_m": following_error_m, "velocity_m_per_s": velocity_m_per_s,
        }),
        Decoded::Pdo {
            transmit,
            number,
            node,
        } => json!({
            "kind": if *transmit { "tpdo" } else { "rpdo" }, "number": number, "node": node.get() }),
        Decoded::SdoRequest { node, .. } => json!({ "kind": "sdo_request", "node": node.get() }),
        Decoded::SdoResponse { node, response } => json!({
            "kind": "sdo_response", "node": node.get(),
            "abort_code": match response { Some(SdoResponse::Aborted { code, .. }) => Some(code.code()), _ => None },
        }),
        Decoded::Heartbeat { node, state } => json!({
            "kind": "heartbeat", "node": node.get(), "state": state.map(NmtState::name) }),
        Decoded::Other { what } => json!({ "kind": what.to_lowercase() }),
    };
    if let (Value::Object(out), Value::Object(extra)) = (&mut v, fields) {
        out.extend(extra);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAB: &str = include_str!("../../../rig-configs/lab-hexapod.toml");

    fn ctx() -> MonitorContext {
        MonitorContext::from_rig(&RigConfig::from_toml_str("lab", LAB).unwrap())
    }

    fn f(id: u16, data: &[u8]) -> CanFrame {
        CanFrame::new(id, data).unwrap()
    }

    #[test]
    fn every_kind_of_frame_gets_a_line() {
        let c = ctx();
        let line = |id, data: &[u8]| decode(&f(id, data), &c).to_string();
        assert_eq!(line(0x000, &[0x01, 0x03]), "NMT start node 3");
        assert_eq!(line(0x000, &[0x82, 0x00]), "NMT reset communication node 0");
        assert_eq!(line(0x080, &[]), "SYNC");
        assert_eq!(
            line(0x082, &[0x11, 0x86, 0x21, 0, 0, 0, 0, 0]),
            "EMCY 0x8611 following error (register 0x21) node 2"
        );
        // 1.70 m = 7 864 320 counts = 0x00780000 on the lab scaling.
        assert_eq!(
            line(0x181, &[0x37, 0x12, 0x00, 0x00, 0x78, 0x00]),
            "TPDO1 node 1 (leg 1): statusword 0x1237 Operation enabled, position 7864320 counts = 1.700000 m"
        );
        assert_eq!(
            line(0x206, &[0x0F, 0x00, 0x00, 0x00, 0x78, 0x00]),
            "RPDO1 node 6 (leg 6): controlword 0x000F enable operation, target 7864320 counts = 1.700000 m"
        );
        assert_eq!(
            line(0x601, &[0x2F, 0x60, 0x60, 0x00, 0x08, 0, 0, 0]),
            "SDO write 0x6060:00 = 8 (0x8) node 1"
        );
        assert_eq!(
            line(0x583, &[0x80, 0xC2, 0x60, 0x01, 0x00, 0x00, 0x02, 0x06]),
            "SDO abort 0x06020000 (object does not exist) for 0x60C2:01 node 3"
        );
        assert_eq!(line(0x705, &[0x00]), "boot-up node 5");
        assert_eq!(line(0x705, &[0x05]), "heartbeat operational node 5");
        assert_eq!(line(0x77F, &[0x7F]), "heartbeat pre-operational node 127");
        // Node 9 is not a leg: its PDOs are named, not decoded.
        assert_eq!(line(0x189, &[1, 2, 3, 4, 5, 6]), "TPDO1 node 9");
        assert_eq!(line(0x7D0, &[]), "unknown");
        assert!(line(0x181, &[0x03, 0x00, 0, 0, 0, 0]).contains("(no state)"));
    }

    #[test]
    fn json_lines_carry_the_decoded_fields() {
        let fr = f(0x181, &[0x37, 0x32, 0x00, 0x00, 0x78, 0x00]);
        let v = to_json(0.5, &fr, &decode(&fr, &ctx()));
        assert_eq!(v["kind"], "tpdo1");
        assert_eq!(v["leg"], 1);
        assert_eq!(v["state"], "Operation enabled");
        assert_eq!(v["following_error"], true);
        assert_eq!(v["position_counts"], 7_864_320);
        assert_eq!(v["id"], "0x181");
        assert_eq!(v["data"], "37 32 00 00 78 00");
        let fr = f(0x083, &[0x50, 0x82, 0x11, 0, 0, 0, 0, 0]);
        let v = to_json(0.0, &fr, &decode(&fr, &ctx()));
        assert_eq!(
            (v["kind"].as_str(), v["code"].as_u64()),
            (Some("emcy"), Some(0x8250))
        );
        let line = format_line(1.25, &fr, &decode(&fr, &ctx()));
        assert!(
            line.starts_with("  1.250000  083 [8] 50 82 11 00 00 00 00 00"),
            "{line}"
        );
    }
}
