//! `rigctl imu …`: offline tools for sbgECom IMU captures.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Subcommand;
use rigd::drivers::sbg::export::{self, CaptureSummary};
use rigd::drivers::sbg::{LogKind, read_capture};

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
}

fn parse_kind(s: &str) -> Result<LogKind, String> {
    LogKind::from_cli_name(s).ok_or_else(|| {
        let names: Vec<_> = LogKind::ALL.iter().map(|k| k.cli_name()).collect();
        format!("unknown log `{s}`; expected one of: {}", names.join(", "))
    })
}

pub fn run(cmd: ImuCommand) -> anyhow::Result<ExitCode> {
    match cmd {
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
