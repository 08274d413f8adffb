//! Minimal CSV reading and writing for the engineer-facing batch tools.
//!
//! Only what the lab's files need: one header line, comma-separated fields, no quoting, blank
//! lines and `#` comment lines skipped. Every error names the file, the line (1-based) and the
//! column, so a bad row in a 100 000-line pose file is found at once.

use std::fmt::Write as _;
use std::path::Path;

/// What went wrong reading a CSV file; `file` is the name used in messages.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CsvError {
    /// The file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// File name as given.
        file: String,
        /// The operating system's reason.
        reason: String,
    },
    /// The file has no header line.
    #[error("{file}: empty file (no header line)")]
    Empty {
        /// File name as given.
        file: String,
    },
    /// A column the caller needs is absent from the header.
    #[error("{file}: line {line}: missing column `{column}` (header has: {header})")]
    MissingColumn {
        /// File name as given.
        file: String,
        /// Line of the header.
        line: usize,
        /// The column that was asked for.
        column: String,
        /// The header as found.
        header: String,
    },
    /// The same column name appears twice in the header.
    #[error("{file}: line {line}: duplicate column `{column}`")]
    DuplicateColumn {
        /// File name as given.
        file: String,
        /// Line of the header.
        line: usize,
        /// The repeated name.
        column: String,
    },
    /// A data row has a different number of fields than the header.
    #[error("{file}: line {line}: expected {expected} fields, found {found}")]
    FieldCount {
        /// File name as given.
        file: String,
        /// Line of the row.
        line: usize,
        /// Fields in the header.
        expected: usize,
        /// Fields in the row.
        found: usize,
    },
    /// A field that must be a number is not one (or is not finite).
    #[error("{file}: line {line}, column {column_index} (`{column}`): {reason}: `{value}`")]
    BadNumber {
        /// File name as given.
        file: String,
        /// Line of the row.
        line: usize,
        /// 1-based column position.
        column_index: usize,
        /// Column name.
        column: String,
        /// The text found.
        value: String,
        /// Why it was refused.
        reason: &'static str,
    },
}

/// One data row with its source line number.
#[derive(Debug, Clone)]
pub struct CsvRow {
    /// 1-based line number in the file.
    pub line: usize,
    /// The fields, trimmed.
    pub fields: Vec<String>,
}

/// A parsed CSV file: header and rows, fields kept as text until a column is asked for.
#[derive(Debug, Clone)]
pub struct CsvFile {
    /// File name used in error messages.
    pub name: String,
    /// Line number of the header.
    pub header_line: usize,
    /// Column names, trimmed.
    pub headers: Vec<String>,
    /// Data rows.
    pub rows: Vec<CsvRow>,
}

fn is_skipped(line: &str) -> bool {
    let t = line.trim();
    t.is_empty() || t.starts_with('#')
}

impl CsvFile {
    /// Reads and parses the file at `path`.
    pub fn read(path: &Path) -> Result<Self, CsvError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| CsvError::Io {
            file: name.clone(),
            reason: e.to_string(),
        })?;
        Self::parse(&name, &text)
    }

    /// Parses CSV text; `name` is used in error messages.
    pub fn parse(name: &str, text: &str) -> Result<Self, CsvError> {
        let mut lines = text.lines().enumerate().filter(|(_, l)| !is_skipped(l));
        let (header_idx, header) = lines.next().ok_or_else(|| CsvError::Empty {
            file: name.to_string(),
        })?;
        let headers: Vec<String> = header
            .trim_start_matches('\u{feff}')
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        for (i, h) in headers.iter().enumerate() {
            if headers[..i].contains(h) {
                return Err(CsvError::DuplicateColumn {
                    file: name.to_string(),
                    line: header_idx + 1,
                    column: h.clone(),
                });
            }
        }
        let mut rows = Vec::new();
        for (idx, line) in lines {
            let fields: Vec<String> = line.split(',').map(|s| s.trim().to_string()).collect();
            if fields.len() != headers.len() {
                return Err(CsvError::FieldCount {
                    file: name.to_string(),
                    line: idx + 1,
                    expected: headers.len(),
                    found: fields.len(),
                });
            }
            rows.push(CsvRow {
                line: idx + 1,
                fields,
            });
        }
        Ok(Self {
            name: name.to_string(),
            header_line: header_idx + 1,
            headers,
            rows,
        })
    }

    /// Position of a column, if present.
    pub fn find(&self, column: &str) -> Option<usize> {
        self.headers.iter().position(|h| h == column)
    }

    /// Position of a column the caller requires.
    pub fn require(&self, column: &str) -> Result<usize, CsvError> {
        self.find(column).ok_or_else(|| CsvError::MissingColumn {
            file: self.name.clone(),
            line: self.header_line,
            column: column.to_string(),
            header: self.headers.join(","),
        })
    }

    /// Parses field `col` of `row` as a finite `f64`.
    pub fn number(&self, row: &CsvRow, col: usize) -> Result<f64, CsvError> {
        let text = &row.fields[col];
        let bad = |reason| CsvError::BadNumber {
            file: self.name.clone(),
            line: row.line,
            column_index: col + 1,
            column: self.headers[col].clone(),
            value: text.clone(),
            reason,
        };
        let v: f64 = text.parse().map_err(|_| bad("not a number"))?;
        if !v.is_finite() {
            return Err(bad("not a finite number"));
        }
        Ok(v)
    }

    /// Parses the named columns of every row as finite numbers, one `Vec` per column.
    pub fn numeric_columns(&self, columns: &[&str]) -> Result<Vec<Vec<f64>>, CsvError> {
        let idx: Vec<usize> = columns
            .iter()
            .map(|c| self.require(c))
            .collect::<Result<_, _>>()?;
        let mut out: Vec<Vec<f64>> = idx
            .iter()
            .map(|_| Vec::with_capacity(self.rows.len()))
            .collect();
        for row in &self.rows {
            for (k, &c) in idx.iter().enumerate() {
                out[k].push(self.number(row, c)?);
            }
        }
        Ok(out)
    }
}

/// Builds CSV text row by row; numbers are written in Rust's shortest round-trip form.
#[derive(Debug, Default)]
pub struct CsvWriter {
    text: String,
    fields_in_row: usize,
}

impl CsvWriter {
    /// Starts a file with the given header.
    pub fn with_header(columns: &[&str]) -> Self {
        let mut w = Self::default();
        w.text.push_str(&columns.join(","));
        w.text.push('\n');
        w
    }

    /// Appends a numeric field to the current row.
    pub fn number(&mut self, v: f64) -> &mut Self {
        self.sep();
        let _ = write!(self.text, "{v}");
        self
    }

    /// Appends an integer field to the current row.
    pub fn integer(&mut self, v: i64) -> &mut Self {
        self.sep();
        let _ = write!(self.text, "{v}");
        self
    }

    /// Appends a text field (must not contain commas or newlines) to the current row.
    pub fn text(&mut self, v: &str) -> &mut Self {
        self.sep();
        self.text.push_str(v);
        self
    }

    /// Ends the current row.
    pub fn end_row(&mut self) {
        self.text.push('\n');
        self.fields_in_row = 0;
    }

    /// The CSV text written so far.
    pub fn finish(self) -> String {
        self.text
    }

    fn sep(&mut self) {
        if self.fields_in_row > 0 {
            self.text.push(',');
        }
        self.fields_in_row += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_header_rows_and_skips_comments() {
        let f = CsvFile::parse("t.csv", "# c\na, b\n1,2\n\n3,4\n").unwrap();
        assert_eq!(f.headers, ["a", "b"]);
        assert_eq!(f.rows.len(), 2);
        assert_eq!(f.rows[1].line, 5);
        assert_eq!(
            f.numeric_columns(&["b", "a"]).unwrap(),
            vec![vec![2.0, 4.0], vec![1.0, 3.0]]
        );
    }

    #[test]
    fn errors_name_line_and_column() {
        let f = CsvFile::parse("t.csv", "a,b\n1,2\n3,x\n").unwrap();
        let e = f.numeric_columns(&["a", "b"]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv: line 3, column 2 (`b`): not a number: `x`"
        );
        let e = CsvFile::parse("t.csv", "a,b\n1,2,3\n").unwrap_err();
        assert_eq!(e.to_string(), "t.csv: line 2: expected 2 fields, found 3");
        let e = f.require("c").unwrap_err();
        assert!(e.to_string().contains("missing column `c`"), "{e}");
        let f = CsvFile::parse("t.csv", "a\nNaN\n").unwrap();
        assert!(matches!(
            f.numeric_columns(&["a"]),
            Err(CsvError::BadNumber { line: 2, .. })
        ));
        assert!(matches!(
            CsvFile::parse("t.csv", "\n# only\n"),
            Err(CsvError::Empty { .. })
        ));
    }

    #[test]
    fn writer_round_trips_numbers() {
        let mut w = CsvWriter::with_header(&["x", "ok"]);
        w.number(0.1 + 0.2).text("true").end_row();
        let text = w.finish();
        let f = CsvFile::parse("w", &text).unwrap();
        assert_eq!(f.numeric_columns(&["x"]).unwrap()[0][0], 0.1 + 0.2);
    }
}
