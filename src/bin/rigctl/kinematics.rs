//! `rigctl kinematics …`: batch IK and FK over CSV files. The work is done by
//! `rigd::kinematics::batch`; this file parses arguments, reads and writes files.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::Subcommand;
use rigd::config::RigConfig;
use rigd::csv::CsvFile;
use rigd::kinematics::{Hexapod, batch};

#[derive(Subcommand, Debug)]
pub enum KinematicsCommand {
    /// Leg lengths, reachability and violated limits for each pose of a CSV file.
    ///
    /// Input columns surge_m,sway_m,heave_m,roll_deg,pitch_deg,yaw_deg (others ignored);
    /// output those six, leg1_m..leg6_m, reachable, violations.
    Ik {
        /// Rig config (TOML).
        #[arg(long)]
        rig: PathBuf,
        /// Pose CSV.
        #[arg(long)]
        poses: PathBuf,
        /// Output CSV (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Platform pose for each row of leg lengths of a CSV file (Newton FK).
    ///
    /// Input columns leg1_m..leg6_m; output the six pose columns (m, deg), iterations,
    /// converged.
    Fk {
        /// Rig config (TOML).
        #[arg(long)]
        rig: PathBuf,
        /// Leg-length CSV.
        #[arg(long)]
        legs: PathBuf,
        /// Output CSV (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Start each row from the previous row's solution instead of neutral.
        #[arg(long)]
        warm: bool,
    },
}

pub fn run(cmd: KinematicsCommand) -> anyhow::Result<ExitCode> {
    let (rig, input, out) = match &cmd {
        KinematicsCommand::Ik { rig, poses, out } => (rig, poses, out),
        KinematicsCommand::Fk { rig, legs, out, .. } => (rig, legs, out),
    };
    // Bad input (config or CSV) is reported on stderr with exit code 1.
    let cfg = match RigConfig::load(rig) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{e}");
            return Ok(ExitCode::from(1));
        }
    };
    let hexapod = Hexapod::from_config(&cfg);
    let result = CsvFile::read(input).and_then(|csv| match cmd {
        KinematicsCommand::Ik { .. } => batch::inverse_csv(&hexapod, &csv),
        KinematicsCommand::Fk { warm, .. } => {
            let fk = batch::forward_csv(&hexapod, &csv, warm)?;
            for f in &fk.failures {
                eprintln!("{}: line {}: no FK solution: {}", csv.name, f.line, f.error);
            }
            Ok(fk.csv)
        }
    });
    let text = match result {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{e}");
            return Ok(ExitCode::from(1));
        }
    };
    write_output(out.as_deref(), &text)?;
    Ok(ExitCode::SUCCESS)
}

fn write_output(out: Option<&Path>, text: &str) -> anyhow::Result<()> {
    match out {
        Some(path) => {
            std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
        }
        None => {
            use std::io::Write;
            std::io::stdout()
                .write_all(text.as_bytes())
                .context("cannot write to stdout")
        }
    }
}
