//! `rigd`: the rig daemon. Loads the rig config, brings up the rig (the mock rig for a mock
//! config), the sensor readers and the control thread, and serves the operator API on its
//! socket until SIGTERM/SIGINT; with `--run SPEC` it also runs that drive signal itself,
//! prints the sim-vs-measured comparison and the recording, and exits.
//!
//! stderr: `rigd: ready on <socket>` once parked with live sensors. Exit codes: 0 shut down
//! (or the `--run` run completed, or was stopped by a signal); 1 the run was stopped,
//! aborted or refused, or the daemon failed; 2 the config could not be read or is invalid.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use rigd::control::{RunEnd, RunSummary, SeriesComparison};
use rigd::daemon::{DaemonError, DaemonExit, DaemonOptions, SensorRates};

/// The rigd motion-simulator daemon.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// Rig config (TOML).
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
    /// Run this drive-signal spec, print the comparison table and exit (the API is served
    /// meanwhile).
    #[arg(long, value_name = "SPEC")]
    run: Option<PathBuf>,
    /// The operator API socket (default: the config's `[api] socket_path`).
    #[arg(long, value_name = "PATH")]
    socket: Option<PathBuf>,
    /// Folder of the MCAP recordings, one file per run (default: the config's
    /// `[recording] folder`).
    #[arg(long, value_name = "DIR")]
    recording_folder: Option<PathBuf>,
    /// Mock rig only: simulate, on a rig clock at most N× real time (0: as fast as
    /// possible) instead of the system clock, with the rig's sensors in lock-step with the
    /// tick. Same config, spec and seeds: the same recording.
    #[arg(long, value_name = "N")]
    time_scale: Option<f64>,
}

fn main() -> ExitCode {
    let wall_start = rigd::hw::wall::now();
    let args = Args::parse();
    let options = DaemonOptions {
        run_spec: args.run,
        recording_folder: args.recording_folder,
        socket: args.socket,
        time_scale: args.time_scale,
        mock_faults: Vec::new(),
    };
    match rigd::daemon::run(&args.config, options) {
        Ok(DaemonExit::Shutdown) => ExitCode::SUCCESS,
        Ok(DaemonExit::RunEnded {
            summary,
            recording,
            interrupted,
            fault,
            sensor_rates,
            rig_time_s,
        }) => {
            if let Some(f) = &fault {
                eprintln!("rigd: fault {}: {}", f.code, f.reason);
            }
            print_summary(&summary);
            print_rates(&sensor_rates);
            let wall_s = wall_start.elapsed().as_secs_f64();
            println!(
                "rig time {rig_time_s:.2} s in {wall_s:.2} s wall ({:.1}x real time)",
                rig_time_s / wall_s
            );
            println!("recording: {}", recording.display());
            match summary.end {
                RunEnd::Completed => ExitCode::SUCCESS,
                RunEnd::Stopped if interrupted => ExitCode::SUCCESS,
                RunEnd::Stopped => {
                    eprintln!("rigd: the run was stopped");
                    ExitCode::from(1)
                }
                RunEnd::Aborted => {
                    eprintln!("rigd: the run was aborted by a fault or e-stop");
                    ExitCode::from(1)
                }
            }
        }
        Err(e @ (DaemonError::Config(_) | DaemonError::Read { .. })) => {
            eprintln!("rigd: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("rigd: {e}");
            ExitCode::from(1)
        }
    }
}

fn print_summary(s: &RunSummary) {
    println!(
        "run {}: {:.2} s played, ended {}",
        s.kind.name(),
        s.played_s,
        rigd::daemon::run::end_name(s.end)
    );
    println!(
        "{:<28} {:>10} {:>10} {:>10} {:>10} {:>10} {:>11} {:>10} {:>10}",
        "quantity",
        "rms meas",
        "rms pred",
        "std meas",
        "std pred",
        "rmse",
        "correlation",
        "peak meas",
        "peak pred"
    );
    row("boom roll, deg", &s.roll, 180.0 / std::f64::consts::PI);
    row("centre displacement, mm", &s.disp, 1000.0);
}

/// The sensor rates the loop saw while the run played (whole-second windows).
fn print_rates(r: &SensorRates) {
    let range = |(lo, hi): (f64, f64)| {
        if lo.is_nan() {
            "none seen".to_string()
        } else if lo == hi {
            format!("{lo:.1} Hz")
        } else {
            format!("{lo:.1} to {hi:.1} Hz")
        }
    };
    println!(
        "sensor rates while running: imu {}, lvdt {}",
        range(r.imu_hz),
        range(r.lvdt_hz)
    );
}

fn row(name: &str, c: &SeriesComparison, scale: f64) {
    let corr = c
        .correlation
        .map_or_else(|| "-".to_string(), |r| format!("{r:.3}"));
    println!(
        "{:<28} {:>10.3} {:>10.3} {:>10.3} {:>10.3} {:>10.3} {:>11} {:>10.3} {:>10.3}",
        name,
        c.rms_measured * scale,
        c.rms_predicted * scale,
        c.std_measured * scale,
        c.std_predicted * scale,
        c.rmse * scale,
        corr,
        c.peak_measured * scale,
        c.peak_predicted * scale
    );
}
