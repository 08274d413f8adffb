//! The LVDT DAQ client and reader against the DAQ emulator over real pseudo-terminals:
//! millimetres from known voltages for every register type and word order, timeouts and
//! exceptions kept apart (typed errors and counters), a stuck value, zeroing at rest and
//! the measuring range.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rigd::config::{LvdtCalibration, RegisterKind, RegisterType, WordOrder};
use rigd::drivers::link::{Backoff, LinkState, SerialConnector, TimeSource};
use rigd::drivers::modbus::{
    DaqClient, DaqError, ExceptionCode, LinkFailure, LinkFailureKind, Lvdt, LvdtOutputs,
    LvdtReader, LvdtReaderConfig, ModbusException, PollFault, PollSettings, RawValue,
};
use rigd::mock::daq_emulator::{DaqEmulator, DaqEmulatorConfig, DaqFault};
use tokio::runtime::Handle;

fn clock() -> TimeSource {
    let start = Instant::now();
    TimeSource::new(move || start.elapsed().as_nanos() as u64)
}

/// The LVDT voltage, settable by the test (f64 bits).
#[derive(Clone)]
struct Volts(Arc<AtomicU64>);

impl Volts {
    fn new(v: f64) -> Self {
        Self(Arc::new(AtomicU64::new(v.to_bits())))
    }
    fn set(&self, v: f64) {
        self.0.store(v.to_bits(), Ordering::Relaxed);
    }
    fn truth(&self) -> Arc<dyn Fn(u64) -> f64 + Send + Sync> {
        let v = Arc::clone(&self.0);
        Arc::new(move |_t| f64::from_bits(v.load(Ordering::Relaxed)))
    }
}

const GAIN_MM_PER_V: f64 = 12.5;
const OFFSET_MM: f64 = -1.5;

fn settings(ty: RegisterType, order: WordOrder) -> PollSettings {
    PollSettings {
        slave_id: 7,
        register: 100,
        register_kind: RegisterKind::Input,
        register_type: ty,
        word_order: order,
        timeout: Duration::from_millis(100),
    }
}

fn emulator(
    ty: RegisterType,
    order: WordOrder,
    volts_per_count: f64,
    volts: &Volts,
    time: &TimeSource,
) -> DaqEmulator {
    let cfg = DaqEmulatorConfig {
        slave_id: 7,
        register: 100,
        register_type: ty,
        word_order: order,
        volts_per_count,
        ..Default::default()
    };
    DaqEmulator::start(&Handle::current(), cfg, volts.truth(), time.clone()).unwrap()
}

fn reader_config(path: &str, poll: PollSettings, volts_per_count: Option<f64>) -> LvdtReaderConfig {
    LvdtReaderConfig {
        port: path.to_string(),
        baud_rate: 115_200,
        poll,
        poll_period: Duration::from_millis(5),
        lvdt: Lvdt {
            calibration: LvdtCalibration {
                volts_per_count,
                gain_mm_per_volt: GAIN_MM_PER_V,
                offset_mm: OFFSET_MM,
            },
            range_mm: [-125.0, 125.0],
        },
        silence_timeout: Duration::from_millis(250),
        reopen_after_timeouts: 0,
        backoff: Backoff {
            initial: Duration::from_millis(20),
            max: Duration::from_millis(100),
        },
    }
}

async fn wait_for<T>(limit: Duration, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let deadline = Instant::now() + limit;
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

fn client(emu: &DaqEmulator, poll: PollSettings) -> DaqClient {
    let path = emu.device_path().unwrap();
    let port = SerialConnector::new(path.to_string_lossy(), 115_200)
        .open()
        .unwrap();
    DaqClient::attach(port, poll)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn millimetres_from_a_known_voltage_for_every_register_type() {
    let time = clock();
    // (type, order, volts per count, volts, expected raw).
    let cases = [
        // ±10 V on ±32000 counts: −4 V = −12800 counts.
        (
            RegisterType::I16,
            WordOrder::Abcd,
            10.0 / 32_000.0,
            -4.0,
            -12_800.0,
        ),
        // 0..10 V on 0..10000 counts (1 mV/count): 2.5 V = 2500 counts.
        (RegisterType::U16, WordOrder::Abcd, 0.001, 2.5, 2_500.0),
        (
            RegisterType::F32,
            WordOrder::Abcd,
            1.0,
            3.2,
            f64::from(3.2f32),
        ),
        (RegisterType::F32, WordOrder::Cdab, 1.0, -7.75, -7.75),
    ];
    for (ty, order, vpc, volts, raw) in cases {
        let v = Volts::new(volts);
        let emu = emulator(ty, order, vpc, &v, &time);
        let vpc_cfg = (ty != RegisterType::F32).then_some(vpc);
        let poll = settings(ty, order);
        let path = emu.device_path().unwrap();
        let (reader, out) = LvdtReader::spawn(
            &Handle::current(),
            &reader_config(&path.to_string_lossy(), poll, vpc_cfg),
            time.clone(),
        );
        let s = wait_for(Duration::from_secs(2), "a reading", || {
            out.sample.read_waiting()
        })
        .await
        .value;
        let expected_volts = if ty == RegisterType::F32 {
            raw
        } else {
            raw * vpc
        };
        assert_eq!(s.raw, raw, "{ty:?} {order:?}");
        assert!((s.volts - expected_volts).abs() < 1e-12, "{ty:?}: {s:?}");
        let expected_mm = OFFSET_MM + GAIN_MM_PER_V * expected_volts;
        assert!((s.position_mm - expected_mm).abs() < 1e-9, "{ty:?}: {s:?}");
        assert_eq!(s.displacement_mm, s.position_mm, "no zero set yet");
        assert!(s.valid);
        assert!(s.received_ns >= s.requested_ns);
        reader.stop().await;

        // The same register read with the other word order is a different number.
        if ty == RegisterType::F32 {
            let other = match order {
                WordOrder::Abcd => WordOrder::Cdab,
                WordOrder::Cdab => WordOrder::Abcd,
            };
            let r = client(&emu, settings(ty, other)).read().await.unwrap();
            assert_ne!(r.raw, RawValue::Volts(raw as f32));
        }
        emu.stop().await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn no_answer_is_a_link_failure_and_an_exception_is_not() {
    let time = clock();
    let v = Volts::new(1.0);
    let ty = RegisterType::I16;
    let emu = emulator(ty, WordOrder::Abcd, 10.0 / 32_000.0, &v, &time);
    let poll = settings(ty, WordOrder::Abcd);
    let mut direct = client(&emu, poll);
    assert_eq!(direct.read().await.unwrap().raw, RawValue::Counts(3_200));

    // Timeout: typed as a link failure.
    emu.inject(DaqFault::NoAnswer(true));
    let started = Instant::now();
    match direct.read().await {
        Err(DaqError::Link(LinkFailure::Timeout {
            slave: 7,
            timeout_ms: 100,
        })) => {}
        other => panic!("expected a timeout, got {other:?}"),
    }
    assert!(started.elapsed() >= Duration::from_millis(100));
    emu.inject(DaqFault::NoAnswer(false));
    assert_eq!(
        direct.read().await.unwrap().raw,
        RawValue::Counts(3_200),
        "link recovers"
    );

    // Exception: typed as the device's refusal, with its code.
    emu.inject(DaqFault::Exception(Some(0x04)));
    match direct.read().await {
        Err(e @ DaqError::Exception(_)) => {
            assert!(!e.is_link_failure());
            assert_eq!(
                e.to_string(),
                "Modbus exception 0x04 (server device failure) from slave 7 to function 0x04"
            );
            let DaqError::Exception(x) = e else {
                unreachable!()
            };
            assert_eq!(
                x,
                ModbusException {
                    slave: 7,
                    function: 0x04,
                    code: ExceptionCode::SERVER_DEVICE_FAILURE
                }
            );
        }
        other => panic!("expected an exception, got {other:?}"),
    }
    emu.inject(DaqFault::Exception(None));
    // The port is opened with an exclusive lock: one client at a time.
    drop(direct);
    // A register the DAQ does not have: ILLEGAL DATA ADDRESS.
    let mut wrong = client(
        &emu,
        PollSettings {
            register: 5,
            ..poll
        },
    );
    match wrong.read().await {
        Err(DaqError::Exception(x)) => assert_eq!(x.code, ExceptionCode::ILLEGAL_DATA_ADDRESS),
        other => panic!("expected an exception, got {other:?}"),
    }
    drop(wrong);

    // The reader counts them apart.
    let path = emu.device_path().unwrap();
    let (reader, out) = LvdtReader::spawn(
        &Handle::current(),
        &reader_config(&path.to_string_lossy(), poll, Some(10.0 / 32_000.0)),
        time.clone(),
    );
    wait_for(Duration::from_secs(2), "readings", || {
        out.counters
            .read_waiting()
            .filter(|c| c.value.readings >= 5)
    })
    .await;
    emu.inject(DaqFault::NoAnswer(true));
    let c = wait_for(Duration::from_secs(2), "timeouts counted", || {
        let c = out.counters.read_waiting()?.value;
        (c.timeouts >= 3).then_some(c)
    })
    .await;
    assert_eq!(c.exceptions, 0);
    assert_eq!(c.last_fault, PollFault::Link(LinkFailureKind::Timeout));
    wait_for(Duration::from_secs(1), "silent", || {
        out.status.read_waiting().filter(|s| s.value.silent)
    })
    .await;
    emu.inject(DaqFault::NoAnswer(false));
    emu.inject(DaqFault::Exception(Some(0x02)));
    let link_failures = out.counters.read_waiting().unwrap().value.link_failures();
    let c = wait_for(Duration::from_secs(2), "exceptions counted", || {
        let c = out.counters.read_waiting()?.value;
        (c.exceptions >= 3).then_some(c)
    })
    .await;
    assert_eq!(c.last_fault, PollFault::Exception(ExceptionCode(0x02)));
    // At most the one poll in flight when the fault switched timed out.
    assert!(c.link_failures() <= link_failures + 1, "{c:?}");
    let s = out.status.read_waiting().unwrap().value;
    assert_eq!(
        s.link,
        LinkState::Connected,
        "an exception does not drop the link"
    );
    assert_eq!(s.disconnects, 0);
    emu.inject(DaqFault::Exception(None));
    let readings = c.readings;
    wait_for(Duration::from_secs(1), "data again", || {
        let s = out.status.read_waiting()?.value;
        let c = out.counters.read_waiting()?.value;
        (!s.silent && c.readings > readings + 3).then_some(())
    })
    .await;
    let e = emu.stats();
    assert!(e.unanswered >= 3 && e.exceptions >= 3, "{e:?}");
    reader.stop().await;
    emu.stop().await;
}

async fn start_reader(emu: &DaqEmulator, time: &TimeSource) -> (LvdtReader, LvdtOutputs) {
    let poll = settings(RegisterType::I16, WordOrder::Abcd);
    let path = emu.device_path().unwrap();
    let r = LvdtReader::spawn(
        &Handle::current(),
        &reader_config(&path.to_string_lossy(), poll, Some(10.0 / 32_000.0)),
        time.clone(),
    );
    wait_for(Duration::from_secs(2), "a reading", || {
        r.1.sample.read_waiting()
    })
    .await;
    r
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stuck_value_shows_as_unchanged_polls() {
    let time = clock();
    // A live LVDT: 2 V with 5 mV of ADC-level noise (≈ 16 counts).
    let cfg = DaqEmulatorConfig {
        slave_id: 7,
        register: 100,
        noise_std_volts: 0.005,
        ..Default::default()
    };
    let emu = DaqEmulator::start(&Handle::current(), cfg, Arc::new(|_| 2.0), time.clone()).unwrap();
    let (reader, out) = start_reader(&emu, &time).await;
    tokio::time::sleep(Duration::from_millis(60)).await;
    let live = out.sample.read_waiting().unwrap();
    assert!(
        live.value.unchanged_polls < 3,
        "noisy values change: {live:?}"
    );
    emu.inject(DaqFault::Stuck(true));
    let stuck = wait_for(Duration::from_secs(2), "stuck detected", || {
        out.sample
            .read_waiting()
            .filter(|s| s.value.unchanged_polls >= 20)
    })
    .await;
    assert!(stuck.seq >= live.seq + 20, "samples keep coming");
    assert!(
        stuck.value.valid,
        "a stuck value looks valid: only the count tells"
    );
    emu.inject(DaqFault::Stuck(false));
    wait_for(Duration::from_secs(1), "moving again", || {
        out.sample
            .read_waiting()
            .filter(|s| s.value.unchanged_polls == 0 && s.seq > stuck.seq)
    })
    .await;
    reader.stop().await;
    emu.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn zeroing_at_rest_and_the_measuring_range() {
    let time = clock();
    let v = Volts::new(0.8); // 0.8 V = 2560 counts → −1.5 + 10 = 8.5 mm
    let emu = emulator(
        RegisterType::I16,
        WordOrder::Abcd,
        10.0 / 32_000.0,
        &v,
        &time,
    );
    let (reader, out) = start_reader(&emu, &time).await;
    let zero = out.zero.zero_at_rest(time.now_ns(), 50_000_000).unwrap();
    assert!((zero - 8.5).abs() < 1e-9, "{zero}");
    let seq = out.sample.writes();
    let s = wait_for(Duration::from_secs(1), "a zeroed sample", || {
        out.sample.read_waiting().filter(|s| s.seq > seq)
    })
    .await
    .value;
    assert!(s.displacement_mm.abs() < 1e-9 && (s.position_mm - 8.5).abs() < 1e-9);
    // Boom 1.6 V: 20 mm above the rest position.
    v.set(2.4);
    let s = wait_for(Duration::from_secs(1), "moved", || {
        out.sample.read_waiting().filter(|s| s.value.volts > 2.0)
    })
    .await
    .value;
    assert!((s.displacement_mm - 20.0).abs() < 1e-9, "{s:?}");
    // 10.2 V is 126 mm: outside the LVDT's ±125 mm.
    v.set(10.2);
    let s = wait_for(Duration::from_secs(1), "out of range", || {
        out.sample.read_waiting().filter(|s| !s.value.valid)
    })
    .await
    .value;
    assert!(s.position_mm > 125.0);
    assert!(out.counters.read_waiting().unwrap().value.out_of_range >= 1);
    assert!(
        out.zero.zero_at_rest(time.now_ns(), 50_000_000).is_err(),
        "no zero on an invalid reading"
    );
    reader.stop().await;
    emu.stop().await;
}

#[test]
fn reader_config_from_the_lab_rig() {
    let lab = rigd::config::RigConfig::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/rig-configs/lab-hexapod.toml"
    )))
    .unwrap();
    let c = LvdtReaderConfig::from_rig(&lab.lvdt);
    assert_eq!((c.port.as_str(), c.baud_rate), ("/dev/ttyUSB1", 115_200));
    assert_eq!(c.poll_period, Duration::from_millis(5), "200 Hz");
    assert_eq!(c.poll.timeout, Duration::from_millis(20));
    assert_eq!(
        c.silence_timeout,
        Duration::from_millis(45),
        "5 periods + 1 timeout"
    );
    assert_eq!((c.poll.slave_id, c.poll.register), (1, 0));
    assert_eq!(c.poll.function_code(), 0x03);
    assert_eq!(c.poll.register_type, RegisterType::I16);
    // 32000 counts → 10 V → 125 mm, the end of the range.
    let mm = c.lvdt.position_mm(c.lvdt.volts(RawValue::Counts(32_000)));
    assert!((mm - 125.0).abs() < 1e-9 && c.lvdt.in_range(mm));
}
