//! `rigctl daq …`: bring-up tools for the LVDT DAQ (Modbus RTU).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context as _;
use clap::Subcommand;
use rigd::config::{RegisterKind, RegisterType, RigConfig, WordOrder};
use rigd::drivers::link::{Connector as _, SerialConnector};
use rigd::drivers::modbus::{DaqClient, DaqError, LinkFailure, Lvdt, PollSettings};

#[derive(Subcommand, Debug)]
pub enum DaqCommand {
    /// Poll the DAQ and print each reading: the raw register value, and with --rig the
    /// volts and millimetres through the rig config's LVDT calibration (an f32 register
    /// holds volts, so volts are shown for it even without --rig). A Modbus exception and
    /// a link failure (timeout, I/O) are reported apart. Exits 1 if any poll failed.
    Read {
        /// Serial device, e.g. /dev/ttyUSB1.
        #[arg(long, value_name = "PATH")]
        port: String,
        /// Bit rate.
        #[arg(long, default_value_t = 115_200)]
        baud: u32,
        /// Slave address, 1..247.
        #[arg(long, value_parser = clap::value_parser!(u8).range(1..=247))]
        slave: u8,
        /// First register, wire address (0-based).
        #[arg(long)]
        register: u16,
        /// Register type: u16, i16 or f32.
        #[arg(long = "type", default_value = "u16", value_parser = parse_type)]
        register_type: RegisterType,
        /// Word order of f32 values: abcd or cdab.
        #[arg(long, default_value = "abcd", value_parser = parse_order)]
        word_order: WordOrder,
        /// Read input registers (function 0x04) instead of holding registers (0x03).
        #[arg(long)]
        input: bool,
        /// Number of polls.
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
        count: u32,
        /// Time between polls, ms.
        #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(0..=3_600_000))]
        interval_ms: u64,
        /// Reply timeout, ms.
        #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..=10_000))]
        timeout_ms: u64,
        /// One JSON object per poll.
        #[arg(long)]
        json: bool,
        /// Rig config whose [sensors.lvdt] calibration converts to volts and millimetres.
        #[arg(long, value_name = "FILE")]
        rig: Option<PathBuf>,
    },
}

fn parse_type(s: &str) -> Result<RegisterType, String> {
    RegisterType::from_name(s)
        .ok_or_else(|| format!("unknown register type `{s}`; expected u16, i16 or f32"))
}

fn parse_order(s: &str) -> Result<WordOrder, String> {
    WordOrder::from_name(s)
        .ok_or_else(|| format!("unknown word order `{s}`; expected abcd or cdab"))
}

pub fn run(cmd: DaqCommand) -> anyhow::Result<ExitCode> {
    let DaqCommand::Read {
        port,
        baud,
        slave,
        register,
        register_type,
        word_order,
        input,
        count,
        interval_ms,
        timeout_ms,
        json,
        rig,
    } = cmd;
    let lvdt = match &rig {
        Some(path) => Some(Lvdt::from_rig(&RigConfig::load(path)?.lvdt)),
        None => None,
    };
    let settings = PollSettings {
        slave_id: slave,
        register,
        register_kind: if input {
            RegisterKind::Input
        } else {
            RegisterKind::Holding
        },
        register_type,
        word_order,
        timeout: Duration::from_millis(timeout_ms),
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    rt.block_on(async {
        let connector = SerialConnector::new(&port, baud);
        let stream = connector
            .open()
            .with_context(|| format!("cannot open {}", connector.describe()))?;
        let mut client = DaqClient::attach(stream, settings);
        let mut failed = 0u32;
        for poll in 1..=count {
            if poll > 1 {
                tokio::time::sleep(Duration::from_millis(interval_ms)).await;
            }
            match client.read().await {
                Ok(reading) => print_reading(poll, reading.raw, lvdt.as_ref(), json)?,
                Err(e) => {
                    failed += 1;
                    print_error(poll, &e, json)?;
                }
            }
        }
        Ok(if failed > 0 {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        })
    })
}

fn print_reading(
    poll: u32,
    raw: rigd::drivers::modbus::RawValue,
    lvdt: Option<&Lvdt>,
    json: bool,
) -> anyhow::Result<()> {
    let volts = match (lvdt, raw) {
        (Some(l), _) => Some(l.volts(raw)).filter(|v| v.is_finite()),
        (None, rigd::drivers::modbus::RawValue::Volts(v)) => Some(f64::from(v)),
        (None, _) => None,
    };
    let mm = lvdt.zip(volts).map(|(l, v)| l.position_mm(v));
    let valid = lvdt.zip(mm).map(|(l, mm)| l.in_range(mm));
    if json {
        let line = serde_json::json!({
            "poll": poll,
            "raw": raw.as_f64(),
            "volts": volts,
            "mm": mm,
            "in_range": valid,
        });
        println!("{line}");
    } else {
        let mut text = format!("poll {poll}: raw {}", raw.as_f64());
        if let Some(v) = volts {
            text.push_str(&format!("  {v:.6} V"));
        }
        if let Some(mm) = mm {
            text.push_str(&format!("  {mm:.3} mm"));
        }
        if valid == Some(false) {
            text.push_str("  (outside the LVDT range)");
        }
        println!("{text}");
    }
    Ok(())
}

fn print_error(poll: u32, e: &DaqError, json: bool) -> anyhow::Result<()> {
    if json {
        let line = match e {
            DaqError::Exception(x) => serde_json::json!({
                "poll": poll,
                "error": "exception",
                "code": x.code.0,
                "message": e.to_string(),
            }),
            DaqError::Link(f) => serde_json::json!({
                "poll": poll,
                "error": "link",
                "kind": match f {
                    LinkFailure::Timeout { .. } => "timeout",
                    LinkFailure::Io { .. } => "io",
                    LinkFailure::Protocol { .. } => "protocol",
                },
                "message": e.to_string(),
            }),
        };
        println!("{line}");
    } else {
        let what = if e.is_link_failure() {
            "link failure"
        } else {
            "device refused"
        };
        println!("poll {poll}: {what}: {e}");
    }
    Ok(())
}
