//! `rigctl config …`

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Subcommand;
use rigd::config::RigConfig;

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
                println!("rig: {}", cfg.name);
                Ok(ExitCode::SUCCESS)
            }
            Err(e) => {
                eprintln!("{e}");
                Ok(ExitCode::from(1))
            }
        },
    }
}
