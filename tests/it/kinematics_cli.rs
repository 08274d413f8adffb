//! `rigctl kinematics ik|fk` and `rigctl config check`, run as the binary.

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::support::cli::{rigctl, temp_dir};

const RIG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/rig-configs/lab-hexapod.toml");

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

// Strict UTF-8 here: these tests also check that the output is valid text.
fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

/// Rows of a CSV text as fields (header first).
fn rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn num(s: &str) -> f64 {
    s.parse().unwrap()
}

#[test]
fn ik_of_worked_examples_to_stdout_and_file() {
    let dir = temp_dir("ik");
    // Columns in another order plus an ignored column.
    let poses = write(
        &dir,
        "poses.csv",
        "time_s,yaw_deg,roll_deg,pitch_deg,surge_m,sway_m,heave_m\n\
         0.0,0,10,0,0,0,0\n\
         0.1,4,5,-3,0.05,-0.03,0.08\n\
         0.2,0,15,0,0,0,0.2\n",
    );
    let out = rigctl(&[
        "kinematics",
        "ik",
        "--rig",
        RIG,
        "--poses",
        poses.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let r = rows(&stdout(&out));
    assert_eq!(
        r[0].join(","),
        "surge_m,sway_m,heave_m,roll_deg,pitch_deg,yaw_deg,leg1_m,leg2_m,leg3_m,leg4_m,\
         leg5_m,leg6_m,reachable,violations"
    );
    // Kinematics notes, section 9, examples 2, 7 and 8.
    let expected = [
        [1.573811, 1.820765, 1.864903, 1.736901, 1.668020, 1.550814],
        [1.675365, 1.878220, 1.845845, 1.797388, 1.627469, 1.780011],
        [1.663677, 2.049864, 2.122358, 1.921822, 1.814434, 1.633724],
    ];
    for (row, legs) in r[1..].iter().zip(expected) {
        assert_eq!(row.len(), 14);
        for (k, l) in legs.iter().enumerate() {
            assert!((num(&row[6 + k]) - l).abs() <= 0.5e-6, "{row:?}");
        }
    }
    assert_eq!(&r[1][..6], ["0", "0", "0", "10", "0", "0"]);
    assert_eq!(&r[2][..6], ["0.05", "-0.03", "0.08", "5", "-3", "4"]);
    assert_eq!((r[1][12].as_str(), r[1][13].as_str()), ("true", ""));
    assert_eq!((r[2][12].as_str(), r[2][13].as_str()), ("true", ""));
    assert_eq!(
        (r[3][12].as_str(), r[3][13].as_str()),
        ("false", "L2:max;L3:max")
    );

    let file = dir.join("legs.csv");
    let out = rigctl(&[
        "kinematics",
        "ik",
        "--rig",
        RIG,
        "--poses",
        poses.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(out.stdout.is_empty());
    assert_eq!(rows(&std::fs::read_to_string(&file).unwrap()), r);
}

#[test]
fn fk_cold_and_warm_round_trip() {
    let dir = temp_dir("fk");
    // Legs of example 7 and of a pose one 500 Hz tick further, then an impossible row.
    let legs = write(
        &dir,
        "legs.csv",
        "leg1_m,leg2_m,leg3_m,leg4_m,leg5_m,leg6_m\n\
         1.6753649085780014,1.878220132717492,1.8458454199878704,1.7973875019530796,\
         1.6274693619355796,1.7800109090332377\n\
         1.700000,1.700000,1.700000,1.700000,1.700000,1.700000\n\
         1.0,3.5,1.7,1.7,1.7,1.7\n\
         1.780639,1.780639,1.780639,1.780639,1.780639,1.780639\n",
    );
    let legs = legs.to_str().unwrap();
    for warm in [false, true] {
        let mut args = vec!["kinematics", "fk", "--rig", RIG, "--legs", legs];
        if warm {
            args.push("--warm");
        }
        let out = rigctl(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        let r = rows(&stdout(&out));
        assert_eq!(
            r[0].join(","),
            "surge_m,sway_m,heave_m,roll_deg,pitch_deg,yaw_deg,iterations,converged"
        );
        let ex7 = [0.05, -0.03, 0.08, 5.0, -3.0, 4.0];
        for (k, v) in ex7.iter().enumerate() {
            assert!((num(&r[1][k]) - v).abs() < 1e-9, "{:?}", r[1]);
        }
        assert_eq!((r[1][6].as_str(), r[1][7].as_str()), ("4", "true"));
        // Neutral: 0 updates from neutral, 4 back from example 7 when warm.
        assert_eq!(r[2][7], "true");
        assert_eq!(r[2][6], if warm { "4" } else { "0" });
        // No pose exists: NaN pose, not converged, reason on stderr with the line.
        assert_eq!(r[3][7], "false");
        assert!(r[3][..6].iter().all(|f| f == "NaN"), "{:?}", r[3]);
        assert!(
            stderr(&out).contains("legs.csv: line 4: no FK solution: legs 1 and 2"),
            "{}",
            stderr(&out)
        );
        // After the failed row, the next row starts from neutral again: example 3, 3 updates.
        assert_eq!((r[4][6].as_str(), r[4][7].as_str()), ("3", "true"));
        assert!((num(&r[4][2]) - 0.1).abs() < 1e-6);
    }
}

#[test]
fn malformed_csv_names_line_and_column() {
    let dir = temp_dir("malformed");
    let bad_number = write(
        &dir,
        "bad.csv",
        "surge_m,sway_m,heave_m,roll_deg,pitch_deg,yaw_deg\n0,0,0,0,0,0\n# comment\n0,0,0,1.5x,0,0\n",
    );
    let out = rigctl(&[
        "kinematics",
        "ik",
        "--rig",
        RIG,
        "--poses",
        bad_number.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    let e = stderr(&out);
    assert!(
        e.contains("bad.csv: line 4, column 4 (`roll_deg`): not a number: `1.5x`"),
        "{e}"
    );

    let missing = write(
        &dir,
        "missing.csv",
        "surge_m,sway_m,heave_m,roll_deg,pitch_deg\n0,0,0,0,0\n",
    );
    let out = rigctl(&[
        "kinematics",
        "ik",
        "--rig",
        RIG,
        "--poses",
        missing.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("line 1: missing column `yaw_deg`"),
        "{}",
        stderr(&out)
    );

    let count = write(
        &dir,
        "count.csv",
        "leg1_m,leg2_m,leg3_m,leg4_m,leg5_m,leg6_m\n1.7,1.7,1.7,1.7,1.7,1.7\n1.7,1.7,1.7,1.7,1.7\n",
    );
    let out = rigctl(&[
        "kinematics",
        "fk",
        "--rig",
        RIG,
        "--legs",
        count.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("count.csv: line 3: expected 6 fields, found 5"),
        "{}",
        stderr(&out)
    );

    let nan = write(
        &dir,
        "nan.csv",
        "leg1_m,leg2_m,leg3_m,leg4_m,leg5_m,leg6_m\n1.7,1.7,1.7,1.7,NaN,1.7\n",
    );
    let out = rigctl(&[
        "kinematics",
        "fk",
        "--rig",
        RIG,
        "--legs",
        nan.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("line 2, column 5 (`leg5_m`)"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn bad_rig_or_missing_file_fails() {
    let dir = temp_dir("badrig");
    let poses = write(
        &dir,
        "p.csv",
        "surge_m,sway_m,heave_m,roll_deg,pitch_deg,yaw_deg\n",
    );
    let out = rigctl(&[
        "kinematics",
        "ik",
        "--rig",
        dir.join("nope.toml").to_str().unwrap(),
        "--poses",
        poses.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("nope.toml: cannot read"),
        "{}",
        stderr(&out)
    );
    let out = rigctl(&[
        "kinematics",
        "fk",
        "--rig",
        RIG,
        "--legs",
        dir.join("none.csv").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("none.csv: cannot read"),
        "{}",
        stderr(&out)
    );
    // An empty pose file (header only) is fine: header only out.
    let out = rigctl(&[
        "kinematics",
        "ik",
        "--rig",
        RIG,
        "--poses",
        poses.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert_eq!(stdout(&out).lines().count(), 1);
}

#[test]
fn config_check_prints_summary_and_reach() {
    let out = rigctl(&["config", "check", RIG]);
    assert!(out.status.success(), "{}", stderr(&out));
    let s = stdout(&out);
    for want in [
        "rig: lab-hexapod",
        "backend: hardware (SocketCAN can0, 1000000 bit/s)",
        "control rate: 500 Hz",
        "leg length limits: 1.400 .. 2.000 m",
        "neutral leg length: 1.700000 m (all legs)",
        "sigma_min_norm 1.0474",
        "condition number 1.862",
        "park pose legs: ",
        // Kinematics notes, table 6.3.
        "surge -0.5303 .. +0.4620 m",
        "sway  -0.4491 .. +0.4491 m",
        "heave -0.4038 .. +0.3617 m",
        "roll  -17.85 .. +17.85 deg",
        "pitch -19.55 .. +18.23 deg",
        "yaw   -21.51 .. +21.51 deg",
    ] {
        assert!(s.contains(want), "missing `{want}` in:\n{s}");
    }
    // Park heave −0.38 m: every leg at √(d² + (h0 − 0.38)²).
    let d2 = 1.02878051_f64.powi(2);
    let park = (d2 + (1.353370112562293_f64 - 0.38).powi(2)).sqrt();
    assert!(
        s.contains(&format!("park pose legs: {park:.6} m (all legs)")),
        "{s}"
    );
}

#[test]
fn config_check_reports_unreachable_park_pose() {
    let dir = temp_dir("park");
    let text = std::fs::read_to_string(RIG)
        .unwrap()
        .replace("heave_m = [-0.39, 0.30]", "heave_m = [-0.5, 0.30]")
        .replace(
            "[park_pose]\nheave_m = -0.38",
            "[park_pose]\nheave_m = -0.45",
        );
    let rig = write(&dir, "rig.toml", &text);
    let out = rigctl(&["config", "check", rig.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let e = stderr(&out);
    assert!(e.contains("rig.toml: park_pose = ("), "{e}");
    assert!(
        e.contains("is not reachable: L1:min;L2:min;L3:min;L4:min;L5:min;L6:min"),
        "{e}"
    );
}
