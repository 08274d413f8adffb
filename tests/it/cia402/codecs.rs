//! Codecs against the notes' tables, through the public API.

use rigd::drivers::cia402::emcy::Emergency;
use rigd::drivers::cia402::{PowerState, Statusword};

#[test]
fn statusword_table_7_4_with_bits_that_must_not_matter() {
    let table = [
        (0x0000, PowerState::NotReadyToSwitchOn),
        (0x0040, PowerState::SwitchOnDisabled),
        (0x0021, PowerState::ReadyToSwitchOn),
        (0x0023, PowerState::SwitchedOn),
        (0x0027, PowerState::OperationEnabled),
        (0x0007, PowerState::QuickStopActive),
        (0x000F, PowerState::FaultReactionActive),
        (0x0008, PowerState::Fault),
    ];
    // Bit 4 (voltage enabled), bit 7 (warning) and the upper byte are outside every mask.
    let ignored = [
        0x0000, 0x0010, 0x0080, 0x0090, 0x0100, 0x0200, 0x1000, 0x2000, 0xFF00, 0xFF90,
    ];
    for (value, state) in table {
        for extra in ignored {
            assert_eq!(
                Statusword(value | extra).state(),
                Ok(state),
                "0x{:04X}",
                value | extra
            );
        }
    }
    // Bit 5 matters only where the mask has it: it tells Quick stop active from Operation
    // enabled, and is ignored in Switch on disabled / fault states.
    assert_eq!(Statusword(0x0060).state(), Ok(PowerState::SwitchOnDisabled));
    assert_eq!(Statusword(0x0028).state(), Ok(PowerState::Fault));
    assert_eq!(Statusword(0x0237).state(), Ok(PowerState::OperationEnabled));
    for bad in [
        0x0001, 0x0003, 0x0048, 0x0067, 0x0041, 0x0025, 0x0004, 0xFF01,
    ] {
        let e = Statusword(bad).state().unwrap_err();
        assert_eq!(e.statusword, bad);
        assert!(e.to_string().contains(&format!("0x{bad:04X}")));
    }
}

#[test]
fn emcy_examples_decode() {
    let e = Emergency::decode(&[0x30, 0x81, 0x11, 0, 0, 0, 0, 0]).unwrap();
    assert_eq!(e.code, 0x8130);
    assert_eq!(e.meaning(), "life-guard or heartbeat error");
    assert_eq!(
        e.register.names().collect::<Vec<_>>(),
        ["generic", "communication"]
    );
    assert_eq!(
        e.to_string(),
        "EMCY 0x8130 life-guard or heartbeat error (register 0x11)"
    );
    let e = Emergency::decode(&[0x51, 0x82, 0x11, 0, 0, 0, 0, 0]).unwrap();
    assert_eq!((e.meaning(), e.rpdo_timeout()), ("RPDO timeout", Some(1)));
}

#[test]
fn every_statusword_matches_at_most_one_state_and_ignores_bit_4_7_and_the_high_byte() {
    for w in 0..=u16::MAX {
        let rows = PowerState::ALL
            .iter()
            .filter(|s| {
                let (mask, value) = s.mask_value();
                w & mask == value
            })
            .count();
        assert!(rows <= 1, "0x{w:04X} matches {rows} rows");
        assert_eq!(Statusword(w).state().is_ok(), rows == 1);
        assert_eq!(
            Statusword(w).state().ok(),
            Statusword(w & 0x006F).state().ok(),
            "0x{w:04X}"
        );
    }
}

proptest::proptest! {
    #[test]
    fn metres_to_counts_to_metres_within_half_a_count(
        counts_per_m in 1.0e4f64..2.0e8,
        offset_counts in -1_000_000i64..1_000_000,
        reversed in proptest::bool::ANY,
        stroke_fraction in 0.0f64..1.0,
    ) {
        let leg = rigd::config::LegDrive {
            node_id: 1,
            counts_per_m,
            offset_counts,
            direction: if reversed { -1 } else { 1 },
        };
        let s = rigd::drivers::cia402::LegScaling::new(&leg, 1.40);
        let length_m = 1.40 + 0.6 * stroke_fraction;
        if let Ok(counts) = s.counts_from_length_m(length_m) {
            let back = s.length_m_from_counts(counts);
            proptest::prop_assert!((back - length_m).abs() <= 0.5 / counts_per_m + 1e-12);
            // Longer legs move the count in the leg's direction.
            if let Ok(more) = s.counts_from_length_m(length_m + 0.001) {
                proptest::prop_assert_eq!((more - counts).signum(), if reversed { -1 } else { 1 });
            }
        }
    }
}
