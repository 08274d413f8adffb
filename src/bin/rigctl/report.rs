//! `rigctl report` and `rigctl compare`: offline reports from MCAP recordings. The work is
//! done by `rigd::report`; this file parses arguments and prints.
//!
//! Exit codes: 0 ok (a report with warnings, e.g. a cut-short recording, is still a report);
//! 1 a recording cannot be read (unreadable, not MCAP); 2 the report folder cannot be written.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Subcommand;
use rigd::report::{self, Analysis};

#[derive(Subcommand, Debug)]
pub enum ReportCommand {
    /// Offline report of one recording: boom figures, tracking, timing, drops, events, plots.
    ///
    /// The paper's boom figures (RMS, std dev, peak; RMSE and correlation sim vs measured)
    /// over the running part, or the release window of a release test; platform tracking,
    /// loop timing, drops, metadata and events. Prints a table (or JSON) and writes
    /// report.json, report.txt and PNG + SVG plots into the report folder.
    Report {
        /// The MCAP recording.
        recording: PathBuf,
        /// Report folder (default: `<name>-report/` next to the recording).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Print the report as JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Two recordings side by side, with the percent change of every figure (B vs A).
    ///
    /// E.g. the initial against the re-tuned suspension: the paper's RMS boom roll
    /// 0.704° → 0.6001° is −14.76 %.
    Compare {
        /// The reference recording.
        run_a: PathBuf,
        /// The recording compared with it.
        run_b: PathBuf,
        /// Print the comparison as JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
}

/// Reads and analyses a recording; a bad input is printed and mapped to exit code 1.
fn open(path: &PathBuf) -> Result<Analysis, ExitCode> {
    report::open(path).map_err(|e| {
        eprintln!("rigctl: {e}");
        ExitCode::from(1)
    })
}

fn print(text: &str) -> anyhow::Result<()> {
    std::io::stdout()
        .write_all(text.as_bytes())
        .context("cannot write to stdout")
}

fn json_line(value: &impl serde::Serialize) -> anyhow::Result<String> {
    let mut s = serde_json::to_string_pretty(value).context("cannot encode JSON")?;
    s.push('\n');
    Ok(s)
}

pub fn run(cmd: ReportCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        ReportCommand::Report {
            recording,
            out,
            json,
        } => {
            let analysis = match open(&recording) {
                Ok(a) => a,
                Err(code) => return Ok(code),
            };
            let dir = out.unwrap_or_else(|| report::default_out_dir(&recording));
            let files = report::write_dir(&analysis, &dir)
                .with_context(|| format!("cannot write the report folder {}", dir.display()))?;
            if json {
                print(&json_line(&analysis.report)?)?;
            } else {
                print(&analysis.report.to_text())?;
            }
            eprintln!("wrote {} file(s) to {}:", files.len(), dir.display());
            for f in &files {
                eprintln!("  {}", f.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        ReportCommand::Compare { run_a, run_b, json } => {
            let a = match open(&run_a) {
                Ok(a) => a,
                Err(code) => return Ok(code),
            };
            let b = match open(&run_b) {
                Ok(b) => b,
                Err(code) => return Ok(code),
            };
            let comparison = report::compare(&a.report, &b.report);
            if json {
                print(&json_line(&comparison)?)?;
            } else {
                print(&comparison.to_text())?;
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
