//! The real IMU reader and DAQ reader against the rig's emulators: fresh samples that carry
//! the boom truth within the configured noise, bias and latency.

use rigd::kinematics::Pose;

use super::util::*;

/// Mean and standard deviation.
fn stats(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Least-squares line y = a + b·x: (a, b, residual standard deviation).
fn fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let (mx, _) = stats(x);
    let (my, _) = stats(y);
    let sxy: f64 = x.iter().zip(y).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = x.iter().map(|x| (x - mx).powi(2)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let res: Vec<f64> = x.iter().zip(y).map(|(x, y)| y - a - b * x).collect();
    (a, b, stats(&res).1)
}

/// New attitude and LVDT samples since the last call, paired with the truth they carry.
#[derive(Default)]
struct Collected {
    seen_att: u64,
    seen_lvdt: u64,
    roll: Vec<(f64, f64)>,
    disp_mm: Vec<(f64, f64)>,
}

impl Collected {
    fn take(&mut self, s: &SensorBench) {
        let o = s.b.rig.options();
        let imu_latency_ns = (o.imu.latency_s * 1e9) as u64;
        let lvdt_latency_ns = (o.lvdt.latency_s * 1e9) as u64;
        let now = s.time.now_ns();
        if let Some(a) = newer(&s.imu.attitude, self.seen_att) {
            self.seen_att = a.seq;
            let v = a.value;
            assert!(v.roll_usable);
            // Fresh: read within the last 20 ms of rig time.
            assert!(now - v.received_ns < 20_000_000, "stale attitude");
            // The emulator stamps device time in µs of the rig clock. The value is the truth
            // of one sensor latency before the rig's last step, and that step was one period
            // before the clock (the bench steps the rig, then advances the clock).
            let t = (v.device_time_us * 1_000).saturating_sub(imu_latency_ns + s.b.period_ns);
            let truth = s.b.rig.sensor_truth_at(t).attitude_rad[0];
            self.roll.push((truth, v.roll_rad));
        }
        if let Some(l) = newer(&s.lvdt.sample, self.seen_lvdt) {
            self.seen_lvdt = l.seq;
            let v = l.value;
            assert!(v.valid);
            assert!(now - v.received_ns < 30_000_000, "stale LVDT sample");
            // The DAQ converts between request and reply (a fraction of a ms here).
            let t = v
                .requested_ns
                .saturating_sub(lvdt_latency_ns + s.b.period_ns);
            let truth_mm = s.b.rig.sensor_truth_at(t).disp_m * 1e3;
            self.disp_mm.push((truth_mm, v.displacement_mm));
        }
    }
}

fn split(v: &[(f64, f64)]) -> (Vec<f64>, Vec<f64>) {
    v.iter().copied().unzip()
}

#[test]
fn the_readers_deliver_fresh_samples_of_the_boom_truth_within_noise() {
    // The shipped [mock] errors: roll noise 0.01°, roll bias 0.02°, IMU latency 5 ms; LVDT
    // noise 0.05 mm, latency 2 ms.
    let b = Bench::enabled_with(|o| o.initial_pose = Pose::NEUTRAL);
    let bias = b.rig.options().imu.roll_bias_rad;
    let noise = b.rig.options().imu.attitude_noise_std_rad;
    let lvdt_noise_mm = b.rig.options().lvdt.noise_std_m * 1e3;
    assert!(bias > 0.0 && noise > 0.0 && lvdt_noise_mm > 0.0);
    let mut s = SensorBench::new(b);
    s.wait_for_samples();

    // At rest: the readings are the truth (level, zero) plus exactly the configured errors.
    let mut rest = Collected::default();
    s.run(0.6, |s| rest.take(s));
    let (_, roll) = split(&rest.roll);
    let (_, disp) = split(&rest.disp_mm);
    assert!(
        roll.len() > 60 && disp.len() > 40,
        "{} {}",
        roll.len(),
        disp.len()
    );
    let (mean, std) = stats(&roll);
    assert!(
        (mean - bias).abs() < 0.35 * noise,
        "roll at rest {}° (bias {}°)",
        mean.to_degrees(),
        bias.to_degrees()
    );
    assert!(
        std > 0.75 * noise && std < 1.3 * noise,
        "roll noise {}°",
        std.to_degrees()
    );
    let (mean, std) = stats(&disp);
    assert!(mean.abs() < 0.35 * lvdt_noise_mm, "LVDT at rest {mean} mm");
    assert!(
        std > 0.75 * lvdt_noise_mm && std < 1.3 * lvdt_noise_mm,
        "LVDT noise {std} mm"
    );

    // Moving: roll about the pivot at 0.4 Hz plus heave at 0.7 Hz, so the boom rolls and
    // slides; the readings follow the truth one-to-one.
    let d_z = s.b.rig.options().pivot_in_platform.d_z_m;
    let pose_at = |t: f64| {
        let a = fade(t, 0.5);
        let phi = 2f64.to_radians() * a * (std::f64::consts::TAU * 0.4 * t).sin();
        Pose {
            sway_m: d_z * phi.sin(),
            heave_m: d_z * (1.0 - phi.cos()) + 0.03 * a * (std::f64::consts::TAU * 0.7 * t).sin(),
            roll_rad: phi,
            ..Pose::NEUTRAL
        }
    };
    let mut moving = Collected::default();
    // The emulators are paced by the wall clock: on a loaded machine fewer samples arrive per
    // tick, so keep moving (up to 4× longer) until enough have been read.
    for k in 0..4000 {
        if k >= 1000 && moving.roll.len() > 200 && moving.disp_mm.len() > 150 {
            break;
        }
        let legs = s.b.hexapod.inverse(&pose_at(k as f64 * 0.002));
        s.tick(Some(&legs));
        if k >= 250 {
            moving.take(&s);
        } else {
            // Skip what arrives during the fade-in.
            moving.take(&s);
            moving.roll.clear();
            moving.disp_mm.clear();
        }
    }
    let (truth, read) = split(&moving.roll);
    let span = truth.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    assert!(span > 0.8f64.to_radians(), "the boom hardly rolled: {span}");
    assert!(truth.len() > 150, "{} attitude samples", truth.len());
    let (a, b, res) = fit(&truth, &read);
    assert!((b - 1.0).abs() < 0.01, "roll slope {b}");
    assert!(
        (a - bias).abs() < 0.5 * noise,
        "roll offset {}°",
        a.to_degrees()
    );
    // Noise plus the timing jitter of a paced test on a loaded machine.
    assert!(res < 2.5 * noise, "roll residual {}°", res.to_degrees());
    let (truth, read) = split(&moving.disp_mm);
    let span = truth.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    assert!(span > 3.0, "the boom hardly slid: {span} mm");
    assert!(truth.len() > 100, "{} LVDT samples", truth.len());
    let (a, b, res) = fit(&truth, &read);
    assert!((b - 1.0).abs() < 0.01, "LVDT slope {b}");
    assert!(a.abs() < 0.5 * lvdt_noise_mm, "LVDT offset {a} mm");
    assert!(res < 2.5 * lvdt_noise_mm, "LVDT residual {res} mm");

    // The rig serves the voltage of the calibration's inverse.
    let volts = s.b.rig.lvdt_volts().unwrap();
    let disp =
        s.b.rig
            .sensor_truth_delayed(s.b.rig.options().lvdt.latency_s)
            .disp_m;
    assert!((volts - s.b.rig.lvdt_volts_for_disp_m(disp)).abs() < 1e-12);
    assert_eq!(s.imu_counters().crc_errors, 0);
    assert_eq!(s.daq_counters().exceptions, 0);
    s.stop();
}

#[test]
fn the_lvdt_rest_position_is_what_zeroing_removes() {
    let mut s = SensorBench::new(Bench::with(|o| {
        o.lvdt.rest_position_m = 0.004;
        o.lvdt.noise_std_m = 0.0;
    }));
    s.wait_for_samples();
    s.run(0.1, |_| {});
    let before = s.lvdt_sample();
    assert!((before.position_mm - 4.0).abs() < 0.01, "{before:?}");
    let zero = s
        .lvdt
        .zero
        .zero_at_rest(s.time.now_ns(), 100_000_000)
        .unwrap();
    assert!((zero - 4.0).abs() < 0.01);
    let seq = latest(&s.lvdt.sample).unwrap().seq;
    s.run_until(1.0, |s| latest(&s.lvdt.sample).unwrap().seq > seq + 2);
    assert!(s.lvdt_sample().displacement_mm.abs() < 0.01);
    s.stop();
}
