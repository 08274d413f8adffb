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
use rigd::daemon::gate::SensorGateStats;
use rigd::daemon::{DaemonError, DaemonExit, DaemonOptions};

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
    /// Mock rig only: run the rig's clock at most N× real time (0: as fast as possible)
    /// instead of the system clock. Ticks are never late on it, and it waits at each tick
    /// for the sensor samples to catch up (a sensor that stops still trips its stale rule
    /// after one wait of about a second).
    #[arg(long, value_name = "N")]
    time_scale: Option<f64>,
}

fn main() -> ExitCode {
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
            sensor_gate,
        }) => {
            if let Some(f) = &fault {
                eprintln!("rigd: fault {}: {}", f.code, f.reason);
            }
            print_summary(&summary);
            if let Some(g) = &sensor_gate {
                print_gate(g);
            }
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

/// The paced clock's waits for the sensors (time-scaled runs).
fn print_gate(g: &SensorGateStats) {
    for (name, c) in [("imu", &g.imu), ("lvdt", &g.lvdt)] {
        println!(
            "sensor gate {name}: {} checks, {} waits, {} timeouts (last at {:.3} s), {:.1} ms waited (max {:.2} ms)",
            c.checks,
            c.waits,
            c.timeouts,
            c.last_timeout_at_ns as f64 * 1e-9,
            c.waited_ns as f64 * 1e-6,
            c.max_wait_ns as f64 * 1e-6
        );
    }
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
