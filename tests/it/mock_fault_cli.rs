//! `rigctl mock-fault` against a real API server with the daemon test double: what reaches
//! the daemon, bad arguments refused before connecting, and the exit codes.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::{Command, Output};
use std::sync::Arc;

use crate::support::api_double::{TestDaemon, socket_path};
use crate::support::cli::text;
use rigd::api::{ApiServer, DaemonBackend, FaultRequest, OperatorCommand, RigState, ServerConfig};

fn rigctl(socket: &std::path::Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rigctl"))
        .arg("mock-fault")
        .args(args)
        .arg("--socket")
        .arg(socket)
        .output()
        .unwrap()
}

#[test]
fn mock_fault_sends_the_fault_with_one_based_legs_and_refuses_bad_arguments() {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    let daemon = TestDaemon::new(RigState::Running);
    let socket = socket_path("mock-fault-cli");
    let backend: Arc<dyn DaemonBackend> = daemon.clone();
    let server = runtime
        .block_on(ApiServer::start(ServerConfig::new(&socket), backend))
        .unwrap();

    let out = rigctl(&socket, &["imu-unplug"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_eq!(text(&out.stdout).trim(), "mock fault imu_unplug injected");
    let out = rigctl(&socket, &["drive_fault", "--leg", "3", "--code", "0x3220"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let out = rigctl(&socket, &["lvdt-stuck", "--off"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let out = rigctl(&socket, &["can-bus-off", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["message"], "mock fault can_bus_off injected");
    assert_eq!(
        daemon.commands(),
        [
            OperatorCommand::InjectFault(FaultRequest::ImuUnplug {}),
            OperatorCommand::InjectFault(FaultRequest::DriveFault {
                leg: 3,
                code: 0x3220
            }),
            OperatorCommand::InjectFault(FaultRequest::LvdtStuck { on: false }),
            OperatorCommand::InjectFault(FaultRequest::CanBusOff { leg: None }),
        ]
    );

    // Refused before anything is sent: exit 2 with the reason.
    for (args, needle) in [
        (&["drive_fault", "--leg", "7", "--code", "1"][..], "leg = 7"),
        (&["drive_fault", "--leg", "2"][..], "missing field `code`"),
        (&["meteor_strike"][..], "unknown variant `meteor_strike`"),
        (&["imu_unplug", "--off"][..], "--off is for"),
        (&["imu_crc_errors", "--probability", "2"][..], "probability"),
    ] {
        let out = rigctl(&socket, args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            text(&out.stderr).contains(needle),
            "{args:?}: {}",
            text(&out.stderr)
        );
    }
    assert_eq!(
        daemon.commands().len(),
        4,
        "nothing more reached the daemon"
    );

    runtime.block_on(server.shutdown());
    // No daemon: cannot connect, exit 2.
    let out = rigctl(&socket, &["imu_replug"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
}
