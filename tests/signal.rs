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
