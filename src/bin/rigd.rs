//! `rigd`: the rig daemon. For now it loads and validates the rig config, reports it, and exits.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

/// The rigd motion-simulator daemon.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// Rig config (TOML).
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match rigd::config::RigConfig::load(&args.config) {
        Ok(cfg) => {
            eprintln!(
                "rigd: config {} ({}) is valid; the control loop is not part of this build yet",
                args.config.display(),
                cfg.name
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(2)
        }
    }
}
