//! Batch IK and FK over CSV files (the `rigctl kinematics` tools). Input is parsed with
//! [`crate::csv`], so every error names the file, line and column.
//!
//! * IK: input columns [`Pose::FILE_COLUMNS`] (metres, degrees; other columns ignored);
//!   output those six, then `leg1_m..leg6_m`, `reachable` (`true`/`false`) and `violations`
//!   (the tag string of [`WorkspaceCheck`], empty when none).
//! * FK: input columns [`LEG_COLUMNS`]; output the six pose columns, `iterations` and
//!   `converged`. Each row starts from neutral, or with `warm` from the previous row's
//!   solution (from neutral again after a failed row). A failed row has `NaN` pose fields and
//!   is listed in [`FkBatch::failures`].

use super::{FkError, FkOptions, Hexapod, LEGS, Pose, WorkspaceCheck};
use crate::csv::{CsvError, CsvFile, CsvWriter};

/// Leg-length column names, legs 1..6.
pub const LEG_COLUMNS: [&str; LEGS] = ["leg1_m", "leg2_m", "leg3_m", "leg4_m", "leg5_m", "leg6_m"];

/// Header of the IK output.
pub const IK_OUTPUT_COLUMNS: [&str; 14] = [
    "surge_m",
    "sway_m",
    "heave_m",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "leg1_m",
    "leg2_m",
    "leg3_m",
    "leg4_m",
    "leg5_m",
    "leg6_m",
    "reachable",
    "violations",
];

/// Header of the FK output.
pub const FK_OUTPUT_COLUMNS: [&str; 8] = [
    "surge_m",
    "sway_m",
    "heave_m",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "iterations",
    "converged",
];

/// IK of every row of `input`; returns the output CSV text.
pub fn inverse_csv(hexapod: &Hexapod, input: &CsvFile) -> Result<String, CsvError> {
    let columns = Pose::FILE_COLUMNS.map(|c| input.require(c));
    let mut idx = [0; 6];
    for (slot, c) in idx.iter_mut().zip(columns) {
        *slot = c?;
    }
    let mut out = CsvWriter::with_header(&IK_OUTPUT_COLUMNS);
    for row in &input.rows {
        let mut v = [0.0; 6];
        for (x, &c) in v.iter_mut().zip(&idx) {
            *x = input.number(row, c)?;
        }
        let check: WorkspaceCheck = hexapod.check(&Pose::from_file_units(v));
        for x in v {
            out.number(x);
        }
        for l in check.lengths_m {
            out.number(l);
        }
        out.text(if check.is_reachable() {
            "true"
        } else {
            "false"
        })
        .text(&check.to_string())
        .end_row();
    }
    Ok(out.finish())
}

/// One FK row that did not converge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkRowFailure {
    /// 1-based line of the row in the input file.
    pub line: usize,
    /// Why.
    pub error: FkError,
}

/// Result of [`forward_csv`].
#[derive(Debug, Clone, PartialEq)]
pub struct FkBatch {
    /// The output CSV text.
    pub csv: String,
    /// The rows that failed, in file order.
    pub failures: Vec<FkRowFailure>,
}

/// FK of every row of `input` with [`FkOptions::REFERENCE`].
pub fn forward_csv(hexapod: &Hexapod, input: &CsvFile, warm: bool) -> Result<FkBatch, CsvError> {
    let columns = LEG_COLUMNS.map(|c| input.require(c));
    let mut idx = [0; LEGS];
    for (slot, c) in idx.iter_mut().zip(columns) {
        *slot = c?;
    }
    let mut out = CsvWriter::with_header(&FK_OUTPUT_COLUMNS);
    let mut failures = Vec::new();
    let mut start = Pose::NEUTRAL;
    for row in &input.rows {
        let mut lengths = [0.0; LEGS];
        for (x, &c) in lengths.iter_mut().zip(&idx) {
            *x = input.number(row, c)?;
        }
        match hexapod.forward(&lengths, &start, &FkOptions::REFERENCE) {
            Ok(sol) => {
                for x in sol.pose.to_file_units() {
                    out.number(x);
                }
                out.integer(sol.iterations.into()).text("true").end_row();
                if warm {
                    start = sol.pose;
                }
            }
            Err(error) => {
                for _ in 0..6 {
                    out.number(f64::NAN);
                }
                out.integer(error.iterations().into())
                    .text("false")
                    .end_row();
                failures.push(FkRowFailure {
                    line: row.line,
                    error,
                });
                start = Pose::NEUTRAL;
            }
        }
    }
    Ok(FkBatch {
        csv: out.finish(),
        failures,
    })
}

#[cfg(test)]
mod tests {
    use super::super::testdata::{EXAMPLES, reference};
    use super::*;

    fn parse(text: &str) -> CsvFile {
        CsvFile::parse("in.csv", text).unwrap()
    }

    #[test]
    fn ik_of_the_examples_with_extra_columns() {
        let h = reference();
        let mut text = String::from("time_s,yaw_deg,pitch_deg,roll_deg,heave_m,sway_m,surge_m\n");
        for (k, (p, _)) in EXAMPLES.iter().enumerate() {
            text += &format!(
                "{k},{},{},{},{},{},{}\n",
                p[5], p[4], p[3], p[2], p[1], p[0]
            );
        }
        let out = parse(&inverse_csv(&h, &parse(&text)).unwrap());
        assert_eq!(out.headers, IK_OUTPUT_COLUMNS);
        assert_eq!(out.rows.len(), EXAMPLES.len());
        for (row, (pose, legs)) in out.rows.iter().zip(EXAMPLES) {
            for c in 0..6 {
                assert_eq!(out.number(row, c).unwrap(), pose[c]);
                assert!((out.number(row, 6 + c).unwrap() - legs[c]).abs() <= 0.5e-6);
            }
        }
        let last = &out.rows[7].fields;
        assert_eq!(last[12], "false");
        assert_eq!(last[13], "L2:max;L3:max");
        assert_eq!(out.rows[0].fields[12], "true");
        assert_eq!(out.rows[0].fields[13], "");
    }

    #[test]
    fn ik_errors_name_line_and_column() {
        let h = reference();
        let e = inverse_csv(
            &h,
            &parse("surge_m,sway_m,heave_m,roll_deg,pitch_deg\n0,0,0,0,0\n"),
        )
        .unwrap_err();
        assert!(matches!(e, CsvError::MissingColumn { ref column, .. } if column == "yaw_deg"));
        let e = inverse_csv(
            &h,
            &parse("surge_m,sway_m,heave_m,roll_deg,pitch_deg,yaw_deg\n0,0,0,0,0,0\n0,0,x,0,0,0\n"),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "in.csv: line 3, column 3 (`heave_m`): not a number: `x`"
        );
    }

    #[test]
    fn fk_cold_and_warm() {
        let h = reference();
        let mut text = LEG_COLUMNS.join(",") + "\n";
        let poses = [
            [0.05, -0.03, 0.08, 5.0, -3.0, 4.0],
            [0.0501, -0.0301, 0.0801, 5.01, -3.01, 4.01],
        ];
        for p in poses {
            let l = h.inverse(&Pose::from_file_units(p));
            let fields: Vec<String> = l.iter().map(|x| x.to_string()).collect();
            text += &(fields.join(",") + "\n");
        }
        // A row for which no pose exists (triangle inequality, legs 1 and 2).
        text += "1.0,3.5,1.7,1.7,1.7,1.7\n";
        for warm in [false, true] {
            let batch = forward_csv(&h, &parse(&text), warm).unwrap();
            let out = parse(&batch.csv);
            assert_eq!(out.headers, FK_OUTPUT_COLUMNS);
            for (row, p) in out.rows.iter().zip(poses) {
                for (c, want) in p.iter().enumerate() {
                    assert!((out.number(row, c).unwrap() - want).abs() < 1e-9);
                }
                assert_eq!(row.fields[7], "true");
            }
            let it: Vec<&str> = out.rows.iter().map(|r| r.fields[6].as_str()).collect();
            assert_eq!(it[0], "4");
            // Warm start from the neighbouring solution needs fewer updates.
            if warm {
                assert!(it[1].parse::<u32>().unwrap() <= 3, "{it:?}");
            } else {
                assert_eq!(it[1], "4");
            }
            assert_eq!(out.rows[2].fields[7], "false");
            assert_eq!(out.rows[2].fields[0], "NaN");
            assert_eq!(batch.failures.len(), 1);
            assert_eq!(batch.failures[0].line, 4);
            assert!(matches!(
                batch.failures[0].error,
                FkError::TriangleInequality {
                    leg_i: 1,
                    leg_j: 2,
                    ..
                }
            ));
        }
    }
}
