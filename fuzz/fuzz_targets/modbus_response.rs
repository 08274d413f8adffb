//! The LVDT DAQ's Modbus response path: arbitrary register words through the pure decoder
//! (`registers::decode`, `RegisterWords`, `encode`) and the calibration chain (`Lvdt`), and
//! arbitrary reply bytes through `DaqClient::read` over an in-memory stream (tokio-modbus's
//! RTU decoder, then the client's sorting into readings, exceptions and link failures).
//!
//! Input layout: byte 0 = flags (bits 0-1 register type, bit 2 word order, bit 3 register
//! kind, bit 4 append a correct CRC to the reply, bit 5 start the reply with the right
//! slave id and function code), byte 1 = slave id, bytes 2..42 = five f64 (volts per count,
//! gain, offset, range min, range max), then the reply body.

#![no_main]

use std::sync::OnceLock;
use std::time::Duration;

use libfuzzer_sys::fuzz_target;
use rigd::config::{LvdtCalibration, RegisterKind, RegisterType, WordOrder};
use rigd::drivers::modbus::registers::{self, MAX_REGISTERS};
use rigd::drivers::modbus::{DaqClient, DaqError, Lvdt, PollSettings, RawValue, RegisterWords};
use tokio::io::{AsyncReadExt, AsyncWriteExt};

fn runtime() -> &'static tokio::runtime::Runtime {
    static RT: OnceLock<tokio::runtime::Runtime> = OnceLock::new();
    RT.get_or_init(|| {
        tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build()
            .expect("a current-thread runtime")
    })
}

/// CRC-16/MODBUS, sent low byte first (rigd's RTU codec's).
fn modbus_crc(bytes: &[u8]) -> [u8; 2] {
    rigd::drivers::modbus::rtu::crc16(bytes).to_le_bytes()
}

fn same_raw(a: RawValue, b: RawValue) -> bool {
    match (a, b) {
        (RawValue::Counts(x), RawValue::Counts(y)) => x == y,
        (RawValue::Volts(x), RawValue::Volts(y)) => x.to_bits() == y.to_bits(),
        _ => false,
    }
}

/// The pure part: any word slice either decodes to a value of the right range that
/// encodes back to the same words, or is refused with the counts it got.
fn check_pure(words: &[u16], ty: RegisterType, order: WordOrder, lvdt: &Lvdt) {
    let needed = usize::from(ty.register_count());
    match registers::decode(words, ty, order) {
        Ok(raw) => {
            assert_eq!(words.len(), needed);
            match (ty, raw) {
                (RegisterType::U16, RawValue::Counts(c)) => assert!((0..=65_535).contains(&c)),
                (RegisterType::I16, RawValue::Counts(c)) => {
                    assert!((-32_768..=32_767).contains(&c))
                }
                (RegisterType::F32, RawValue::Volts(_)) => {}
                other => panic!("decode gave {other:?}"),
            }
            let back = registers::encode(raw, ty, order);
            if !matches!(raw, RawValue::Volts(v) if v.is_nan()) {
                assert_eq!(back.as_slice(), words, "encode inverts decode");
            }
            let volts = lvdt.volts(raw);
            let mm = lvdt.position_mm(volts);
            if lvdt.in_range(mm) {
                assert!(mm.is_finite() && mm >= lvdt.range_mm[0] && mm <= lvdt.range_mm[1]);
            }
        }
        Err(e) => {
            assert_ne!(words.len(), needed);
            assert_eq!((e.expected, e.got), (needed, words.len()));
            assert!(e.to_string().contains(ty.name()));
        }
    }
    match RegisterWords::from_slice(words) {
        Some(w) => assert_eq!(w.as_slice(), words),
        None => assert!(words.len() > MAX_REGISTERS),
    }
}

fuzz_target!(|data: &[u8]| {
    let [flags, slave, rest @ ..] = data else {
        return;
    };
    let Some((cal, body)) = rest.split_first_chunk::<40>() else {
        return;
    };
    let f = |i: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&cal[i * 8..i * 8 + 8]);
        f64::from_le_bytes(b)
    };
    let ty = [
        RegisterType::U16,
        RegisterType::I16,
        RegisterType::F32,
        RegisterType::I16,
    ][usize::from(flags & 3)];
    let order = if flags & 4 == 0 {
        WordOrder::Abcd
    } else {
        WordOrder::Cdab
    };
    let kind = if flags & 8 == 0 {
        RegisterKind::Holding
    } else {
        RegisterKind::Input
    };
    let lvdt = Lvdt {
        calibration: LvdtCalibration {
            volts_per_count: (ty != RegisterType::F32).then(|| f(0)),
            gain_mm_per_volt: f(1),
            offset_mm: f(2),
        },
        range_mm: [f(3), f(4)],
    };

    let words: Vec<u16> = body
        .chunks_exact(2)
        .take(4)
        .map(|w| u16::from_be_bytes([w[0], w[1]]))
        .collect();
    for n in 0..=words.len() {
        check_pure(&words[..n], ty, order, &lvdt);
    }

    let settings = PollSettings {
        slave_id: slave % 247 + 1,
        register: u16::from_le_bytes([cal[0], cal[1]]),
        register_kind: kind,
        register_type: ty,
        word_order: order,
        timeout: Duration::from_secs(5),
    };
    let mut reply = Vec::with_capacity(body.len() + 4);
    if flags & 0x20 != 0 {
        reply.extend_from_slice(&[settings.slave_id, settings.function_code()]);
    }
    reply.extend_from_slice(body);
    if flags & 0x10 != 0 {
        let crc = modbus_crc(&reply);
        reply.extend_from_slice(&crc);
    }
    let result = runtime().block_on(async {
        let (client_end, mut device_end) = tokio::io::duplex(8192);
        let device = async move {
            // The request: slave, function, address, count, CRC.
            let mut request = [0u8; 8];
            if device_end.read_exact(&mut request).await.is_ok() {
                let _ = device_end.write_all(&reply).await;
            }
            // Dropping the end closes the stream: the client sees the end of the reply.
        };
        let mut client = DaqClient::attach(client_end, settings);
        let (r, ()) = tokio::join!(client.read(), device);
        r
    });
    match result {
        Ok(reading) => {
            assert_eq!(
                reading.words.as_slice().len(),
                usize::from(ty.register_count())
            );
            let again = registers::decode(reading.words.as_slice(), ty, order)
                .expect("the words of a reading decode");
            assert!(same_raw(again, reading.raw));
        }
        Err(DaqError::Exception(e)) => {
            assert_eq!(e.slave, settings.slave_id);
            assert_eq!(e.function, settings.function_code());
            assert!(!e.to_string().is_empty());
        }
        Err(DaqError::Link(l)) => assert!(!l.to_string().is_empty()),
    }
});
