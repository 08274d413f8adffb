//! Report plots with plotters, each written as PNG and SVG from the same drawing code:
//!
//! * [`BOOM_ROLL`]: boom roll, IMU vs model, over the window (as the paper's figures 6, 15, 17);
//! * [`CENTRE_DISPLACEMENT`]: boom-centre displacement, LVDT vs model;
//! * [`PLATFORM_TRACKING`]: commanded vs measured platform roll (top) and heave (bottom);
//! * [`BOOM_ROLL_PSD`]: Welch power spectrum of the boom roll, measured and predicted, on a
//!   logarithmic axis.
//!
//! Text is drawn with the shipped DejaVu Sans (`assets/fonts/`), registered once as
//! `sans-serif`, so PNGs need no system fonts. Long series are thinned to the minimum and
//! maximum of each of [`MAX_POINTS`]/2 buckets, which keeps every peak visible; invalid
//! samples are left out.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::error::{Error, Result};
use super::series::{RollSpectrum, WindowSeries};
use super::types::WindowBasis;

/// File stem of the boom-roll time plot.
pub const BOOM_ROLL: &str = "boom_roll";
/// File stem of the centre-displacement time plot.
pub const CENTRE_DISPLACEMENT: &str = "centre_displacement";
/// File stem of the platform roll and heave tracking plot.
pub const PLATFORM_TRACKING: &str = "platform_tracking";
/// File stem of the boom-roll power-spectrum plot.
pub const BOOM_ROLL_PSD: &str = "boom_roll_psd";

/// Most points drawn per line.
pub const MAX_POINTS: usize = 4000;

/// Size of a one-panel plot, px.
pub const PLOT_SIZE_PX: (u32, u32) = (1200, 600);

/// Spectrum plots end here (or at Nyquist if lower): the boom and the excitation live below.
pub const PSD_MAX_HZ: f64 = 10.0;

/// The PSD axis spans this many decades below the largest value.
const PSD_DECADES: f64 = 8.0;

static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
const FONT_FAMILY: &str = "sans-serif";

const MEASURED: RGBColor = RGBColor(31, 119, 180);
const PREDICTED: RGBColor = RGBColor(214, 39, 40);
const COMMANDED: RGBColor = RGBColor(60, 60, 60);

/// Registers the shipped font with plotters, once per process.
fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok { Ok(()) } else { Err(Error::Font) }
}

struct Line<'a> {
    label: &'a str,
    color: RGBColor,
    x: &'a [f64],
    y: &'a [f64],
}

struct Panel<'a> {
    title: String,
    x_label: &'a str,
    y_label: &'a str,
    lines: Vec<Line<'a>>,
    log_y: bool,
}

/// The finite points of a line, thinned to at most [`MAX_POINTS`] by keeping each bucket's
/// minimum and maximum in time order.
fn thin(x: &[f64], y: &[f64], keep_positive: bool) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite() && (!keep_positive || **b > 0.0))
        .map(|(a, b)| (*a, *b))
        .collect();
    if pts.len() <= MAX_POINTS {
        return pts;
    }
    let bucket = pts.len().div_ceil(MAX_POINTS / 2);
    let mut out = Vec::with_capacity(MAX_POINTS);
    for chunk in pts.chunks(bucket) {
        let by_y = |a: &&(f64, f64), b: &&(f64, f64)| a.1.total_cmp(&b.1);
        let (Some(lo), Some(hi)) = (chunk.iter().min_by(by_y), chunk.iter().max_by(by_y)) else {
            continue;
        };
        if lo.0 <= hi.0 {
            out.extend([*lo, *hi]);
        } else {
            out.extend([*hi, *lo]);
        }
    }
    out
}

/// (min, max) of finite values, widened when empty or flat.
fn span(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
        return (lo - 1.0, hi + 1.0);
    }
    let margin = (hi - lo) * pad;
    (lo - margin, hi + margin)
}

fn draw_err<E: std::error::Error + Send + Sync>(
    e: plotters::drawing::DrawingAreaErrorKind<E>,
) -> String {
    e.to_string()
}

/// Draws one panel's lines on a chart already built (linear or log y).
macro_rules! draw_lines {
    ($chart:expr, $panel:expr, $lines:expr, $y_format:expr) => {{
        let mut chart = $chart;
        chart
            .configure_mesh()
            .y_label_formatter($y_format)
            .x_desc($panel.x_label)
            .y_desc($panel.y_label)
            .label_style((FONT_FAMILY, 14))
            .axis_desc_style((FONT_FAMILY, 16))
            .draw()
            .map_err(draw_err)?;
        for (line, pts) in $lines {
            let color = line.color;
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                .map_err(draw_err)?
                .label(line.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT_FAMILY, 14))
            .draw()
            .map_err(draw_err)?;
    }};
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel<'_>,
) -> std::result::Result<(), String> {
    let lines: Vec<(&Line<'_>, Vec<(f64, f64)>)> = panel
        .lines
        .iter()
        .map(|l| (l, thin(l.x, l.y, panel.log_y)))
        .collect();
    let all = || lines.iter().flat_map(|(_, p)| p.iter());
    let (x0, x1) = span(all().map(|p| p.0), 0.0);
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&panel.title, (FONT_FAMILY, 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(80);
    if panel.log_y {
        let hi = all().map(|p| p.1).fold(f64::MIN_POSITIVE, f64::max) * 2.0;
        let lo = hi * 10f64.powf(-PSD_DECADES);
        // Values below the axis are drawn on its floor rather than dropped.
        let lines = lines.iter().map(|(l, pts)| {
            let clamped: Vec<(f64, f64)> = pts.iter().map(|&(x, y)| (x, y.max(lo))).collect();
            (l, clamped)
        });
        let chart = builder
            .build_cartesian_2d(x0..x1, (lo..hi).log_scale())
            .map_err(draw_err)?;
        // Decades as 1e-3 rather than the axis's 0.0009999….
        draw_lines!(chart, panel, lines, &|v: &f64| format!("{v:.0e}"));
    } else {
        let (y0, y1) = span(all().map(|p| p.1), 0.08);
        let chart = builder
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err)?;
        let step = (y1 - y0) / 10.0;
        let decimals = (-step.log10().floor()).clamp(0.0, 6.0) as usize;
        draw_lines!(
            chart,
            panel,
            lines.iter().map(|(l, p)| (l, p.clone())),
            &|v: &f64| format!(
                "{:.*}",
                decimals,
                if v.abs() < step * 1e-6 { 0.0 } else { *v }
            )
        );
    }
    Ok(())
}

fn draw_figure<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    panels: &[Panel<'_>],
) -> std::result::Result<(), String> {
    root.fill(&WHITE).map_err(draw_err)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    root.present().map_err(draw_err)
}

/// Writes `<dir>/<stem>.png` and `<dir>/<stem>.svg`.
fn save(dir: &Path, stem: &str, size: (u32, u32), panels: &[Panel<'_>]) -> Result<Vec<PathBuf>> {
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let plot_err = |path: &Path| {
        let path = path.to_path_buf();
        move |reason| Error::Plot { path, reason }
    };
    draw_figure(BitMapBackend::new(&png, size).into_drawing_area(), panels)
        .map_err(plot_err(&png))?;
    draw_figure(SVGBackend::new(&svg, size).into_drawing_area(), panels).map_err(plot_err(&svg))?;
    Ok(vec![png, svg])
}

fn time_label(basis: WindowBasis) -> &'static str {
    match basis {
        WindowBasis::Running => "time since the running part began (s)",
        WindowBasis::Release => "time since the release (s)",
    }
}

/// Draws every plot of a window into `dir` (which must exist); returns the files written.
/// `title` heads each plot (e.g. the run name); the spectrum plot needs `spectrum`.
pub fn write_plots(
    dir: &Path,
    title: &str,
    basis: WindowBasis,
    series: &WindowSeries,
    spectrum: Option<&RollSpectrum>,
) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    let t = &series.time_s;
    let x_label = time_label(basis);
    let mut files = Vec::new();
    let boom = |what: &str, y_label, sensor, measured, predicted| Panel {
        title: format!("{title}: {what}, measured vs predicted"),
        x_label,
        y_label,
        lines: vec![
            Line {
                label: sensor,
                color: MEASURED,
                x: t,
                y: measured,
            },
            Line {
                label: "predicted (model)",
                color: PREDICTED,
                x: t,
                y: predicted,
            },
        ],
        log_y: false,
    };
    let roll = boom(
        "boom roll",
        "boom roll (deg)",
        "measured (IMU)",
        &series.roll_measured_deg,
        &series.roll_predicted_deg,
    );
    files.extend(save(dir, BOOM_ROLL, PLOT_SIZE_PX, &[roll])?);
    let disp = boom(
        "boom-centre displacement",
        "centre displacement (mm)",
        "measured (LVDT)",
        &series.disp_measured_mm,
        &series.disp_predicted_mm,
    );
    files.extend(save(dir, CENTRE_DISPLACEMENT, PLOT_SIZE_PX, &[disp])?);
    let platform = |what: &str, y_label, i: usize| Panel {
        title: format!("{title}: platform {what}, commanded vs measured"),
        x_label,
        y_label,
        lines: vec![
            Line {
                label: "commanded",
                color: COMMANDED,
                x: t,
                y: &series.commanded[i],
            },
            Line {
                label: "measured (FK)",
                color: MEASURED,
                x: t,
                y: &series.measured[i],
            },
        ],
        log_y: false,
    };
    let tracking = [
        platform("roll", "platform roll (deg)", 3),
        platform("heave", "platform heave (mm)", 2),
    ];
    let tall = (PLOT_SIZE_PX.0, PLOT_SIZE_PX.1 * 3 / 2);
    files.extend(save(dir, PLATFORM_TRACKING, tall, &tracking)?);
    if let Some(sp) = spectrum {
        let nyquist = series.rate_hz / 2.0;
        let upto = sp
            .freqs_hz
            .iter()
            .position(|&f| f > PSD_MAX_HZ.min(nyquist))
            .unwrap_or(sp.freqs_hz.len());
        // Bin 0 (DC) is left out: the mean is removed per segment.
        let f = &sp.freqs_hz[1.min(upto)..upto];
        let psd = Panel {
            title: format!(
                "{title}: boom-roll power spectrum (Welch, {}-sample Hann segments)",
                sp.segment_len
            ),
            x_label: "frequency (Hz)",
            y_label: "PSD (deg²/Hz)",
            lines: vec![
                Line {
                    label: "measured (IMU)",
                    color: MEASURED,
                    x: f,
                    y: &sp.measured[1.min(upto)..upto],
                },
                Line {
                    label: "predicted (model)",
                    color: PREDICTED,
                    x: f,
                    y: &sp.predicted[1.min(upto)..upto],
                },
            ],
            log_y: true,
        };
        files.extend(save(dir, BOOM_ROLL_PSD, PLOT_SIZE_PX, &[psd])?);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_extremes_and_bounds_the_count() {
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|k| k as f64).collect();
        let mut y: Vec<f64> = (0..n).map(|k| (k as f64 * 0.01).sin()).collect();
        y[54_321] = 7.0;
        y[12_345] = f64::NAN;
        let pts = thin(&x, &y, false);
        assert!(pts.len() <= MAX_POINTS, "{}", pts.len());
        assert!(pts.contains(&(54_321.0, 7.0)));
        assert!(pts.windows(2).all(|w| w[0].0 <= w[1].0), "time order");
        assert!(pts.iter().all(|p| p.1.is_finite()));
        let short = thin(&x[..10], &y[..10], false);
        assert_eq!(short.len(), 10);
        assert_eq!(thin(&[1.0, 2.0], &[0.0, 1.0], true), vec![(2.0, 1.0)]);
    }

    #[test]
    fn spans_are_padded_and_never_empty() {
        assert_eq!(span([1.0, 3.0].into_iter(), 0.5), (0.0, 4.0));
        assert_eq!(span([2.0, 2.0].into_iter(), 0.1), (1.0, 3.0));
        assert_eq!(span([f64::NAN].into_iter(), 0.1), (0.0, 1.0));
    }
}
