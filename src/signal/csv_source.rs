//! CSV source: a `time_s` column and DOF columns named `<dof>_<unit>` (`roll_deg`,
//! `heave_mm`, …; units `deg`, `rad` for roll/pitch/yaw and `m`, `mm` for
//! surge/sway/heave). Every other column is an error, so a misspelt name is never ignored.

use std::path::Path;

use super::data::Signal;
use super::dof::{ColumnUnit, Dof};
use super::error::SignalError;
use crate::csv::CsvFile;

/// Reads a CSV signal file (time shifted so the first sample is at 0 s).
pub fn read_csv_signal(path: &Path) -> Result<Signal, SignalError> {
    let file = CsvFile::read(path)?;
    csv_signal(&file)
}

/// Turns parsed CSV into a signal; errors name the file, line and column.
pub fn csv_signal(file: &CsvFile) -> Result<Signal, SignalError> {
    let header_err = |col: usize, message: String| SignalError::CsvData {
        file: file.name.clone(),
        line: file.header_line,
        column: Some((col + 1, file.headers[col].clone())),
        message,
    };
    let time_col = file.require("time_s")?;
    let mut columns: Vec<(usize, Dof, f64)> = Vec::new();
    for (i, h) in file.headers.iter().enumerate() {
        if i == time_col {
            continue;
        }
        let Some((dof_name, unit_name)) = h.rsplit_once('_') else {
            return Err(header_err(
                i,
                "not a DOF column: expected `<dof>_<unit>`, e.g. `roll_deg` or `heave_m`".into(),
            ));
        };
        let Some(dof) = Dof::from_name(dof_name) else {
            return Err(header_err(
                i,
                format!("unknown DOF `{dof_name}` (known: surge, sway, heave, roll, pitch, yaw)"),
            ));
        };
        let Some(unit) = ColumnUnit::from_suffix(unit_name) else {
            return Err(header_err(
                i,
                format!("unknown unit `{unit_name}` (known: deg, rad, m, mm)"),
            ));
        };
        if unit.is_angular() != dof.is_angular() {
            let allowed = if dof.is_angular() {
                "deg or rad"
            } else {
                "m or mm"
            };
            return Err(header_err(
                i,
                format!("unit `{unit_name}` does not fit {dof}, which takes {allowed}"),
            ));
        }
        if let Some((j, _, _)) = columns.iter().find(|(_, d, _)| *d == dof) {
            return Err(header_err(
                i,
                format!("{dof} is already given by column `{}`", file.headers[*j]),
            ));
        }
        columns.push((i, dof, unit.to_si()));
    }
    if columns.is_empty() {
        return Err(SignalError::CsvData {
            file: file.name.clone(),
            line: file.header_line,
            column: None,
            message: "no DOF column (e.g. `roll_deg`, `heave_m`) besides `time_s`".into(),
        });
    }
    if file.rows.len() < 2 {
        return Err(SignalError::CsvData {
            file: file.name.clone(),
            line: file.rows.last().map_or(file.header_line, |r| r.line),
            column: None,
            message: format!("{} data row(s); a signal needs at least 2", file.rows.len()),
        });
    }
    let mut signal = Signal {
        time_s: Vec::with_capacity(file.rows.len()),
        channels: Default::default(),
    };
    let mut values: Vec<Vec<f64>> = columns
        .iter()
        .map(|_| Vec::with_capacity(file.rows.len()))
        .collect();
    let time_err = |row: &crate::csv::CsvRow, message: String| SignalError::CsvData {
        file: file.name.clone(),
        line: row.line,
        column: Some((time_col + 1, "time_s".into())),
        message,
    };
    // Time is shifted to start at 0 s as it is read; far from the first row two distinct
    // times can round to one (or overflow), which would break the signal's order.
    let mut first_and_prev: Option<(f64, f64)> = None;
    for row in &file.rows {
        let t = file.number(row, time_col)?;
        let first = match first_and_prev {
            None => t,
            Some((first, prev)) => {
                if t <= prev {
                    return Err(time_err(
                        row,
                        format!("time {t} s does not increase (previous row: {prev} s)"),
                    ));
                }
                let shifted = t - first;
                if !(shifted.is_finite() && signal.time_s.last().is_none_or(|&p| shifted > p)) {
                    return Err(time_err(
                        row,
                        format!(
                            "time {t} s cannot be told apart from the previous row's {prev} s \
                             once counted from the first row's {first} s"
                        ),
                    ));
                }
                first
            }
        };
        first_and_prev = Some((first, t));
        signal.time_s.push(t - first);
        for ((col, _, scale), v) in columns.iter().zip(values.iter_mut()) {
            v.push(file.number(row, *col)? * scale);
        }
    }
    for ((_, dof, _), v) in columns.iter().zip(values) {
        signal.channels[dof.index()] = Some(v);
    }
    Ok(signal)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Signal, SignalError> {
        csv_signal(&CsvFile::parse("t.csv", text).map_err(SignalError::from)?)
    }

    #[test]
    fn units_are_converted_and_time_rezeroed() {
        let s = parse("time_s,roll_deg,heave_mm\n10,1,5\n10.5,2,-5\n11,0,0\n").unwrap();
        assert_eq!(s.time_s, vec![0.0, 0.5, 1.0]);
        assert!((s.channel(Dof::Roll).unwrap()[1] - 2f64.to_radians()).abs() < 1e-15);
        assert_eq!(s.channel(Dof::Heave).unwrap()[0], 0.005);
        assert!(s.channel(Dof::Pitch).is_none());
    }

    #[test]
    fn bad_files_name_line_and_column() {
        let e = parse("time_s,roll_deg\n0,1\n0.1,2\n0.1,3\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv: line 4, column 1 (`time_s`): time 0.1 s does not increase (previous row: 0.1 s)"
        );
        let e = parse("time_s,roll_deg\n0,1\n0.1,NaN\n").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("t.csv: line 3, column 2 (`roll_deg`)"),
            "{e}"
        );
        let e = parse("time_s,roll_furlong\n0,1\n").unwrap_err();
        assert!(
            e.to_string()
                .contains("line 1, column 2 (`roll_furlong`): unknown unit"),
            "{e}"
        );
        let e = parse("time_s,bounce_m\n0,1\n").unwrap_err();
        assert!(e.to_string().contains("unknown DOF `bounce`"), "{e}");
        let e = parse("time_s,roll_m\n0,1\n").unwrap_err();
        assert!(e.to_string().contains("does not fit roll"), "{e}");
        let e = parse("time_s,roll_deg,roll_rad\n0,1,1\n").unwrap_err();
        assert!(e.to_string().contains("already given"), "{e}");
        let e = parse("time_s,roll_deg\n0,1\n").unwrap_err();
        assert!(e.to_string().contains("1 data row(s)"), "{e}");
        let e = parse("").unwrap_err();
        assert!(e.to_string().contains("empty file"), "{e}");
        let e = parse("roll_deg\n1\n2\n").unwrap_err();
        assert!(e.to_string().contains("missing column `time_s`"), "{e}");
    }
}
