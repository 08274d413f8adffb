//! `rigctl`: the operator and engineer command line of rigd.

mod config;
mod daq;
mod imu;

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
    /// IMU (sbgECom) captures and live ports.
    #[command(subcommand)]
    Imu(imu::ImuCommand),
    /// LVDT DAQ (Modbus RTU) bring-up.
    #[command(subcommand)]
    Daq(daq::DaqCommand),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Config(c) => config::run(c),
        Command::Imu(c) => imu::run(c),
        Command::Daq(c) => daq::run(c),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("rigctl: {e:#}");
            ExitCode::from(2)
        }
    }
}
