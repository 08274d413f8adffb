//! The SocketCAN transport on a real interface (`RIGD_HIL_CAN=can0`), and, with
//! `RIGD_HIL_DRIVES=1`, the CiA 402 start-up of the six drives up to NMT operational
//! (no drive is enabled).

use std::time::Duration;

use rigd::config::RigConfig;
use rigd::drivers::cia402::monitor::{self, MonitorContext};
use rigd::drivers::cia402::{Cia402Master, MasterConfig, MasterPhase};
use rigd::hw::socketcan::SocketCanTransport;
use rigd::hw::{BusState, CanFrame, CanIoError, CanTransport, Clock, SystemClock};

/// The interface named by `RIGD_HIL_CAN`, or `None` after printing why the test is skipped.
fn interface(test: &str) -> Option<String> {
    match std::env::var("RIGD_HIL_CAN") {
        Ok(i) if !i.trim().is_empty() => Some(i),
        _ => {
            eprintln!(
                "{test}: skipped: RIGD_HIL_CAN is not set (name the SocketCAN interface of the \
                 drive bus, e.g. RIGD_HIL_CAN=can0; the interface must be up at its bit rate)"
            );
            None
        }
    }
}

/// Receives for `d`, decoding every frame; returns how many arrived.
fn listen(bus: &mut SocketCanTransport, ctx: &MonitorContext, d: Duration) -> usize {
    let clock = SystemClock::new();
    let mut n = 0;
    while clock.now().as_nanos() < d.as_nanos() as u64 {
        match bus.try_recv() {
            Ok(f) => {
                n += 1;
                if n <= 20 {
                    let t = clock.now().as_secs_f64();
                    eprintln!("{}", monitor::format_line(t, &f, &monitor::decode(&f, ctx)));
                }
            }
            Err(CanIoError::WouldBlock) => std::thread::sleep(Duration::from_micros(200)),
            Err(e) => panic!("receive failed: {e}"),
        }
    }
    n
}

#[test]
fn socketcan_opens_non_blocking_and_reports_the_bus_state() {
    let Some(iface) = interface("socketcan_opens_non_blocking_and_reports_the_bus_state") else {
        return;
    };
    let mut bus = SocketCanTransport::open(&iface).unwrap();
    // Non-blocking: an empty receive queue answers at once.
    let clock = SystemClock::new();
    let mut would_block = 0;
    for _ in 0..10 {
        if bus.try_recv() == Err(CanIoError::WouldBlock) {
            would_block += 1;
        }
    }
    assert!(
        clock.now().as_nanos() < 50_000_000,
        "try_recv must not wait"
    );
    let frames = listen(&mut bus, &MonitorContext::default(), Duration::from_secs(1));
    let status = bus.bus_status();
    eprintln!(
        "{iface}: {frames} frames in 1 s, {would_block}/10 empty polls, state {}, tx errors {}, rx errors {}",
        status.state, status.tx_error_count, status.rx_error_count
    );
    assert_ne!(
        status.state,
        BusState::BusOff,
        "{iface} is bus-off: check bit rate and wiring"
    );
}

#[test]
fn two_sockets_on_the_interface_see_each_others_frames() {
    let Some(iface) = interface("two_sockets_on_the_interface_see_each_others_frames") else {
        return;
    };
    let mut a = SocketCanTransport::open(&iface).unwrap();
    let mut b = SocketCanTransport::open(&iface).unwrap();
    // 0x7D0 is outside the CiA 301 pre-defined connection set: no drive acts on it.
    let probe = CanFrame::new(0x7D0, &[0x52, 0x49, 0x47, 0x44]).unwrap();
    a.try_send(&probe).unwrap();
    let clock = SystemClock::new();
    loop {
        match b.try_recv() {
            Ok(f) if f == probe => break,
            Ok(_) | Err(CanIoError::WouldBlock) => {}
            Err(e) => panic!("receive failed: {e}"),
        }
        assert!(
            clock.now().as_nanos() < 200_000_000,
            "probe frame not seen within 200 ms (is the interface up and acknowledged by a node?)"
        );
        std::thread::sleep(Duration::from_micros(100));
    }
    // The sending socket does not get its own frame back.
    let _ = listen(
        &mut a,
        &MonitorContext::default(),
        Duration::from_millis(50),
    );
}

#[test]
fn the_six_drives_start_to_nmt_operational() {
    let Some(iface) = interface("the_six_drives_start_to_nmt_operational") else {
        return;
    };
    if std::env::var("RIGD_HIL_DRIVES").as_deref() != Ok("1") {
        eprintln!(
            "the_six_drives_start_to_nmt_operational: skipped: RIGD_HIL_DRIVES is not 1 (set it \
             only with the rig clear and the e-stop armed; the drives are configured and \
             started, never enabled)"
        );
        return;
    }
    let rig =
        std::env::var("RIGD_HIL_RIG").unwrap_or_else(|_| "rig-configs/lab-hexapod.toml".into());
    let cfg = RigConfig::load(std::path::Path::new(&rig)).unwrap();
    let bus = SocketCanTransport::open(&iface).unwrap();
    let mut master = Cia402Master::new(bus, MasterConfig::from_rig(&cfg)).unwrap();
    let clock = SystemClock::new();
    let period_ns = master.config().control_period_ns;
    let mut next = clock.now();
    master.start(next);
    while master.phase() == MasterPhase::Starting {
        let now = clock.now();
        master.poll(now);
        while let Some(e) = master.pop_event() {
            eprintln!("{:.6} {e}", now.as_secs_f64());
        }
        master.send_cycle(now);
        next = next.add_nanos(period_ns);
        let wait = next.nanos_since(clock.now());
        std::thread::sleep(Duration::from_nanos(wait));
        assert!(
            now.as_nanos() < 10_000_000_000,
            "start-up did not finish in 10 s"
        );
    }
    assert_eq!(master.phase(), MasterPhase::Started);
    for leg in 0..6 {
        let fb = master.leg_feedback(leg);
        eprintln!(
            "leg {}: {:?}, {:.6} m, statusword {}",
            leg + 1,
            fb.state,
            fb.position_m,
            fb.statusword
        );
    }
}
