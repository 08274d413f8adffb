//! The report folder: `report.json`, `report.txt` and the plots.

use std::path::{Path, PathBuf};

use super::Analysis;
use super::error::{Error, Result};
use super::plot;

/// Name of the JSON report in the folder.
pub const REPORT_JSON: &str = "report.json";
/// Name of the text report in the folder.
pub const REPORT_TXT: &str = "report.txt";

/// The default report folder of a recording: `<name>-report/` next to it
/// (`runs/20261213T041500Z_roll.mcap` → `runs/20261213T041500Z_roll-report/`).
pub fn default_out_dir(recording: &Path) -> PathBuf {
    let stem = recording
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording".to_string());
    recording
        .parent()
        .unwrap_or_else(|| Path::new(""))
        .join(format!("{stem}-report"))
}

fn write(path: PathBuf, bytes: &[u8]) -> Result<PathBuf> {
    std::fs::write(&path, bytes).map_err(|source| Error::Write {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// Creates `dir` if needed and writes `report.json`, `report.txt` and, when the run has a
/// window, the plots (PNG and SVG each). Returns the files written, in that order. Existing
/// files of the same names are replaced.
pub fn write_dir(analysis: &Analysis, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|source| Error::CreateDir {
        path: dir.to_path_buf(),
        source,
    })?;
    let report = &analysis.report;
    let mut json = serde_json::to_vec_pretty(report)?;
    json.push(b'\n');
    let mut files = vec![
        write(dir.join(REPORT_JSON), &json)?,
        write(dir.join(REPORT_TXT), report.to_text().as_bytes())?,
    ];
    if let (Some(series), Some(window)) = (&analysis.series, &report.window) {
        let title = report.run.run_name.as_deref().unwrap_or("run");
        files.extend(plot::write_plots(
            dir,
            title,
            window.basis,
            series,
            analysis.spectrum.as_ref(),
        )?);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_folder_sits_next_to_the_recording() {
        assert_eq!(
            default_out_dir(Path::new("runs/20261213T041500Z_roll.mcap")),
            PathBuf::from("runs/20261213T041500Z_roll-report")
        );
        assert_eq!(
            default_out_dir(Path::new("a.mcap")),
            PathBuf::from("a-report")
        );
    }
}
