//! `rigctl`: the operator and engineer command line of rigd.

mod can;
mod config;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Operator and engineer tools for the rigd motion simulator.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Rig configs.
    #[command(subcommand)]
    Config(config::ConfigCommand),
    /// The CAN bus of the CiA 402 drives.
    #[command(subcommand)]
    Can(can::CanCommand),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Config(c) => config::run(c),
        Command::Can(c) => can::run(c),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("rigctl: {e:#}");
            ExitCode::from(2)
        }
    }
}
