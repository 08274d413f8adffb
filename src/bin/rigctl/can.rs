//! `rigctl can …`: look at the CAN bus of the lab rig.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Subcommand;
use rigd::config::{Backend, RigConfig};
use rigd::drivers::cia402::monitor::{self, MonitorContext};
use rigd::hw::socketcan::SocketCanTransport;
use rigd::hw::{CanIoError, CanTransport, Clock, SystemClock};

#[derive(Subcommand, Debug)]
pub enum CanCommand {
    /// Print every frame on a SocketCAN interface, decoded (NMT, SYNC, PDOs of the
    /// configured drives, EMCY, heartbeats, SDO), one line per frame.
    ///
    /// The interface must be up at its bit rate already (systemd or
    /// `ip link set can0 up type can bitrate 1000000`).
    Monitor {
        /// SocketCAN interface [default: the rig config's can.interface, else can0].
        #[arg(long)]
        interface: Option<String>,
        /// Rig config whose drives' node ids and scaling decode the PDOs.
        #[arg(long, value_name = "FILE")]
        rig: Option<PathBuf>,
        /// Stop after this many seconds [default: run until interrupted].
        #[arg(long, value_name = "S")]
        seconds: Option<f64>,
        /// One JSON object per line instead of text.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: CanCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        CanCommand::Monitor {
            interface,
            rig,
            seconds,
            json,
        } => monitor_cmd(interface, rig, seconds, json),
    }
}

fn monitor_cmd(
    interface: Option<String>,
    rig: Option<PathBuf>,
    seconds: Option<f64>,
    json: bool,
) -> anyhow::Result<ExitCode> {
    if let Some(s) = seconds
        && !(s.is_finite() && s > 0.0)
    {
        bail!("--seconds {s}: must be a number of seconds greater than 0");
    }
    let cfg = match &rig {
        Some(path) => Some(RigConfig::load(path)?),
        None => None,
    };
    let interface = match (interface, &cfg) {
        (Some(i), _) => i,
        (
            None,
            Some(RigConfig {
                backend: Backend::Hardware { can_interface, .. },
                ..
            }),
        ) => can_interface.clone(),
        (None, _) => "can0".to_string(),
    };
    let ctx = cfg
        .as_ref()
        .map(MonitorContext::from_rig)
        .unwrap_or_default();
    let mut bus = SocketCanTransport::open(&interface)?;
    let clock = SystemClock::new();
    let deadline_ns = seconds.map(|s| (s * 1e9) as u64);
    let mut last_status = bus.bus_status();
    let stdout = io::stdout();
    let mut out = stdout.lock();
    loop {
        let now = clock.now();
        if deadline_ns.is_some_and(|d| now.as_nanos() >= d) {
            return Ok(ExitCode::SUCCESS);
        }
        let line = match bus.try_recv() {
            Ok(frame) => {
                let decoded = monitor::decode(&frame, &ctx);
                let t = now.as_secs_f64();
                if json {
                    monitor::to_json(t, &frame, &decoded).to_string()
                } else {
                    monitor::format_line(t, &frame, &decoded)
                }
            }
            Err(CanIoError::WouldBlock) => {
                let status = bus.bus_status();
                if status == last_status {
                    // Not the control thread: a short sleep keeps the CPU idle.
                    std::thread::sleep(Duration::from_micros(500));
                    continue;
                }
                last_status = status;
                let text = format!(
                    "bus {} (tx errors {}, rx errors {}, bus-off {}, overruns {})",
                    status.state,
                    status.tx_error_count,
                    status.rx_error_count,
                    status.bus_off_count,
                    status.rx_overrun_count
                );
                if json {
                    serde_json::json!({
                        "t_s": now.as_secs_f64(),
                        "kind": "bus_state",
                        "state": status.state.name(),
                        "tx_error_count": status.tx_error_count,
                        "rx_error_count": status.rx_error_count,
                        "text": text,
                    })
                    .to_string()
                } else {
                    format!("{:10.6}  {text}", now.as_secs_f64())
                }
            }
            Err(e) => {
                return Err(e).with_context(|| format!("reading CAN interface {interface}"));
            }
        };
        if let Err(e) = writeln!(out, "{line}") {
            if e.kind() == io::ErrorKind::BrokenPipe {
                return Ok(ExitCode::SUCCESS);
            }
            return Err(e).context("writing to stdout");
        }
    }
}
