//! `rigctl can monitor` from the command line. This machine has no CAN interface, so only
//! the argument handling and the error paths run here; decoding is tested on frames in the
//! library and the socket on the lab machine (`hil-tests/`).

use std::process::Command;

#[allow(clippy::unwrap_used)] // test helper: the binary must run
fn rigctl(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rigctl"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_missing_interface_is_named_with_the_reason() {
    let (code, _, err) = rigctl(&[
        "can",
        "monitor",
        "--interface",
        "rigdnope0",
        "--seconds",
        "0.1",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("cannot open SocketCAN interface rigdnope0") && err.contains("No such device"),
        "{err}"
    );
}

#[test]
fn the_interface_comes_from_the_rig_config() {
    let dir = std::env::temp_dir().join(format!("rigd-can-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("rig.toml");
    let text = include_str!("../../../rig-configs/lab-hexapod.toml").replacen(
        "interface = \"can0\"",
        "interface = \"rigdcan7\"",
        1,
    );
    std::fs::write(&path, text).unwrap();
    let (code, _, err) = rigctl(&["can", "monitor", "--rig", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 2);
    assert!(err.contains("interface rigdcan7"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_arguments_are_refused() {
    let (code, _, err) = rigctl(&["can", "monitor", "--seconds=-1"]);
    assert_eq!(code, 2);
    assert!(err.contains("--seconds -1"), "{err}");
    let (code, _, err) = rigctl(&["can", "monitor", "--rig", "/nonexistent/rig.toml"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/rig.toml: cannot read"), "{err}");
}
