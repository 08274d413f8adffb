//! `rigctl`: the operator and engineer command line of rigd.

mod can;
mod config;
mod daq;
mod imu;
mod kinematics;
mod mock_fault;
mod model;
mod ops;
mod report;
mod signal;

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
    /// Drive-signal specs: show, export, pre-flight, synthetic field log.
    #[command(subcommand)]
    Signal(signal::SignalCommand),
    /// IMU (sbgECom) captures.
    #[command(subcommand)]
    Imu(imu::ImuCommand),
    /// Batch inverse and forward kinematics over CSV files.
    #[command(subcommand)]
    Kinematics(kinematics::KinematicsCommand),
    /// The embedded boom-suspension model: modes, releases, offline runs.
    #[command(subcommand)]
    Model(model::ModelCommand),
    /// The CAN bus of the CiA 402 drives.
    #[command(subcommand)]
    Can(can::CanCommand),
    /// Operator commands to a running rigd (status, run, release, hold, stop, estop, …).
    #[command(flatten)]
    Ops(ops::OpsCommand),
    /// LVDT DAQ (Modbus RTU) bring-up.
    #[command(subcommand)]
    Daq(daq::DaqCommand),
    /// Offline reports from MCAP recordings (report, compare).
    #[command(flatten)]
    Report(report::ReportCommand),
    /// Mock rig only: switch a simulated fault in a running rigd (imu_unplug, drive_fault …).
    MockFault(mock_fault::MockFaultArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Config(c) => config::run(c),
        Command::Signal(c) => signal::run(c),
        Command::Imu(c) => imu::run(c),
        Command::Kinematics(c) => kinematics::run(c),
        Command::Model(c) => model::run(c),
        Command::Can(c) => can::run(c),
        Command::Ops(c) => ops::run(c),
        Command::Daq(c) => daq::run(c),
        Command::Report(c) => report::run(c),
        Command::MockFault(a) => mock_fault::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("rigctl: {e:#}");
            ExitCode::from(2)
        }
    }
}
