//! Integration tests of the drive-signal module against the numbers of the project notes.

// Test helpers outside #[test] fns fail loudly on broken fixtures; that is the point.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use nalgebra::Complex;
use rigd::physics::vehicle::SprayerVehicle;
use rigd::signal::fft::fft_in_place;
use rigd::signal::road::{RoadClass, TwoTrackProfile, coherence};
use rigd::signal::{Dof, SignalError, SignalSpec};

fn spec(text: &str) -> Result<SignalSpec, SignalError> {
    SignalSpec::from_toml_str("t.toml", text, Path::new("."))
}

/// Samples a two-track profile over one period with `n` points by inverse FFT of its
/// harmonics.
fn sampled_profile(p: &TwoTrackProfile, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut left = vec![Complex::new(0.0, 0.0); n];
    let mut right = left.clone();
    for h in &p.harmonics {
        let k = (h.wavenumber_per_m * p.length_m).round() as usize;
        assert!(k < n / 2);
        let (zl, zr) = h.complex_amplitudes();
        left[k] = zl * 0.5;
        left[n - k] = zl.conj() * 0.5;
        right[k] = zr * 0.5;
        right[n - k] = zr.conj() * 0.5;
    }
    fft_in_place(&mut left, true).unwrap();
    fft_in_place(&mut right, true).unwrap();
    (
        left.iter().map(|c| c.re).collect(),
        right.iter().map(|c| c.re).collect(),
    )
}

#[test]
fn iso8608_profile_has_slope_two_and_the_class_level() {
    let length_m = 400.0;
    let n = 8192; // Δx ≈ 0.049 m: Nyquist 10 c/m, above the 2.83 c/m band edge.
    let seeds = 8;
    let bins = (2.83 * length_m) as usize + 1;
    let mut psd = vec![0.0; bins];
    for seed in 0..seeds {
        let p =
            TwoTrackProfile::synthesize(RoadClass::D, length_m, 2.0, 0.011, 2.83, seed).unwrap();
        let (left, _) = sampled_profile(&p, n);
        // Spot-check the FFT sampling against the direct sum.
        let (l, _) = p.heights_at(17.0 * length_m / n as f64);
        assert!((l - left[17]).abs() < 1e-12);
        let mut x: Vec<Complex<f64>> = left.iter().map(|v| Complex::new(*v, 0.0)).collect();
        fft_in_place(&mut x, false).unwrap();
        let dn = 1.0 / length_m;
        for (k, p) in psd.iter_mut().enumerate().skip(1) {
            // One-sided PSD of a periodic record: 2|X_k/N|² / Δn.
            *p += 2.0 * (x[k] / n as f64).norm_sqr() / dn / seeds as f64;
        }
    }
    // Octave-band means, regressed in log-log: slope −w.
    let mut pts = Vec::new();
    let mut lo = 0.0125;
    while lo * 2.0 <= 2.83 {
        let (mut s, mut c) = (0.0, 0.0);
        for (k, p) in psd.iter().enumerate() {
            let nk = k as f64 / length_m;
            if nk >= lo && nk < 2.0 * lo {
                s += p;
                c += 1.0;
            }
        }
        // Band mean of n⁻² over [lo, 2lo] is 1/(2 lo²): the matching centre is lo·√2.
        pts.push(((lo * 2f64.sqrt()).ln(), (s / c).ln()));
        lo *= 2.0;
    }
    let m = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / m,
        pts.iter().map(|p| p.1).sum::<f64>() / m,
    );
    let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    assert!((slope + 2.0).abs() < 0.05, "PSD slope {slope}, expected −2");
    let level_at_n0 = (my + 2.0 * (mx - 0.1f64.ln())).exp();
    assert!(
        (level_at_n0 / 1024e-6 - 1.0).abs() < 0.1,
        "G_d(n0) = {level_at_n0:e} m³, class D is 1024e-6"
    );
}

#[test]
fn iso8608_profile_rms_matches_the_theoretical_table() {
    // §10.2: over 0.011–2.83 c/m, A 3.8, B 7.6, C 15.2, D 30.5, E 60.9 mm.
    let length_m = 4000.0; // Δn = 0.00025 c/m: the sum approximates the integral well.
    let n = 1 << 15;
    for (class, mm) in [
        (RoadClass::A, 3.8),
        (RoadClass::B, 7.6),
        (RoadClass::C, 15.2),
        (RoadClass::D, 30.5),
        (RoadClass::E, 60.9),
    ] {
        let p = TwoTrackProfile::synthesize(class, length_m, 2.0, 0.011, 2.83, 5).unwrap();
        let (left, right) = sampled_profile(&p, n);
        for track in [&left, &right] {
            let rms_mm = (track.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt() * 1e3;
            assert!(
                (rms_mm / mm - 1.0).abs() < 0.03,
                "{class:?}: rms {rms_mm:.2} mm, table {mm} mm"
            );
        }
    }
}

#[test]
fn two_track_coherence_at_two_metres_matches_the_table() {
    let length_m = 200.0;
    let n = 1024;
    let seeds = 64;
    let table = [
        (0.02, 0.936),
        (0.05, 0.769),
        (0.1, 0.5),
        (0.2, 0.183),
        (0.3, 0.061),
    ];
    let mut cross = vec![0.0; table.len()];
    let mut auto = vec![0.0; table.len()];
    for seed in 0..seeds {
        let p = TwoTrackProfile::synthesize(RoadClass::C, length_m, 2.0, 0.01, 0.6, seed).unwrap();
        let xs: Vec<f64> = (0..n).map(|i| i as f64 * length_m / n as f64).collect();
        let (l, r): (Vec<f64>, Vec<f64>) = xs.iter().map(|&x| p.heights_at(x)).unzip();
        let mut fl: Vec<Complex<f64>> = l.iter().map(|v| Complex::new(*v, 0.0)).collect();
        let mut fr: Vec<Complex<f64>> = r.iter().map(|v| Complex::new(*v, 0.0)).collect();
        fft_in_place(&mut fl, false).unwrap();
        fft_in_place(&mut fr, false).unwrap();
        for (i, (nt, _)) in table.iter().enumerate() {
            // The two bins nearest the table wavenumber (γ varies little across them).
            let k = (nt * length_m).round() as usize;
            for k in [k, k + 1] {
                cross[i] += (fl[k] * fr[k].conj()).re;
                auto[i] += 0.5 * (fl[k].norm_sqr() + fr[k].norm_sqr());
            }
        }
    }
    for (i, (nt, g)) in table.iter().enumerate() {
        let est = cross[i] / auto[i];
        let model = 0.5 * (coherence(*nt, 2.0) + coherence(nt + 1.0 / length_m, 2.0));
        assert!(
            (est - model).abs() < 0.05,
            "n = {nt}: estimated γ {est:.3}, model {model:.3}"
        );
        assert!((coherence(*nt, 2.0) - g).abs() < 1e-3);
    }
}

#[test]
fn sprayer_vehicle_modes_are_the_documented_ones() {
    let m = SprayerVehicle::REFERENCE.modes();
    assert!((m.heave_hz - 1.80).abs() < 0.005 && (m.heave_damping_ratio - 0.081).abs() < 5e-4);
    assert!((m.roll_hz - 0.90).abs() < 0.005 && (m.roll_damping_ratio - 0.046).abs() < 5e-4);
}

#[test]
fn road_drive_mount_motion_doubles_per_class_and_includes_the_lateral_swing() {
    let text = |class: &str| {
        format!(
            "[source]\nkind = \"synthetic\"\nduration_s = 60\n[[source.components]]\nkind = \"iso8608_road\"\nclass = \"{class}\"\nspeed_km_per_h = 7\nseed = 4\n"
        )
    };
    let c = spec(&text("C")).unwrap().build().unwrap();
    let d = spec(&text("D")).unwrap().build().unwrap();
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    let ratio = rms(d.column(Dof::Roll)) / rms(c.column(Dof::Roll));
    assert!((ratio - 2.0).abs() < 1e-9, "roll ratio D/C = {ratio}");
    // y_v = −H sin φ with H = 2.2 m (control point at the {P} origin).
    for k in (0..d.len()).step_by(997) {
        let roll = d.column(Dof::Roll)[k];
        assert!((d.column(Dof::Sway)[k] + 2.2 * roll.sin()).abs() < 1e-12);
    }
    // Faded in over 5 s from rest.
    assert_eq!(d.column(Dof::Roll)[0], 0.0);
    assert_eq!(d.column(Dof::Heave)[0], 0.0);
    assert!(d.driven[Dof::Roll.index()] && !d.driven[Dof::Pitch.index()]);
}

#[test]
fn control_point_conversion_rolls_about_the_pivot() {
    let s = spec(
        "control_point_in_platform_m = [0.0, 0.0, 1.0]\n[source]\nkind = \"synthetic\"\nduration_s = 10\n[[source.components]]\nkind = \"step\"\ndof = \"roll\"\namplitude_deg = 5\nstart_s = 1\nrise_time_s = 2\n",
    )
    .unwrap();
    let tr = s.build().unwrap();
    let end = tr.pose_at(tr.len() - 1);
    let r = 5f64.to_radians();
    assert!((end.roll_rad - r).abs() < 1e-12);
    // The pivot 1 m above the {P} origin stays put: the origin swings by sin r, drops by 1 − cos r.
    assert!((end.sway_m - r.sin()).abs() < 1e-12, "{}", end.sway_m);
    assert!((end.heave_m - (1.0 - r.cos())).abs() < 1e-12);
    let pivot = end.origin_in_base(0.0) + end.rotation() * nalgebra::Vector3::new(0.0, 0.0, 1.0);
    assert!((pivot - nalgebra::Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-12);
}

#[test]
fn zero_phase_lowpass_in_a_chain_halves_a_sine_at_the_cutoff_without_lag() {
    let tr = spec(
        "[source]\nkind = \"synthetic\"\nduration_s = 40\n[[source.components]]\nkind = \"sine\"\ndof = \"heave\"\namplitude_m = 0.02\nfrequency_hz = 2.0\n[[steps]]\nkind = \"lowpass\"\norder = 4\ncutoff_hz = 2.0\n",
    )
    .unwrap()
    .build()
    .unwrap();
    let h = tr.column(Dof::Heave);
    // Interior: 0.02 · |H(fc)|² = 0.01, peaks at the sine's own peak times (t = 0.125 + k/2).
    for k in 20..60 {
        let t_peak = 0.125 + k as f64 * 0.5;
        let i = (t_peak * 500.0).round() as usize;
        let window = &h[i - 50..=i + 50];
        let (j, v) = window
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap();
        assert_eq!(j, 50, "peak shifted by {} samples", j as i64 - 50);
        assert!((v - 0.01).abs() < 1e-4, "peak {v}");
    }
}

#[test]
fn spec_errors_name_file_line_and_key() {
    let e = spec("[source]\nkind = \"synthetic\"\nduration_s = 5\n[[source.components]]\nkind = \"sine\"\ndof = \"roll\"\namplitude_m = 1\nfrequency_hz = 1\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "t.toml:4: source.components[0].amplitude_m: does not fit roll; give `amplitude_deg` instead"
    );
    let e = spec("[source]\nkind = \"csv\"\nfile = \"x.csv\"\n\n[[steps]]\nkind = \"lowpass\"\norder = 4\ncutof_hz = 5\n").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("t.toml:5:1: unknown field `cutof_hz`"),
        "{e}"
    );
    let e = spec("[source]\nkind = \"csv\"\nfile = \"x.csv\"\n[[steps]]\nkind = \"smooth\"\n")
        .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("t.toml:5:8: unknown variant `smooth`, expected one of"),
        "{e}"
    );
    let e = spec("[source]\nkind = \"mcap\"\n").unwrap_err();
    assert!(e.to_string().contains("unknown variant `mcap`"), "{e}");
    let e = spec("[source]\nkind = \"csv\"\nfile = \"x.csv\"\nduration_s = 3\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "t.toml:1: source.duration_s: applies only to synthetic sources, not kind = \"csv\""
    );
    let e = spec("[source]\nkind = \"csv\"\nfile = \"x.csv\"\n[[steps]]\nkind = \"detrend\"\n[[steps]]\nkind = \"highpass\"\norder = 12\ncutoff_hz = 0.1\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "t.toml:6: steps[1].order: = 12 must lie in 1..=10"
    );
    let e = spec("rate = 500\n[source]\nkind = \"csv\"\nfile = \"x.csv\"\n").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("t.toml:1:1: unknown field `rate`"),
        "{e}"
    );
    let e = spec("[source]\nkind = \"synthetic\"\nduration_s = 5\n[[source.components]]\nkind = \"sine\"\ndof = \"bounce\"\namplitude_m = 1\nfrequency_hz = 1\n").unwrap_err();
    assert!(
        e.to_string()
            .contains("source.components[0].dof: unknown DOF `bounce`"),
        "{e}"
    );
}

#[test]
fn step_errors_name_the_step_and_its_line() {
    let e = spec("[source]\nkind = \"synthetic\"\nduration_s = 5\n[[source.components]]\nkind = \"sine\"\ndof = \"roll\"\namplitude_deg = 1\nfrequency_hz = 1\n\n[[steps]]\nkind = \"lowpass\"\norder = 2\ncutoff_hz = 400\n")
        .unwrap()
        .build()
        .unwrap_err();
    assert!(
        e.to_string().starts_with("t.toml:10: steps[0] (lowpass): cutoff 400 Hz must lie strictly between 0 and the Nyquist frequency 250 Hz"),
        "{e}"
    );
    let e = spec("[source]\nkind = \"synthetic\"\nduration_s = 5\n[[source.components]]\nkind = \"sine\"\ndof = \"roll\"\namplitude_deg = 1\nfrequency_hz = 1\n\n[[steps]]\nkind = \"scale\"\ndofs = [\"heave\"]\nfactor = 2\n")
        .unwrap()
        .build()
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "t.toml:10: steps[0] (scale): dofs lists `heave`, which the signal does not drive"
    );
}

#[test]
fn csv_source_resolves_against_the_spec_folder_and_resamples() {
    let dir = std::env::temp_dir().join(format!("rigd-signal-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("logs")).unwrap();
    let mut csv = String::from("time_s,roll_deg,heave_mm\n");
    for k in 0..=400 {
        let t = k as f64 / 40.0;
        let w = std::f64::consts::TAU * 0.5 * t;
        csv.push_str(&format!(
            "{},{},{}\n",
            100.0 + t,
            2.0 * w.sin(),
            30.0 * w.cos()
        ));
    }
    std::fs::write(dir.join("logs/run.csv"), csv).unwrap();
    let spec_path = dir.join("replay.toml");
    std::fs::write(
        &spec_path,
        "rate_hz = 500\n[source]\nkind = \"csv\"\nfile = \"logs/run.csv\"\n",
    )
    .unwrap();
    let tr = SignalSpec::load(&spec_path).unwrap().build().unwrap();
    assert_eq!(tr.len(), 5001);
    for k in (0..tr.len()).step_by(37) {
        let w = std::f64::consts::TAU * 0.5 * tr.time_s[k];
        assert!((tr.column(Dof::Roll)[k].to_degrees() - 2.0 * w.sin()).abs() < 2e-4);
        assert!((tr.column(Dof::Heave)[k] - 0.03 * w.cos()).abs() < 3e-6);
    }
    std::fs::write(
        dir.join("logs/run.csv"),
        "time_s,roll_deg\n0,1\n0.1,2\n0.05,3\n",
    )
    .unwrap();
    let e = SignalSpec::load(&spec_path).unwrap().build().unwrap_err();
    let expected = format!(
        "{}: line 4, column 1 (`time_s`)",
        dir.join("logs/run.csv").display()
    );
    assert!(e.to_string().starts_with(&expected), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

mod sbg {
    use super::*;
    use rigd::drivers::sbg::{EkfEuler, Log, ShipMotion, ShipMotionStatus, SolutionStatus, encode};
    use rigd::signal::field_log::{FieldLogConfig, synthetic_field_log};
    use rigd::signal::steps::detrend;

    fn temp_dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("rigd-signal-sbg-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn euler(t_us: u32, roll: f64, pitch: f64, status: u32) -> Log {
        Log::EkfEuler(EkfEuler {
            time_stamp_us: t_us,
            roll_rad: roll,
            pitch_rad: pitch,
            yaw_rad: 0.3,
            roll_acc_rad: 0.001,
            pitch_acc_rad: 0.001,
            yaw_acc_rad: 0.01,
            solution_status: SolutionStatus(status),
            mag_declination_rad: f64::NAN,
            mag_inclination_rad: f64::NAN,
        })
    }

    fn ship(t_us: u32, heave_down: f64, status: u16) -> Log {
        Log::ShipMotion(ShipMotion {
            time_stamp_us: t_us,
            heave_period_s: 0.0,
            surge_m: 0.0,
            sway_m: 0.0,
            heave_m: heave_down,
            accel_x_m_per_s2: 0.0,
            accel_y_m_per_s2: 0.0,
            accel_z_m_per_s2: 0.0,
            vel_x_m_per_s: 0.0,
            vel_y_m_per_s: 0.0,
            vel_z_m_per_s: 0.0,
            status: ShipMotionStatus(status),
        })
    }

    /// A 4 s capture at 200 Hz (EKF) / 50 Hz (ship motion), constant attitude and heave,
    /// with EKF records `bad` flagged not ATTITUDE_VALID.
    fn capture(bad: std::ops::Range<usize>) -> Vec<u8> {
        let mut bytes = Vec::new();
        for k in 0..800usize {
            let t = 1_000_000 + 5000 * k as u32;
            let status = if bad.contains(&k) {
                0x0000_2D04
            } else {
                0x0000_2D34
            };
            encode::log_frame(&euler(t, 0.1, 0.05, status), &mut bytes);
            if k % 4 == 0 {
                encode::log_frame(&ship(t, 0.02, 1), &mut bytes);
            }
        }
        bytes
    }

    fn spec_for(dir: &Path, extra: &str) -> SignalSpec {
        let p = dir.join("s.toml");
        std::fs::write(
            &p,
            format!("[source]\nkind = \"sbg\"\nfile = \"c.sbg\"\n{extra}\n"),
        )
        .unwrap();
        SignalSpec::load(&p).unwrap()
    }

    #[test]
    fn roll_is_kept_pitch_and_heave_are_negated() {
        let dir = temp_dir("signs");
        std::fs::write(dir.join("c.sbg"), capture(0..0)).unwrap();
        let tr = spec_for(&dir, "").build().unwrap();
        let p = tr.pose_at(700);
        // SBG roll +0.1 (left side up) = rig roll +0.1; SBG pitch +0.05 (nose up) = rig
        // pitch −0.05 (rig positive is nose down); SHIP_MOTION heave +0.02 down = −0.02 up.
        assert!((p.roll_rad - f64::from(0.1f32)).abs() < 1e-9);
        assert!((p.pitch_rad + f64::from(0.05f32)).abs() < 1e-9);
        assert!((p.heave_m + f64::from(0.02f32)).abs() < 1e-9);
        assert_eq!(p.yaw_rad, 0.0);
        // Spans the records where every channel is usable: up to the last SHIP_MOTION (3.98 s).
        assert!((tr.duration_s() - 3.98).abs() < 1e-9, "{}", tr.duration_s());
        // The mounting: swap and invert, then subtract the level reading.
        let tr = spec_for(
            &dir,
            "dofs = [\"roll\", \"pitch\"]\n[source.mounting]\nswap_roll_pitch = true\ninvert_roll = true\nroll_offset_deg = 1.0\n",
        )
        .build()
        .unwrap();
        let p = tr.pose_at(100);
        assert!((p.roll_rad - (f64::from(0.05f32) - 1f64.to_radians())).abs() < 1e-9);
        assert!((p.pitch_rad - f64::from(0.1f32)).abs() < 1e-9);
        assert!(!tr.driven[Dof::Heave.index()]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unusable_attitude_is_bridged_up_to_max_gap_and_refused_beyond() {
        let dir = temp_dir("gaps");
        // 30 records (0.15 s) not usable: bridged; the wrong values in them are not used.
        let mut bytes = Vec::new();
        for k in 0..800usize {
            let t = 1_000_000 + 5000 * k as u32;
            let (roll, status) = if (300..330).contains(&k) {
                (0.5, 0x0000_2D04)
            } else {
                (0.001 * k as f64, 0x0000_2D34)
            };
            encode::log_frame(&euler(t, roll, 0.0, status), &mut bytes);
        }
        std::fs::write(dir.join("c.sbg"), &bytes).unwrap();
        let s = spec_for(&dir, "dofs = [\"roll\"]\nmax_gap_s = 0.25")
            .processed_signal(500.0)
            .unwrap();
        let roll = s.channel(Dof::Roll).unwrap();
        for (k, r) in roll.iter().enumerate().take(335).skip(295) {
            assert!((r - 0.001 * k as f64).abs() < 1e-6, "record {k}: {r}");
        }
        // The same gap with max_gap_s = 0.1 is refused, naming channel, time and length.
        let e = spec_for(&dir, "dofs = [\"roll\"]\nmax_gap_s = 0.1")
            .build()
            .unwrap_err();
        let c = dir.join("c.sbg").display().to_string();
        assert_eq!(
            e.to_string(),
            format!(
                "{c}: roll (EKF_EULER): no usable sample for 0.155 s from t = 1.495 s (longest bridged gap max_gap_s = 0.1 s)"
            )
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn heave_is_used_only_once_valid() {
        let dir = temp_dir("heave");
        let mut bytes = Vec::new();
        for k in 0..800usize {
            let t = 1_000_000 + 5000 * k as u32;
            encode::log_frame(&euler(t, 0.0, 0.0, 0x0000_2D34), &mut bytes);
            if k % 4 == 0 {
                let valid = if k >= 200 { 1 } else { 0 };
                // Unconverged heave carries a large wrong value.
                let h = if valid == 1 { 0.01 } else { 0.5 };
                encode::log_frame(&ship(t, h, valid), &mut bytes);
            }
        }
        std::fs::write(dir.join("c.sbg"), &bytes).unwrap();
        let tr = spec_for(&dir, "").build().unwrap();
        // The first second (heave not converged) is dropped from every channel.
        assert!((tr.duration_s() - 2.98).abs() < 1e-9, "{}", tr.duration_s());
        assert!(
            tr.column(Dof::Heave)
                .iter()
                .all(|h| (h + 0.01).abs() < 1e-7)
        );
        std::fs::write(dir.join("c.sbg"), b"not a capture at all").unwrap();
        let e = spec_for(&dir, "").build().unwrap_err();
        assert!(e.to_string().contains("no sbgECom log found"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn synthetic_field_log_replay_recovers_the_mount_motion() {
        let dir = temp_dir("field");
        let cfg = FieldLogConfig::hongze_stand_in(60.0, 11);
        let log = synthetic_field_log(&cfg).unwrap();
        std::fs::write(dir.join("c.sbg"), log.to_sbg_bytes()).unwrap();
        let chain = "dofs = [\"roll\", \"heave\"]\n[[steps]]\nkind = \"detrend\"\n[[steps]]\nkind = \"lowpass\"\norder = 4\ncutoff_hz = 5.0\n";
        let s = spec_for(&dir, chain).processed_signal(500.0).unwrap();
        // Heave converges after 2 s: the replay starts there, on the 200 Hz EKF grid, and
        // ends at the last SHIP_MOTION record (EKF record 11 996).
        let offset = 400;
        let n = s.len();
        assert_eq!(n, 11_997 - offset);
        let mut truth: Vec<f64> = log.truth_roll_rad[offset..offset + n].to_vec();
        let t: Vec<f64> = s.time_s.clone();
        detrend(&t, &mut truth);
        let roll = s.channel(Dof::Roll).unwrap();
        let rms = |x: &mut dyn Iterator<Item = f64>| {
            let v: Vec<f64> = x.collect();
            (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt()
        };
        let err = rms(&mut roll.iter().zip(&truth).map(|(a, b)| a - b));
        let level = rms(&mut truth.iter().copied());
        // Bias, drift and the invalid stretch's wrong values are gone; what is left is
        // low-passed IMU noise and the truth's own content above 5 Hz.
        assert!(
            err.to_degrees() < 0.02,
            "roll error {:.4}° rms",
            err.to_degrees()
        );
        assert!(
            level.to_degrees() > 0.3,
            "roll level {:.3}°",
            level.to_degrees()
        );
        let worst = roll
            .iter()
            .zip(&truth)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            worst.to_degrees() < 0.1,
            "worst roll error {:.3}°",
            worst.to_degrees()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

mod preflight {
    use super::*;
    use rigd::config::RigConfig;
    use rigd::kinematics::Hexapod;
    use rigd::signal::Trajectory;
    use rigd::signal::preflight::{Check, preflight};

    fn lab() -> RigConfig {
        RigConfig::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("rig-configs/lab-hexapod.toml"))
            .unwrap()
    }

    fn build(text: &str) -> Trajectory {
        spec(text).unwrap().build().unwrap()
    }

    #[test]
    fn out_of_stroke_pose_is_reported_with_the_right_legs_times_and_lengths() {
        // Smoothly to roll 15° with heave 0.2 m (kinematics notes, example 8: L2:max;L3:max),
        // then hold.
        let tr = build(
            "[source]\nkind = \"synthetic\"\nduration_s = 20\n[[source.components]]\nkind = \"step\"\ndof = \"roll\"\namplitude_deg = 15\nstart_s = 1\nrise_time_s = 10\n[[source.components]]\nkind = \"step\"\ndof = \"heave\"\namplitude_m = 0.2\nstart_s = 1\nrise_time_s = 10\n",
        );
        let cfg = lab();
        let report = preflight(&tr, &cfg);
        assert!(!report.passed());
        // Spans come by start time: leg 3 crosses 2.00 m first.
        let checks: Vec<Check> = report.violations.iter().map(|v| v.check).collect();
        assert_eq!(checks, vec![Check::LegMax(3), Check::LegMax(2)], "{report}");
        let hex = Hexapod::from_config(&cfg);
        for (v, leg, worst) in [
            (&report.violations[1], 1, 2.049864),
            (&report.violations[0], 2, 2.122358),
        ] {
            // Starts at the first sample beyond 2.00 m, runs to the end, worst as in the notes.
            let k = (v.start_s * tr.rate_hz).round() as usize;
            assert!(hex.inverse(&tr.pose_at(k))[leg] > 2.0);
            assert!(hex.inverse(&tr.pose_at(k - 1))[leg] <= 2.0);
            assert!(v.start_s > 1.0 && v.start_s < 11.0);
            assert_eq!(v.end_s, 20.0);
            assert_eq!(v.samples, tr.len() - k);
            assert_eq!(v.limit, 2.0);
            assert!((v.worst.unwrap() - worst).abs() < 1e-6, "{v}");
        }
        let text = report.to_string();
        assert!(
            text.contains("leg 2     leg length ≤ max 2.0000 m: worst 2.0499 m"),
            "{text}"
        );
    }

    #[test]
    fn too_fast_legs_are_caught_span_by_span() {
        // Heave 0.1 m at 1.2 Hz: 0.75 m/s of heave, ≈ 0.6 m/s per leg (limit 0.5 m/s), while
        // acceleration (≈ 4.5 m/s² per leg, limit 6) and stroke stay inside.
        let tr = build(
            "[source]\nkind = \"synthetic\"\nduration_s = 12\n[[source.components]]\nkind = \"sine\"\ndof = \"heave\"\namplitude_m = 0.1\nfrequency_hz = 1.2\n[[steps]]\nkind = \"fade\"\nfade_in_s = 3\nfade_out_s = 3\n",
        );
        let cfg = lab();
        let report = preflight(&tr, &cfg);
        assert!(
            report
                .violations
                .iter()
                .all(|v| matches!(v.check, Check::LegVelocity(_))),
            "{report}"
        );
        let hex = Hexapod::from_config(&cfg);
        let legs: Vec<[f64; 6]> = (0..tr.len()).map(|k| hex.inverse(&tr.pose_at(k))).collect();
        #[allow(clippy::needless_range_loop)] // `leg` indexes the inner arrays.
        for leg in 0..6 {
            // Count the excursions above 0.5 m/s of the backward difference independently.
            let fast: Vec<bool> = (0..tr.len())
                .map(|k| k > 0 && ((legs[k][leg] - legs[k - 1][leg]) * 500.0).abs() > 0.5)
                .collect();
            let starts: Vec<usize> = (0..tr.len())
                .filter(|&k| fast[k] && (k == 0 || !fast[k - 1]))
                .collect();
            let spans: Vec<_> = report
                .violations
                .iter()
                .filter(|v| v.check == Check::LegVelocity(leg as u8 + 1))
                .collect();
            assert!(!starts.is_empty());
            assert_eq!(spans.len(), starts.len(), "leg {}", leg + 1);
            for (s, &k) in spans.iter().zip(&starts) {
                assert!((s.start_s - k as f64 / 500.0).abs() < 1e-12);
                assert!(s.worst.unwrap() > 0.5 && s.worst.unwrap() < 0.65);
            }
        }
        // Margins: acceleration kept its margin, speed is negative.
        let m = |kind| {
            report
                .margins
                .iter()
                .find(|m| m.kind == kind)
                .unwrap()
                .margin
        };
        assert!(m(rigd::signal::preflight::LimitKind::LegVelocity) < 0.0);
        assert!(m(rigd::signal::preflight::LimitKind::LegAcceleration) > 0.5);
    }

    #[test]
    fn a_jump_from_rest_breaks_the_acceleration_limit_at_the_first_sample() {
        // A sine that starts at full speed: from rest, the first tick needs ≈ v/dt.
        let tr = build(
            "[source]\nkind = \"synthetic\"\nduration_s = 4\n[[source.components]]\nkind = \"sine\"\ndof = \"roll\"\namplitude_deg = 2\nfrequency_hz = 0.5\n",
        );
        let report = preflight(&tr, &lab());
        let first = &report.violations[0];
        assert!(matches!(first.check, Check::LegAcceleration(_)), "{report}");
        assert_eq!(first.start_s, 0.0);
        assert_eq!(first.samples, 1);
    }

    #[test]
    fn soft_limit_breach_is_reported_for_the_dof() {
        let tr = build(
            "[source]\nkind = \"synthetic\"\nduration_s = 15\n[[source.components]]\nkind = \"step\"\ndof = \"roll\"\namplitude_deg = -16\nstart_s = 1\nrise_time_s = 10\n",
        );
        let report = preflight(&tr, &lab());
        assert_eq!(report.violations.len(), 1, "{report}");
        let v = &report.violations[0];
        assert_eq!(v.check, Check::PoseMin(Dof::Roll));
        let k = (v.start_s * 500.0).round() as usize;
        assert!(tr.column(Dof::Roll)[k] < (-15f64).to_radians());
        assert!(tr.column(Dof::Roll)[k - 1] >= (-15f64).to_radians());
        assert!((v.worst.unwrap().to_degrees() + 16.0).abs() < 1e-9);
        assert!(
            report
                .to_string()
                .contains("roll      soft minimum -15.0000 deg: worst -16.0000 deg"),
            "{report}"
        );
    }

    #[test]
    fn every_shipped_spec_passes_on_the_lab_hexapod() {
        let cfg = lab();
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("drive-signals");
        let mut specs: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        specs.sort();
        assert!(specs.len() >= 7, "{specs:?}");
        // One thread per spec: the whole-trajectory checks dominate this file's run time in
        // unoptimised test builds.
        std::thread::scope(|scope| {
            let handles: Vec<_> = specs
                .iter()
                .map(|p| {
                    let cfg = &cfg;
                    scope.spawn(move || {
                        let spec = SignalSpec::load(p).unwrap();
                        (
                            p,
                            preflight(&spec.build_at(cfg.control_rate_hz).unwrap(), cfg),
                        )
                    })
                })
                .collect();
            for h in handles {
                let (p, report) = h.join().unwrap();
                assert!(report.passed(), "{}:\n{report}", p.display());
            }
        });
    }
}

#[test]
fn every_component_kind_maps_its_file_units() {
    let tr = spec(
        r#"
rate_hz = 200
[source]
kind = "synthetic"
duration_s = 20

[[source.components]]
kind = "ramp"
dof = "pitch"
slope_deg_per_s = 2.0
start_s = 1.0
end_s = 4.0

[[source.components]]
kind = "multisine"
dof = "yaw"
tones = [{ amplitude_deg = 1.0, frequency_hz = 0.5 }, { amplitude_deg = 0.5, frequency_hz = 1.5, phase_deg = 90 }]

[[source.components]]
kind = "noise"
dof = "surge"
rms_m = 0.004
low_hz = 0.5
high_hz = 2.0
seed = 3

[[source.components]]
kind = "chirp"
dof = "sway"
amplitude_m = 0.01
f0_hz = 0.2
f1_hz = 1.0
start_s = 2.0
duration_s = 10.0

[[source.components]]
kind = "step"
dof = "heave"
amplitude_m = 0.05
start_s = 0.5
rise_time_s = 0.0

[[steps]]
kind = "offset"
dofs = ["roll"]
offset_deg = 1.5
"#,
    )
    .unwrap()
    .build()
    .unwrap();
    assert_eq!(tr.len(), 4001);
    let at = |dof: Dof, t: f64| tr.column(dof)[(t * 200.0).round() as usize];
    assert!((at(Dof::Pitch, 3.0).to_degrees() - 4.0).abs() < 1e-9);
    assert!((at(Dof::Pitch, 10.0).to_degrees() - 6.0).abs() < 1e-9);
    let w = std::f64::consts::TAU;
    let yaw =
        1.0 * (w * 0.5 * 0.3f64).sin() + 0.5 * (w * 1.5 * 0.3 + std::f64::consts::FRAC_PI_2).sin();
    assert!((at(Dof::Yaw, 0.3).to_degrees() - yaw).abs() < 1e-9);
    let surge = tr.column(Dof::Surge);
    let rms = (surge.iter().map(|v| v * v).sum::<f64>() / surge.len() as f64).sqrt();
    assert!((rms - 0.004).abs() < 1e-12);
    assert_eq!(at(Dof::Sway, 1.99), 0.0);
    assert!(
        (at(Dof::Sway, 2.0 + 1.25) - 0.01 * (w * (0.2 * 1.25 + 0.5 * 0.08 * 1.25 * 1.25)).sin())
            .abs()
            < 1e-12
    );
    assert_eq!(at(Dof::Heave, 0.495), 0.0);
    assert_eq!(at(Dof::Heave, 0.5), 0.05);
    assert!(
        tr.column(Dof::Roll)
            .iter()
            .all(|r| (r.to_degrees() - 1.5).abs() < 1e-12)
    );
}
