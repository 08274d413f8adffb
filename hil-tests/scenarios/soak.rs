//! Soak: 30 simulated minutes of a roll + heave multisine on the rig, stepped faster than
//! real time on the mock. Asserts no record dropped, no deadline overrun, flat memory
//! (the daemon's VmRSS sampled during the run, growth after warm-up bounded) and a complete
//! recording (one tick per control period, no gap, the running part exactly the signal's
//! length). Streams the recording (900 000 ticks) instead of loading it whole.

use std::time::Instant;

use rigd::api::{RigState, RunOutcome, RunRequest, SignalRun};
use rigd::record::reader::{Item, Reader, Row};

use crate::basic::start;
use crate::check;
use crate::rig::RigUnderTest;
use crate::scenario;
use crate::wait;

/// Simulated length of the soak's signal, s.
pub const SOAK_S: f64 = 1800.0;
/// Memory samples are taken every this much rig time, s.
const SAMPLE_EVERY_S: f64 = 30.0;
/// Rig time after the run started before the memory baseline is taken, s.
const WARM_UP_S: f64 = 120.0;
/// Largest VmRSS growth after warm-up, KiB.
const MAX_GROWTH_KIB: u64 = 8 * 1024;

fn spec_text() -> String {
    crate::sine_spec::sine_spec(SOAK_S, 5.0, &crate::faults::PROBE_SINES)
}

/// VmRSS of `pid`, KiB.
fn vm_rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

async fn soak(rig: &mut dyn RigUnderTest) {
    let cfg = check::rig_config(&rig.config_path());
    let dir = std::env::temp_dir().join(format!("rigd-hil-soak-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let spec = dir.join("soak-multisine.toml");
    std::fs::write(&spec, spec_text()).expect("soak spec");
    let samples = rigd::signal::SignalSpec::load(&spec)
        .and_then(|s| s.build_at(cfg.control_rate_hz))
        .expect("soak spec builds")
        .len();

    let mut client = crate::rig::connect(rig).await;
    wait::ready(&mut client, rig).await;
    let wall_start = Instant::now();
    let run = RunRequest::Signal(
        SignalRun::new(spec.display().to_string(), 1.0, None, None).expect("signal run"),
    );
    // The daemon pre-flights all 900 000 samples before it answers (tens of seconds in a
    // debug build).
    client.set_timeout(std::time::Duration::from_secs(600));
    let preflight_start = Instant::now();
    let started = start(&mut client, run).await;
    let preflight_s = preflight_start.elapsed().as_secs_f64();
    client.set_timeout(std::time::Duration::from_secs(30));
    let pid = rig.daemon_pid();
    if pid.is_none() {
        println!(
            "note: no daemon pid ({}): memory not sampled",
            crate::rig::ENV_PID
        );
    }
    // Memory samples at every SAMPLE_EVERY_S of run time, until the run ends.
    let mut rss: Vec<(f64, u64)> = Vec::new();
    let mut next_sample_s = 0.0;
    let deadline = Instant::now() + wait::budget(rig, started.total_s + 60.0);
    loop {
        let s = client.status().await.expect("status").status;
        let Some(run) = &s.run else { break };
        if run.elapsed_s >= next_sample_s {
            if let Some(kib) = pid.and_then(vm_rss_kib) {
                rss.push((run.elapsed_s, kib));
            }
            next_sample_s += SAMPLE_EVERY_S;
        }
        assert!(
            s.fault.is_none(),
            "soak tripped {:?} at {} s",
            s.fault,
            run.elapsed_s
        );
        assert!(
            Instant::now() < deadline,
            "soak still running after its budget: {s:#?}"
        );
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    }
    let ended = wait::run_ended(&mut client, rig, &started.name, 60.0).await;
    let wall_s = wall_start.elapsed().as_secs_f64();
    assert_eq!(ended.outcome, RunOutcome::Completed, "{ended:?}");
    let s = wait::at_rest(&mut client, rig, RigState::Disabled).await;
    assert_eq!(
        s.loop_timing.overruns, 0,
        "deadline overruns: {:?}",
        s.loop_timing
    );

    // Memory: after warm-up, no growth beyond the bound.
    if pid.is_some() {
        let base = rss
            .iter()
            .find(|(t, _)| *t >= WARM_UP_S)
            .map(|(_, k)| *k)
            .expect("memory samples after warm-up");
        let max = rss
            .iter()
            .filter(|(t, _)| *t >= WARM_UP_S)
            .map(|(_, k)| *k)
            .max()
            .unwrap_or(base);
        let first = rss.first().map_or(0, |(_, k)| *k);
        println!(
            "soak memory: VmRSS {first} KiB at start, {base} KiB after {WARM_UP_S} s, max {max} KiB \
             ({} samples)",
            rss.len()
        );
        assert!(
            max.saturating_sub(base) <= MAX_GROWTH_KIB,
            "VmRSS grew by {} KiB after warm-up (bound {MAX_GROWTH_KIB} KiB): {rss:?}",
            max - base
        );
    }

    // The recording, streamed.
    let path = ended.recording_path.clone().expect("recording");
    let read_start = Instant::now();
    let mut reader = Reader::open(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let period = check::period_ns(&cfg);
    let (mut ticks, mut running, mut drops, mut overruns) = (0_u64, 0_u64, 0_u64, 0_u64);
    let mut last: Option<(u64, u64)> = None;
    for item in reader.by_ref() {
        let Item::Message { row, .. } = item.unwrap_or_else(|e| panic!("{path}: {e}")) else {
            continue;
        };
        match row {
            Row::State(m) => {
                if let Some((cycle, t_ns)) = last {
                    assert_eq!(m.cycle, cycle + 1, "{path}: gap after cycle {cycle}");
                    assert_eq!(
                        m.tick_time_ns - t_ns,
                        period,
                        "{path}: tick {} late",
                        m.cycle
                    );
                }
                last = Some((m.cycle, m.tick_time_ns));
                ticks += 1;
                running += u64::from(m.state == "running");
            }
            Row::Drops(m) => drops = drops.max(m.queue_drops),
            Row::Timing(m) => overruns = overruns.max(m.overruns),
            _ => {}
        }
    }
    assert!(!reader.truncated(), "{path}: {:?}", reader.warnings());
    assert!(
        reader.warnings().is_empty(),
        "{path}: {:?}",
        reader.warnings()
    );
    assert_eq!(drops, 0, "{path}: {drops} records dropped");
    assert_eq!(overruns, 0, "{path}: {overruns} overruns");
    assert!(
        running.abs_diff(samples as u64) <= 1,
        "{path}: {running} running ticks for {samples} samples ({SOAK_S} s × {} Hz)",
        cfg.control_rate_hz
    );
    println!("soak: start_run answered after {preflight_s:.1} s (pre-flight)");
    println!(
        "soak: {SOAK_S} s simulated ({samples} samples, {ticks} ticks recorded) in {wall_s:.1} s wall \
         ({:.1}× real time); recording {} MiB read back in {:.1} s",
        started.total_s / wall_s,
        std::fs::metadata(&path).map_or(0, |m| m.len()) / (1 << 20),
        read_start.elapsed().as_secs_f64()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
scenario!(
    soak_30_min,
    soak,
    ignore = "30 simulated minutes: run in release, `cargo test --release --test scenarios soak -- --ignored`"
);
