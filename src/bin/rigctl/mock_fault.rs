//! `rigctl mock-fault KIND [--leg N] [--code X] …`: switches a simulated fault in a rigd
//! running the mock rig (`inject_fault`; needs control, takes it if nobody holds it). KIND
//! is a fault of `src/mock/FAULTS.md` as the protocol names it (`imu_unplug`,
//! `drive_fault`, … ; `-` works for `_`). A daemon on the lab hardware refuses it.
//!
//! Exit codes as the other operator commands: 0 injected; 1 the daemon refused; 2 bad usage
//! or cannot connect.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use rigd::api::{Client, ClientError, FaultRequest};
use rigd::config::ApiConfig;
use serde_json::{Map, Value};

/// Kinds whose fault is a switch (`--off` turns it off).
const SWITCHES: [&str; 4] = [
    "imu_invalid_attitude",
    "imu_stuck",
    "daq_timeout",
    "lvdt_stuck",
];

/// Arguments of `rigctl mock-fault`.
#[derive(Args, Debug)]
pub struct MockFaultArgs {
    /// The fault: drive_fault, drive_persistent_fault, drive_clear_fault, drive_silent,
    /// drive_resume, drive_drop_rpdos, drive_encoder_jump, drive_power_cycle, can_bus_off,
    /// can_bus_recover, imu_unplug, imu_replug, imu_garbage, imu_crc_errors,
    /// imu_invalid_attitude, imu_stuck, daq_timeout, daq_exception, lvdt_stuck.
    kind: String,
    /// Leg 1..6 (drive faults; for can_bus_off/recover a drive's controller instead of the
    /// daemon's).
    #[arg(long, value_name = "N")]
    leg: Option<u8>,
    /// Emergency code (drive faults, e.g. 0x3220) or Modbus exception code (daq_exception;
    /// without it the DAQ answers with data again).
    #[arg(long, value_name = "CODE", value_parser = parse_code)]
    code: Option<u32>,
    /// RPDOs to drop (drive_drop_rpdos).
    #[arg(long, value_name = "N")]
    count: Option<u32>,
    /// Encoder jump, counts (drive_encoder_jump).
    #[arg(long, value_name = "COUNTS", allow_negative_numbers = true)]
    counts: Option<i32>,
    /// Chance per frame, 0..1 (imu_garbage, imu_crc_errors; 0 switches it off).
    #[arg(long, value_name = "P")]
    probability: Option<f64>,
    /// Longest garbage burst, bytes (imu_garbage).
    #[arg(long, value_name = "BYTES")]
    max_len: Option<usize>,
    /// Switch the fault off (imu_invalid_attitude, imu_stuck, daq_timeout, lvdt_stuck).
    #[arg(long)]
    off: bool,
    /// The daemon's socket (the rig config's `[api] socket_path`).
    #[arg(long, value_name = "PATH", default_value = ApiConfig::DEFAULT_SOCKET_PATH)]
    socket: PathBuf,
    /// Print the daemon's answer as JSON.
    #[arg(long)]
    json: bool,
}

/// Decimal or `0x` hexadecimal.
fn parse_code(s: &str) -> Result<u32, String> {
    let parsed = match s.strip_prefix("0x").or_else(|| s.strip_prefix("0X")) {
        Some(hex) => u32::from_str_radix(hex, 16),
        None => s.parse(),
    };
    parsed.map_err(|e| format!("`{s}` is not a code (decimal or 0x hex): {e}"))
}

/// The fault the arguments describe, checked as the daemon would.
fn fault(a: &MockFaultArgs) -> Result<FaultRequest, String> {
    let kind = a.kind.replace('-', "_");
    let mut map = Map::new();
    map.insert("kind".into(), Value::from(kind.clone()));
    if let Some(v) = a.leg {
        map.insert("leg".into(), Value::from(v));
    }
    if let Some(v) = a.code {
        map.insert("code".into(), Value::from(v));
    }
    if let Some(v) = a.count {
        map.insert("count".into(), Value::from(v));
    }
    if let Some(v) = a.counts {
        map.insert("counts".into(), Value::from(v));
    }
    if let Some(v) = a.probability {
        map.insert("probability".into(), Value::from(v));
    }
    if let Some(v) = a.max_len {
        map.insert("max_len".into(), Value::from(v));
    }
    if SWITCHES.contains(&kind.as_str()) {
        map.insert("on".into(), Value::from(!a.off));
    } else if a.off {
        return Err(format!("--off is for {} only", SWITCHES.join(", ")));
    }
    let f: FaultRequest =
        serde_json::from_value(Value::Object(map)).map_err(|e| format!("{kind}: {e}"))?;
    f.check().map_err(|e| format!("{kind}: {e}"))?;
    Ok(f)
}

pub fn run(args: MockFaultArgs) -> anyhow::Result<ExitCode> {
    let f = match fault(&args) {
        Ok(f) => f,
        Err(m) => {
            eprintln!("rigctl: {m}");
            return Ok(ExitCode::from(2));
        }
    };
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let result = runtime.block_on(async {
        let mut client =
            Client::connect(&args.socket, concat!("rigctl ", env!("CARGO_PKG_VERSION"))).await?;
        client.inject_fault(f).await
    });
    Ok(match result {
        Ok(ack) => {
            if args.json {
                println!("{}", serde_json::to_string_pretty(&ack)?);
            } else {
                println!("{}", ack.message);
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            if let (true, Some(api)) = (args.json, e.api_error()) {
                println!("{}", serde_json::json!({ "error": api }));
            }
            eprintln!("rigctl: {e}");
            match e {
                ClientError::Connect { .. } => ExitCode::from(2),
                _ => ExitCode::from(1),
            }
        }
    })
}
