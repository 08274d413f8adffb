//! `rigctl signal …`: inspect, export and pre-flight drive-signal specs.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::Subcommand;
use rigd::config::RigConfig;
use rigd::control::RunRig;
use rigd::control::preflight::preflight_signal;
use rigd::signal::field_log::{FieldLogConfig, synthetic_field_log};
use rigd::signal::stats::trajectory_stats;
use rigd::signal::{SignalSpec, Source};

#[derive(Subcommand, Debug)]
pub enum SignalCommand {
    /// Build a spec's trajectory and print duration, rate and per-DOF statistics.
    Show {
        /// Signal spec (TOML).
        spec: PathBuf,
        /// Control rate, Hz (default: the spec's `rate_hz`).
        #[arg(long)]
        rate: Option<f64>,
    },
    /// Write a spec's trajectory as CSV (time_s, surge_m … yaw_deg).
    Export {
        /// Signal spec (TOML).
        spec: PathBuf,
        /// Control rate, Hz (default: the spec's `rate_hz`).
        #[arg(long)]
        rate: Option<f64>,
        /// Output CSV file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Pre-flight: run the whole trajectory through IK, workspace, actuator and pose limits of
    /// a rig; exit 1 on any violation.
    Check {
        /// Signal spec (TOML).
        spec: PathBuf,
        /// Rig config (TOML).
        #[arg(long)]
        rig: PathBuf,
    },
    /// Write the synthetic stand-in for the Hongze field log as raw sbgECom bytes (ISO 8608
    /// class D at 7 km/h through the sprayer model, sampled as an Ellipse would).
    GenFieldLog {
        /// Output capture file.
        #[arg(long)]
        out: PathBuf,
        /// Record length, s.
        #[arg(long, default_value_t = 120.0)]
        seconds: f64,
        /// Seed of the road and the noise.
        #[arg(long, default_value_t = 2017)]
        seed: u64,
    },
}

fn load(spec: &Path) -> anyhow::Result<SignalSpec> {
    Ok(SignalSpec::load(spec)?)
}

fn check_rate(rate: Option<f64>, spec: &SignalSpec) -> anyhow::Result<f64> {
    match rate {
        Some(r) if !(r.is_finite() && r > 0.0 && r <= 10_000.0) => {
            anyhow::bail!("--rate {r}: must lie in (0, 10000] Hz")
        }
        Some(r) => Ok(r),
        None => Ok(spec.rate_hz),
    }
}

fn source_text(spec: &SignalSpec) -> String {
    match &spec.source {
        Source::Csv { path } => format!("csv {}", path.display()),
        Source::Sbg { path, .. } => format!("sbg capture {}", path.display()),
        Source::Synthetic {
            duration_s,
            components,
        } => format!(
            "synthetic, {} component(s), {duration_s} s",
            components.len()
        ),
    }
}

pub fn run(cmd: SignalCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        SignalCommand::Show { spec: path, rate } => {
            let spec = load(&path)?;
            let rate = check_rate(rate, &spec)?;
            let tr = spec.build_at(rate)?;
            println!("spec: {}", path.display());
            if !spec.description.is_empty() {
                println!("description: {}", spec.description);
            }
            println!("source: {}", source_text(&spec));
            let steps: Vec<&str> = spec.steps.iter().map(|s| s.kind_name()).collect();
            println!(
                "steps: {}",
                if steps.is_empty() {
                    "none".to_string()
                } else {
                    steps.join(" → ")
                }
            );
            let c = spec.control_point_m;
            println!("control point in {{P}}: [{}, {}, {}] m", c[0], c[1], c[2]);
            println!(
                "duration: {:.3} s at {} Hz ({} samples)",
                tr.duration_s(),
                tr.rate_hz,
                tr.len()
            );
            println!(
                "{:<6} {:>12} {:>12} {:>14} {:>16} {:>10}",
                "dof", "rms", "peak", "peak velocity", "peak accel.", "dominant"
            );
            for s in trajectory_stats(&tr) {
                let u = s.dof.file_unit();
                let dom = s
                    .dominant_frequency_hz
                    .map_or("-".to_string(), |f| format!("{f:.3} Hz"));
                println!(
                    "{:<6} {:>12} {:>12} {:>14} {:>16} {:>10}",
                    s.dof.name(),
                    format!("{:.4} {u}", s.rms),
                    format!("{:.4} {u}", s.peak),
                    format!("{:.4} {u}/s", s.peak_velocity),
                    format!("{:.3} {u}/s²", s.peak_acceleration),
                    dom
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        SignalCommand::Export {
            spec: path,
            rate,
            out,
        } => {
            let spec = load(&path)?;
            let rate = check_rate(rate, &spec)?;
            let tr = spec.build_at(rate)?;
            std::fs::write(&out, tr.to_csv())
                .with_context(|| format!("{}: cannot write", out.display()))?;
            println!(
                "{}: {} samples, {:.3} s at {} Hz",
                out.display(),
                tr.len(),
                tr.duration_s(),
                tr.rate_hz
            );
            Ok(ExitCode::SUCCESS)
        }
        SignalCommand::Check { spec: path, rig } => {
            let config = RigConfig::load(&rig)?;
            let spec = load(&path)?;
            // Pre-flight at the rate the rig will play, whatever the spec asks for.
            if (spec.rate_hz - config.control_rate_hz).abs() > 1e-9 {
                println!(
                    "note: {} asks for {} Hz; checked at the rig's control rate {} Hz",
                    path.display(),
                    spec.rate_hz,
                    config.control_rate_hz
                );
            }
            let tr = spec.build_at(config.control_rate_hz)?;
            // The daemon's own pre-flight: the report, and the run as it would be played.
            let rig = RunRig::from_config(&config);
            let verdict = preflight_signal(&config, &rig, &tr, 1.0);
            println!("spec: {}", path.display());
            print!("{}", verdict.report);
            match verdict.run_finding() {
                Some(f) => println!("{f}"),
                None if verdict.run.is_ok() => println!("run: engage and finish moves OK"),
                None => {}
            }
            Ok(if verdict.passed() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        SignalCommand::GenFieldLog { out, seconds, seed } => {
            let cfg = FieldLogConfig::hongze_stand_in(seconds, seed);
            let log = synthetic_field_log(&cfg).map_err(|e| anyhow::anyhow!("--seconds: {e}"))?;
            let bytes = log.to_sbg_bytes();
            std::fs::write(&out, &bytes)
                .with_context(|| format!("{}: cannot write", out.display()))?;
            println!(
                "{}: synthetic capture, {seconds} s, seed {seed}: {} EKF_EULER, {} SHIP_MOTION, {} STATUS logs, {} bytes",
                out.display(),
                log.euler.len(),
                log.ship_motion.len(),
                log.status_times_us.len(),
                bytes.len()
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}
