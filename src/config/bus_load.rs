//! CAN bus-load budget of the cyclic traffic (CANopen CiA 402 notes, section 11), checked when
//! a rig config is loaded so that a rate the bus cannot carry is refused before any hardware
//! is opened.
//!
//! Bits on the wire for a classic data frame with 11-bit id and `n` data bytes, including the
//! 3-bit interframe space: nominal `47 + 8n`; worst-case bit stuffing
//! `47 + 8n + ⌊(34 + 8n − 1) / 4⌋`.

use std::fmt;

/// Largest worst-case load accepted by [`check`], percent of the bits available per cycle:
/// the last frame of a cycle must still arrive inside the synchronous window, and heartbeats
/// (≈ 0.5 %), EMCY and the odd SDO need room.
pub const MAX_WORST_CASE_PERCENT: f64 = 80.0;

/// Nominal bits of one frame with `data_bytes` bytes (no stuffing).
pub const fn frame_bits_nominal(data_bytes: u8) -> u32 {
    47 + 8 * data_bytes as u32
}

/// Worst-case bits of one frame with `data_bytes` bytes (maximum bit stuffing).
pub const fn frame_bits_worst(data_bytes: u8) -> u32 {
    let n = data_bytes as u32;
    47 + 8 * n + (34 + 8 * n - 1) / 4
}

/// A group of identical cyclic frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CyclicFrames {
    /// What they are, for messages (e.g. "TPDO1").
    pub name: &'static str,
    /// Frames in the group (e.g. one per drive).
    pub count: u32,
    /// Data bytes of each frame, 0..=8.
    pub data_bytes: u8,
    /// Sent on every n-th SYNC (PDO transmission type n; 1 = every cycle).
    pub every_nth_sync: u32,
}

impl CyclicFrames {
    /// `count` frames of `data_bytes` every SYNC.
    pub const fn every_sync(name: &'static str, count: u32, data_bytes: u8) -> Self {
        Self {
            name,
            count,
            data_bytes,
            every_nth_sync: 1,
        }
    }
}

/// The PDO set this rigd's CiA 402 master runs for `drives` drives: SYNC without counter,
/// RPDO1 (controlword + target, 6 B) and TPDO1 (statusword + position, 6 B) every SYNC, and,
/// if `tpdo2_every_nth_sync` is given, TPDO2 (following error + velocity, 8 B). Without TPDO2
/// this is scenario A of the notes.
pub fn master_pdo_set(drives: u32, tpdo2_every_nth_sync: Option<u32>) -> [CyclicFrames; 4] {
    [
        CyclicFrames::every_sync("SYNC", 1, 0),
        CyclicFrames::every_sync("RPDO1", drives, 6),
        CyclicFrames::every_sync("TPDO1", drives, 6),
        CyclicFrames {
            name: "TPDO2",
            count: if tpdo2_every_nth_sync.is_some() {
                drives
            } else {
                0
            },
            data_bytes: 8,
            every_nth_sync: tpdo2_every_nth_sync.unwrap_or(1).max(1),
        },
    ]
}

/// Bus load of one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BusLoad {
    /// Control (SYNC) rate, Hz.
    pub rate_hz: f64,
    /// Bus bit rate, bit/s.
    pub bitrate: u32,
    /// Bits per cycle without stuffing (averaged over sub-sampled PDOs).
    pub nominal_bits_per_cycle: f64,
    /// Bits per cycle with worst-case stuffing.
    pub worst_bits_per_cycle: f64,
    /// Bits the bus can carry per cycle (`bitrate / rate_hz`).
    pub available_bits_per_cycle: f64,
}

impl BusLoad {
    /// Nominal load, percent of the available bits.
    pub fn nominal_percent(&self) -> f64 {
        100.0 * self.nominal_bits_per_cycle / self.available_bits_per_cycle
    }

    /// Worst-case load, percent of the available bits.
    pub fn worst_percent(&self) -> f64 {
        100.0 * self.worst_bits_per_cycle / self.available_bits_per_cycle
    }
}

impl fmt::Display for BusLoad {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:.0} nominal / {:.0} worst-case bits per cycle of {:.0} available at {} Hz and {} bit/s \
             ({:.1} % / {:.1} %)",
            self.nominal_bits_per_cycle,
            self.worst_bits_per_cycle,
            self.available_bits_per_cycle,
            self.rate_hz,
            self.bitrate,
            self.nominal_percent(),
            self.worst_percent()
        )
    }
}

/// Load of `frames` at `rate_hz` SYNCs per second on a `bitrate` bus.
pub fn bus_load(rate_hz: f64, bitrate: u32, frames: &[CyclicFrames]) -> BusLoad {
    let mut nominal = 0.0;
    let mut worst = 0.0;
    for g in frames {
        let per_cycle = f64::from(g.count) / f64::from(g.every_nth_sync.max(1));
        nominal += per_cycle * f64::from(frame_bits_nominal(g.data_bytes.min(8)));
        worst += per_cycle * f64::from(frame_bits_worst(g.data_bytes.min(8)));
    }
    BusLoad {
        rate_hz,
        bitrate,
        nominal_bits_per_cycle: nominal,
        worst_bits_per_cycle: worst,
        available_bits_per_cycle: f64::from(bitrate) / rate_hz,
    }
}

/// A PDO set that does not fit the bus.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "needs {:.0} worst-case bits per cycle ({:.0} nominal) but the bus carries {:.0} bits per \
     cycle at {} Hz and {} bit/s: {:.1} % worst case ({:.1} % nominal), above the {limit_percent} % limit",
    load.worst_bits_per_cycle,
    load.nominal_bits_per_cycle,
    load.available_bits_per_cycle,
    load.rate_hz,
    load.bitrate,
    load.worst_percent(),
    load.nominal_percent()
)]
pub struct BusOverload {
    /// The computed load.
    pub load: BusLoad,
    /// The limit that was exceeded, percent.
    pub limit_percent: f64,
}

/// The load of `frames`, or [`BusOverload`] if its worst case exceeds `limit_percent`.
pub fn check(
    rate_hz: f64,
    bitrate: u32,
    frames: &[CyclicFrames],
    limit_percent: f64,
) -> Result<BusLoad, BusOverload> {
    let load = bus_load(rate_hz, bitrate, frames);
    if load.worst_percent() > limit_percent {
        Err(BusOverload {
            load,
            limit_percent,
        })
    } else {
        Ok(load)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_bits_match_the_table() {
        let table = [
            (0, 47, 55),
            (1, 55, 65),
            (2, 63, 75),
            (4, 79, 95),
            (6, 95, 115),
            (8, 111, 135),
        ];
        for (n, nominal, worst) in table {
            assert_eq!(frame_bits_nominal(n), nominal, "{n} bytes nominal");
            assert_eq!(frame_bits_worst(n), worst, "{n} bytes worst");
        }
    }

    fn six(name: &'static str, bytes: u8, nth: u32) -> CyclicFrames {
        CyclicFrames {
            name,
            count: 6,
            data_bytes: bytes,
            every_nth_sync: nth,
        }
    }

    #[test]
    fn scenarios_of_the_notes() {
        let sync = CyclicFrames::every_sync("SYNC", 1, 0);
        let shared = |nth| CyclicFrames {
            name: "RPDO",
            count: 3,
            data_bytes: 8,
            every_nth_sync: nth,
        };
        let cases: [(&str, Vec<CyclicFrames>, f64, f64); 7] = [
            (
                "B",
                vec![sync, six("R", 4, 1), six("T", 4, 1)],
                995.0,
                1195.0,
            ),
            (
                "C",
                vec![sync, six("R", 6, 1), six("T", 6, 1), six("T2", 4, 1)],
                1661.0,
                2005.0,
            ),
            ("D", vec![sync, shared(1), six("T", 6, 1)], 950.0, 1150.0),
            (
                "E",
                vec![sync, six("R", 4, 1), six("T", 6, 2)],
                806.0,
                970.0,
            ),
            ("F", vec![sync, shared(1), six("T", 6, 2)], 665.0, 805.0),
            ("G", vec![sync, shared(1), six("T", 6, 4)], 522.5, 632.5),
            ("A", master_pdo_set(6, None).to_vec(), 1187.0, 1435.0),
        ];
        for (name, frames, nominal, worst) in cases {
            let l = bus_load(1000.0, 1_000_000, &frames);
            assert_eq!(l.nominal_bits_per_cycle, nominal, "scenario {name}");
            assert_eq!(l.worst_bits_per_cycle, worst, "scenario {name}");
        }
        // H: three drives per bus, scenario A on each.
        let h = bus_load(500.0, 1_000_000, &master_pdo_set(3, None));
        assert_eq!(
            (h.nominal_bits_per_cycle, h.worst_bits_per_cycle),
            (617.0, 745.0)
        );
    }

    #[test]
    fn scenario_a_fits_at_500_hz_and_not_at_1_khz() {
        let a = master_pdo_set(6, None);
        let l = check(500.0, 1_000_000, &a, MAX_WORST_CASE_PERCENT).unwrap();
        assert_eq!(l.available_bits_per_cycle, 2000.0);
        assert!((l.nominal_percent() - 59.35).abs() < 1e-9);
        assert!((l.worst_percent() - 71.75).abs() < 1e-9);
        let e = check(1000.0, 1_000_000, &a, MAX_WORST_CASE_PERCENT).unwrap_err();
        assert!((e.load.worst_percent() - 143.5).abs() < 1e-9);
        assert_eq!(
            e.to_string(),
            "needs 1435 worst-case bits per cycle (1187 nominal) but the bus carries 1000 bits \
             per cycle at 1000 Hz and 1000000 bit/s: 143.5 % worst case (118.7 % nominal), above \
             the 80 % limit"
        );
        // TPDO2 every SYNC on top of A is scenario C plus 4 bytes: too tight at 500 Hz.
        assert!(check(500.0, 1_000_000, &master_pdo_set(6, Some(1)), 80.0).is_err());
        // Every 10th SYNC is cheap.
        assert!(check(500.0, 1_000_000, &master_pdo_set(6, Some(10)), 80.0).is_ok());
        // A slower bus refuses 500 Hz.
        assert!(check(500.0, 500_000, &a, 80.0).is_err());
    }
}
