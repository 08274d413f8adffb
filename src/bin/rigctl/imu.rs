//! `rigctl imu …`: offline tools for sbgECom IMU captures.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context as _;
use clap::Subcommand;
use rigd::drivers::link::{Connector as _, SerialConnector};
use rigd::drivers::sbg::export::{self, CaptureSummary};
use rigd::drivers::sbg::{Decoder, EkfEuler, Log, LogKind, TimeUnwrapper, read_capture};
use tokio::io::AsyncReadExt as _;

#[derive(Subcommand, Debug)]
pub enum ImuCommand {
    /// Decode a raw sbgECom capture file into CSV (one row per accepted log of one kind).
    ///
    /// Without --out the CSV goes to stdout, unless --summary or --json is given, which then
    /// print only the counters and per-log counts. Exits 1 if the file holds no valid frame.
    Decode {
        /// Capture file: raw bytes as read from the IMU's serial port.
        file: PathBuf,
        /// Log to tabulate: ekf-euler, ekf-quat, ekf-nav, imu-data, imu-short, ship-motion,
        /// ship-motion-hp, status, utc-time.
        #[arg(long, default_value = "ekf-euler", value_parser = parse_kind)]
        log: LogKind,
        /// Write the CSV here.
        #[arg(long, value_name = "OUT.csv")]
        out: Option<PathBuf>,
        /// Print the link counters and per-log counts.
        #[arg(long)]
        summary: bool,
        /// Print the summary as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Listen to a live IMU on a serial port (or pseudo-terminal): decode sbgECom and print
    /// the attitude (SBG frame, degrees), its validity and, at the end, the link counters.
    ///
    /// Text output shows at most 10 attitude lines per second of device time; --json prints
    /// one object per EKF_EULER log (`time_us`, `roll_deg`, `pitch_deg`, `yaw_deg`,
    /// `attitude_valid` — the rig rule: solution mode ≥ 1 and ATTITUDE_VALID) and a last
    /// object with the counters. Exits 1 if no EKF_EULER log arrived.
    Listen {
        /// Serial device, e.g. /dev/ttyUSB0.
        #[arg(long, value_name = "PATH")]
        port: String,
        /// Bit rate.
        #[arg(long, default_value_t = 115_200)]
        baud: u32,
        /// How long to listen, s.
        #[arg(long, default_value_t = 10.0, value_parser = parse_seconds)]
        seconds: f64,
        /// One JSON object per line.
        #[arg(long)]
        json: bool,
    },
}

fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 86_400.0 => Ok(v),
        _ => Err(format!(
            "`{s}` is not a duration in seconds (0 < s <= 86400)"
        )),
    }
}

fn parse_kind(s: &str) -> Result<LogKind, String> {
    LogKind::from_cli_name(s).ok_or_else(|| {
        let names: Vec<_> = LogKind::ALL.iter().map(|k| k.cli_name()).collect();
        format!("unknown log `{s}`; expected one of: {}", names.join(", "))
    })
}

pub fn run(cmd: ImuCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        ImuCommand::Listen {
            port,
            baud,
            seconds,
            json,
        } => {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .context("cannot start the async runtime")?;
            rt.block_on(listen(&port, baud, Duration::from_secs_f64(seconds), json))
        }
        ImuCommand::Decode {
            file,
            log,
            out,
            summary,
            json,
        } => {
            let capture = read_capture(&file)?;
            let csv = export::csv(&capture, log);
            let rows = capture.log_counts.get(log).accepted;
            match &out {
                Some(path) => {
                    std::fs::write(path, &csv)
                        .with_context(|| format!("cannot write {}", path.display()))?;
                    if !(summary || json) {
                        println!("{}: {rows} {} rows", path.display(), log.sbg_name());
                    }
                }
                None if !(summary || json) => print!("{csv}"),
                None => {}
            }
            let name = file.display().to_string();
            let report = CaptureSummary::new(&name, &capture);
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else if summary {
                print!("{}", report.to_text());
            }
            if capture.counters.frames_accepted == 0 {
                eprintln!("{name}: no valid sbgECom frame found");
                return Ok(ExitCode::from(1));
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// One EKF_EULER log as printed by `imu listen --json`.
#[derive(serde::Serialize)]
struct EulerLine {
    time_us: u64,
    roll_deg: f64,
    pitch_deg: f64,
    yaw_deg: f64,
    attitude_valid: bool,
}

impl EulerLine {
    fn new(time_us: u64, e: &EkfEuler) -> Self {
        Self {
            time_us,
            roll_deg: e.roll_rad.to_degrees(),
            pitch_deg: e.pitch_rad.to_degrees(),
            yaw_deg: e.yaw_rad.to_degrees(),
            attitude_valid: e.solution_status.roll_usable(),
        }
    }
}

async fn listen(port: &str, baud: u32, duration: Duration, json: bool) -> anyhow::Result<ExitCode> {
    let connector = SerialConnector::new(port, baud);
    let mut stream = connector
        .open()
        .with_context(|| format!("cannot open {}", connector.describe()))?;
    let mut decoder = Decoder::new();
    let mut unwrapper = TimeUnwrapper::new();
    let deadline = tokio::time::Instant::from_std(rigd::hw::wall::now() + duration);
    let mut eulers = 0u64;
    let mut last_printed_us: Option<u64> = None;
    let mut lost: Option<std::io::Error> = None;
    loop {
        let read =
            tokio::time::timeout_at(deadline, stream.read(decoder.spare_capacity_mut())).await;
        match read {
            Err(_elapsed) => break,
            Ok(Ok(0)) => {
                lost = Some(std::io::ErrorKind::UnexpectedEof.into());
                break;
            }
            Ok(Err(e)) => {
                lost = Some(e);
                break;
            }
            Ok(Ok(n)) => decoder.commit(n),
        }
        while let Some(next) = decoder.next_log() {
            let Ok(log) = next else { continue };
            if matches!(log, Log::ShipMotionHp(_)) {
                continue;
            }
            let time_us = unwrapper.unwrap_us(log.time_stamp_us());
            let Log::EkfEuler(e) = log else { continue };
            eulers += 1;
            let line = EulerLine::new(time_us, &e);
            if json {
                println!("{}", serde_json::to_string(&line)?);
            } else if last_printed_us.is_none_or(|t| time_us >= t + 100_000) {
                last_printed_us = Some(time_us);
                println!(
                    "t {:>14.6} s  roll {:>9.4}°  pitch {:>9.4}°  yaw {:>9.3}°  {}",
                    time_us as f64 * 1e-6,
                    line.roll_deg,
                    line.pitch_deg,
                    line.yaw_deg,
                    if line.attitude_valid {
                        "valid"
                    } else {
                        "NOT VALID"
                    }
                );
            }
        }
    }
    let c = decoder.counters();
    if json {
        println!(
            "{}",
            serde_json::json!({ "ekf_euler_logs": eulers, "counters": c })
        );
    } else {
        println!(
            "{eulers} EKF_EULER logs; {} bytes, {} frames accepted, {} CRC errors, {} bad ETX, \
             {} bad lengths, {} bytes discarded in {} resyncs",
            c.bytes_received,
            c.frames_accepted,
            c.crc_errors,
            c.bad_end_bytes,
            c.bad_lengths,
            c.bytes_discarded,
            c.resyncs
        );
    }
    if let Some(e) = lost {
        eprintln!("{port}: link lost: {e}");
        return Ok(ExitCode::from(2));
    }
    if eulers == 0 {
        eprintln!("{port}: no EKF_EULER log received");
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
