//! `rigctl`: the operator and engineer command line of rigd.

mod config;
mod model;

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
    /// The embedded boom-suspension model: modes, releases, offline runs.
    #[command(subcommand)]
    Model(model::ModelCommand),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Config(c) => config::run(c),
        Command::Model(c) => model::run(c),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("rigctl: {e:#}");
            ExitCode::from(2)
        }
    }
}
