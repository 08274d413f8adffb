//! `rigctl model …`: the embedded boom-suspension model offline (modes, releases, runs).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{ArgGroup, Subcommand};
use rigd::config::RigConfig;
use rigd::physics::release::release_csv;
use rigd::physics::response::{ResponseFigures, analyse_free_response};
use rigd::physics::simulate::simulation_csv;
use rigd::physics::{
    BoomState, ModeProperties, MountSeries, SimulationSummary, SuspensionParams, free_response,
    heave_release_state, jacobian_modes, linear_modes, roll_release_state, simulate_series,
};
use rigd::signal::SignalSpec;
use rigd::signal::mount::pivot_motion;

#[derive(Subcommand, Debug)]
pub enum ModelCommand {
    /// Linearised natural frequency, damping ratio and damped period of the roll and
    /// vertical modes.
    Modes {
        /// Rig config (TOML) whose `[suspension]` section gives the parameters.
        #[arg(long)]
        rig: PathBuf,
        /// Parameter set replacing the config's: `initial` (paper Table 1) or `optimum`
        /// (Table 4); the config's geometry and overrides still apply.
        #[arg(long, value_name = "NAME")]
        params: Option<String>,
    },
    /// Free response after a release with the support frame fixed; CSV
    /// `time_s,boom_roll_deg,boom_disp_mm` to OUT (or stdout), a summary on stderr.
    #[command(group(ArgGroup::new("release").required(true).args(["roll_deg", "lift_mm"])))]
    Release {
        /// Rig config (TOML).
        #[arg(long)]
        rig: PathBuf,
        /// Parameter set replacing the config's (`initial` or `optimum`).
        #[arg(long, value_name = "NAME")]
        params: Option<String>,
        /// Roll release: boom tilted by this angle (left side up positive) and let go.
        #[arg(long, allow_negative_numbers = true)]
        roll_deg: Option<f64>,
        /// Heave release: boom centre raised this far up the rod and let go.
        #[arg(long, allow_negative_numbers = true)]
        lift_mm: Option<f64>,
        /// Length of the record.
        #[arg(long, default_value_t = 20.0)]
        duration_s: f64,
        /// Integration and output step.
        #[arg(long, default_value_t = 0.001)]
        dt_s: f64,
        /// Output CSV file (stdout if absent).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Boom response to a mount-motion file. Input CSV
    /// `time_s,mount_roll_deg,mount_sway_m,mount_heave_m` (motion of the pivot O, uniform
    /// time step; rates by central differences). Output: those columns plus
    /// `boom_roll_deg,boom_disp_mm` to OUT (or stdout). The summary (RMS, standard deviation,
    /// peak) goes to stdout when OUT is given, to stderr otherwise.
    Simulate {
        /// Rig config (TOML).
        #[arg(long)]
        rig: PathBuf,
        /// Parameter set replacing the config's (`initial` or `optimum`).
        #[arg(long, value_name = "NAME")]
        params: Option<String>,
        /// Mount motion: a CSV file (`time_s,mount_roll_deg,mount_sway_m,mount_heave_m`) or a
        /// drive-signal spec (`.toml`; the mount is the pivot at the rig config's
        /// `suspension.pivot_in_platform_m`, simulated at the rig's control rate).
        #[arg(long, value_name = "IN.csv|SPEC")]
        input: PathBuf,
        /// Output CSV file (stdout if absent).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: ModelCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        ModelCommand::Modes { rig, params } => modes(&rig, params.as_deref()),
        ModelCommand::Release {
            rig,
            params,
            roll_deg,
            lift_mm,
            duration_s,
            dt_s,
            out,
        } => {
            let (p, set) = load_params(&rig, params.as_deref())?;
            let initial = match (roll_deg, lift_mm) {
                (Some(deg), _) => roll_release_state(&p, deg.to_radians())?,
                (None, Some(mm)) => heave_release_state(&p, mm * 1e-3)?,
                (None, None) => anyhow::bail!("give --roll-deg or --lift-mm"),
            };
            let r = free_response(&p, initial, duration_s, dt_s)?;
            write_output(out.as_deref(), &release_csv(&r))?;
            let roll: Vec<f64> = r.roll_rad.iter().map(|v| v.to_degrees()).collect();
            let disp: Vec<f64> = r.disp_m.iter().map(|v| v * 1e3).collect();
            let figures = |x: &[f64]| {
                // Lobes below 1e-5 of the release offset are too small to describe.
                let floor = (1e-5 * x.first().map_or(0.0, |v| v.abs())).max(1e-9);
                analyse_free_response(x, dt_s, floor, 0.05)
            };
            if let Some(deg) = roll_deg {
                eprintln!(
                    "roll release from {deg}° ({set} set): s = {:.9} m, u0 = {:+.3} mm",
                    initial.s_m,
                    initial.displacement_m(&p) * 1e3
                );
                eprintln!("boom roll:\n{}", describe(&figures(&roll), "°", 4, true));
                eprintln!(
                    "boom displacement:\n{}",
                    describe(&figures(&disp), " mm", 3, false)
                );
            } else {
                eprintln!(
                    "heave release, raised {:.3} mm ({set} set)",
                    initial.displacement_m(&p) * 1e3
                );
                eprintln!(
                    "boom displacement:\n{}",
                    describe(&figures(&disp), " mm", 4, true)
                );
                eprintln!("boom roll:\n{}", describe(&figures(&roll), "°", 5, false));
            }
            Ok(ExitCode::SUCCESS)
        }
        ModelCommand::Simulate {
            rig,
            params,
            input,
            out,
            json,
        } => simulate(&rig, params.as_deref(), &input, out.as_deref(), json),
    }
}

/// Parameters from the rig config, with `--params` replacing the named set.
fn load_params(rig: &Path, set: Option<&str>) -> anyhow::Result<(SuspensionParams, String)> {
    let cfg = RigConfig::load(rig)?;
    let p = SuspensionParams::from_config_with_set(&cfg.suspension, set)
        .with_context(|| format!("{}: [suspension]", rig.display()))?;
    Ok((p, cfg.suspension.parameters_label(set)))
}

fn write_output(out: Option<&Path>, text: &str) -> anyhow::Result<()> {
    match out {
        Some(path) => {
            std::fs::write(path, text).with_context(|| format!("{}: cannot write", path.display()))
        }
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

fn modes(rig: &Path, set: Option<&str>) -> anyhow::Result<ExitCode> {
    let (p, label) = load_params(rig, set)?;
    let m = linear_modes(&p);
    let j = jacobian_modes(&p);
    println!("suspension parameters: {label}");
    println!(
        "  m = {} kg, I = {} kg·m², s0 = {} m, k_lat = {} N/m, c_lat = {} N·s/m, \
         k_vert = {} N/m, c_vert = {} N·s/m, h_A = {} m, w_A = {} m",
        p.mass_kg, p.inertia_kg_m2, p.s0_m, p.k_lat, p.c_lat, p.k_vert, p.c_vert, p.h_a_m, p.w_a_m
    );
    println!("mode      f_n (Hz)  zeta     omega_n (rad/s)  f_d (Hz)  T_d (s)  first overshoot");
    for (name, mode) in [("roll", &m.roll), ("vertical", &m.vertical)] {
        println!("{}", mode_row(name, mode));
    }
    let diff = [
        (m.roll.natural_freq_hz, j.roll.natural_freq_hz),
        (m.roll.damping_ratio, j.roll.damping_ratio),
        (m.vertical.natural_freq_hz, j.vertical.natural_freq_hz),
        (m.vertical.damping_ratio, j.vertical.damping_ratio),
    ]
    .iter()
    .map(|(a, b)| ((a - b) / a).abs())
    .fold(0.0, f64::max);
    println!(
        "check: numerical Jacobian of the nonlinear model: largest relative difference \
         {diff:.1e}, roll/vertical coupling {:.1e}",
        j.relative_coupling
    );
    Ok(ExitCode::SUCCESS)
}

fn mode_row(name: &str, m: &ModeProperties) -> String {
    let opt =
        |v: Option<f64>, digits: usize| v.map_or("-".to_string(), |v| format!("{v:.digits$}"));
    format!(
        "{name:<9} {:<9.5} {:<8.5} {:<16.5} {:<9} {:<8} {}",
        m.natural_freq_hz,
        m.damping_ratio,
        m.natural_freq_rad_per_s,
        opt(m.damped_freq_hz, 5),
        opt(m.damped_period_s, 3),
        m.first_overshoot
            .map_or("- (no oscillation)".to_string(), |v| format!(
                "{:.3} %",
                v * 100.0
            )),
    )
}

/// Human summary of a free-response record in `unit`, values to `digits` decimals. The
/// `primary` channel (the one released) also gets period, decrement and settling; the other
/// one is only driven through the coupling, so only its extrema mean something.
fn describe(f: &ResponseFigures, unit: &str, digits: usize, primary: bool) -> String {
    let mut lines = Vec::new();
    let x0 = f.initial_value;
    let extrema: Vec<String> = f
        .extrema
        .iter()
        .take(4)
        .map(|e| format!("{:+.digits$}{unit} ({:.3} s)", e.value, e.time_s))
        .collect();
    if !primary {
        lines.push(format!("  from {x0:+.digits$}{unit}"));
        if !extrema.is_empty() {
            lines.push(format!("  extrema {}", extrema.join(", ")));
        }
        if let Some(peak) = f.peak_extremum() {
            lines.push(format!(
                "  largest extremum {:+.digits$}{unit} at {:.3} s",
                peak.value, peak.time_s
            ));
        }
    } else {
        match f.first_extremum() {
            Some(e) => lines.push(format!(
                "  first overshoot {:+.digits$}{unit} at {:.3} s ({:.3} % of the release offset)",
                e.value,
                e.time_s,
                100.0 * e.value.abs() / x0.abs()
            )),
            None => lines.push("  no overshoot".to_string()),
        }
        if extrema.len() > 1 {
            lines.push(format!("  extrema {}", extrema.join(", ")));
        }
        if f.zero_crossings_s.is_empty() {
            lines.push("  no zero crossing".to_string());
        } else {
            let z: Vec<String> = f
                .zero_crossings_s
                .iter()
                .take(4)
                .map(|t| format!("{t:.3}"))
                .collect();
            lines.push(format!("  zero crossings {} s", z.join(", ")));
        }
        match f.damped_period_s {
            Some(t) if f.zero_crossings_s.len() >= 3 => {
                lines.push(format!("  damped period {t:.3} s ({:.3} Hz)", 1.0 / t));
            }
            _ => lines.push("  damped period - (fewer than three zero crossings)".to_string()),
        }
        match (f.log_decrement, f.damping_ratio) {
            (Some(d), Some(z)) => lines.push(format!("  log decrement {d:.3} → ζ {z:.3}")),
            _ => lines.push("  log decrement - (fewer than three extrema)".to_string()),
        }
    }
    if x0 != 0.0 {
        match f.settling_time_s {
            Some(t) => lines.push(format!(
                "  within 5 % of {:.3}{unit} after {t:.2} s",
                x0.abs()
            )),
            None => lines.push("  not within 5 % by the end of the record".to_string()),
        }
    }
    lines.join("\n")
}

fn simulate(
    rig: &Path,
    set: Option<&str>,
    input: &Path,
    out: Option<&Path>,
    json: bool,
) -> anyhow::Result<ExitCode> {
    let (p, label) = load_params(rig, set)?;
    let series = if input.extension().is_some_and(|e| e == "toml") {
        let cfg = RigConfig::load(rig)?;
        let trajectory = SignalSpec::load(input)?.build_at(cfg.control_rate_hz)?;
        pivot_motion(
            &trajectory,
            cfg.suspension.pivot_in_platform_m,
            &input.display().to_string(),
        )
        .with_context(|| input.display().to_string())?
    } else {
        MountSeries::read_csv(input)?
    };
    if let Some(first) = series.inputs().first() {
        let moving = first.roll_rad.abs() > 1e-6
            || first.roll_rate_rad_per_s.abs() > 1e-6
            || first.sway_rate_m_per_s.abs() > 1e-6
            || first.heave_rate_m_per_s.abs() > 1e-6;
        if moving {
            eprintln!(
                "{}: warning: the motion does not start level and at rest; the model starts \
                 at equilibrium, so expect a start transient (fade the input in)",
                input.display()
            );
        }
    }
    let run = simulate_series(&p, &series, BoomState::equilibrium(&p))
        .with_context(|| input.display().to_string())?;
    write_output(out, &simulation_csv(&series, &run))?;
    let summary = SimulationSummary::of(&series, &run)
        .with_context(|| format!("{}: no samples", input.display()))?;
    let text = if json {
        serde_json::to_string_pretty(&serde_json::json!({
            "parameters": label,
            "input": input.display().to_string(),
            "dt_s": series.dt_s,
            "summary": summary,
        }))?
    } else {
        let r = &summary.boom_roll_deg;
        let u = &summary.boom_disp_mm;
        format!(
            "{} samples, {:.3} s at dt {} s, parameters: {label}\n\
             boom roll (deg):          RMS {:.4}  std {:.4}  peak {:.4}\n\
             centre displacement (mm): RMS {:.3}  std {:.3}  peak {:.3}",
            summary.samples,
            summary.duration_s,
            series.dt_s,
            r.rms,
            r.std_dev,
            r.peak,
            u.rms,
            u.std_dev,
            u.peak
        )
    };
    if out.is_some() {
        println!("{text}");
    } else {
        eprintln!("{text}");
    }
    Ok(ExitCode::SUCCESS)
}
