//! `rigctl config …`

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Subcommand;
use rigd::config::{Backend, RigConfig};
use rigd::kinematics::{Hexapod, Pose};

#[derive(Subcommand, Debug)]
pub enum ConfigCommand {
    /// Validate a rig config and print a summary, or every error found.
    Check {
        /// Rig config (TOML).
        file: PathBuf,
    },
}

pub fn run(cmd: ConfigCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        ConfigCommand::Check { file } => match RigConfig::load(&file) {
            Ok(cfg) => {
                println!("{}: ok", file.display());
                print!("{}", summary(&cfg));
                Ok(ExitCode::SUCCESS)
            }
            Err(e) => {
                eprintln!("{e}");
                Ok(ExitCode::from(1))
            }
        },
    }
}

/// The short summary of a valid config: rig, backend, rate, legs, conditioning and reach.
fn summary(cfg: &RigConfig) -> String {
    let hexapod = Hexapod::from_config(cfg);
    let limits = hexapod.limits();
    let mut out = String::new();
    let mut line = |s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    line(format!("rig: {}", cfg.name));
    line(match &cfg.backend {
        Backend::Hardware {
            can_interface,
            can_bitrate,
        } => format!("backend: hardware (SocketCAN {can_interface}, {can_bitrate} bit/s)"),
        Backend::Mock => "backend: mock".to_string(),
    });
    line(format!("control rate: {} Hz", cfg.control_rate_hz));
    line(format!(
        "leg length limits: {:.3} .. {:.3} m (stroke {:.3} m)",
        limits.leg_min_length_m,
        limits.leg_max_length_m,
        limits.leg_max_length_m - limits.leg_min_length_m
    ));
    line(format!(
        "neutral leg length: {}",
        leg_list(hexapod.neutral_lengths_m())
    ));
    let c = hexapod.conditioning(&Pose::NEUTRAL);
    line(format!(
        "neutral conditioning: sigma_min_norm {:.4} (guard {}), condition number {:.3}",
        c.sigma_min_norm, limits.sigma_min_norm_guard, c.condition_number
    ));
    line(format!(
        "park pose legs: {}",
        leg_list(&hexapod.inverse(&Pose::from_array(cfg.park_pose)))
    ));
    line("single-DOF reach from neutral (each DOF alone):".to_string());
    let reach = hexapod.single_dof_reach();
    let names = ["surge", "sway", "heave", "roll", "pitch", "yaw"];
    for (dof, (name, [lo, hi])) in names.iter().zip(reach).enumerate() {
        if dof < 3 {
            line(format!("  {name:<6}{lo:+.4} .. {hi:+.4} m"));
        } else {
            let (lo, hi) = (lo.to_degrees(), hi.to_degrees());
            line(format!("  {name:<6}{lo:+.2} .. {hi:+.2} deg"));
        }
    }
    out
}

/// `1.700000 m (all legs)` when the legs agree to 1 µm, else the six lengths.
fn leg_list(lengths: &[f64; 6]) -> String {
    let (lo, hi) = lengths
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &l| {
            (lo.min(l), hi.max(l))
        });
    if hi - lo < 1e-6 {
        format!("{:.6} m (all legs)", lengths[0])
    } else {
        let each: Vec<String> = lengths.iter().map(|l| format!("{l:.6}")).collect();
        format!("{} m (legs 1..6)", each.join(" "))
    }
}
