//! The two serial sensors of the rig config: the boom IMU (`[sensors.imu]` with its
//! `[sensors.imu.mounting]`) and the LVDT DAQ (`[sensors.lvdt]` with its
//! `[sensors.lvdt.calibration]`), as typed values, and their validation rules.

use super::SerialSensor;
use super::raw::{RawImu, RawImuMounting, RawLvdt, RawLvdtCalibration};
use super::validate::{Checker, serial};

/// An axis of the IMU's body frame (SBG: x forward, y right, z down), with a sign.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SensorAxis {
    /// 0 = x, 1 = y, 2 = z.
    pub index: u8,
    /// Whether the boom axis points along the negative sensor axis.
    pub negative: bool,
}

impl SensorAxis {
    /// Parses `"+x"`, `"-y"`, … as written in configs.
    pub fn from_name(name: &str) -> Option<Self> {
        let (negative, axis) = match name.as_bytes() {
            [b'+', a] => (false, *a),
            [b'-', a] => (true, *a),
            _ => return None,
        };
        let index = match axis {
            b'x' => 0,
            b'y' => 1,
            b'z' => 2,
            _ => return None,
        };
        Some(Self { index, negative })
    }

    /// The name as written in configs.
    pub fn name(self) -> &'static str {
        const NAMES: [[&str; 3]; 2] = [["+x", "+y", "+z"], ["-x", "-y", "-z"]];
        NAMES[usize::from(self.negative)][usize::from(self.index.min(2))]
    }

    /// The axis as a unit vector in the sensor frame.
    pub fn unit_in_sensor(self) -> [f64; 3] {
        let mut v = [0.0; 3];
        v[usize::from(self.index.min(2))] = if self.negative { -1.0 } else { 1.0 };
        v
    }
}

/// How the IMU sits on the boom: which sensor axis lies along the boom's x (forward, the
/// roll axis) and y (left) axes — z (up) follows by the right-hand rule — and the boom
/// attitude the IMU reports when the boom is at its zero, which is subtracted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuMounting {
    /// Sensor axis along the boom's x axis (`boom_x_axis`).
    pub boom_x_in_sensor: SensorAxis,
    /// Sensor axis along the boom's y axis (`boom_y_axis`).
    pub boom_y_in_sensor: SensorAxis,
    /// Zero offsets (roll, pitch, yaw) in the boom frame, rad (`*_zero_deg`).
    pub zero_offset_rad: [f64; 3],
}

impl ImuMounting {
    /// The usual mounting: sensor x forward, y right, z down on a boom frame x forward,
    /// y left, z up (roll kept, pitch and yaw negated), no zero offset.
    pub const STANDARD: Self = Self {
        boom_x_in_sensor: SensorAxis {
            index: 0,
            negative: false,
        },
        boom_y_in_sensor: SensorAxis {
            index: 1,
            negative: true,
        },
        zero_offset_rad: [0.0; 3],
    };
}

/// The boom IMU.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuSensor {
    /// Serial link (`port`, `baud_rate`).
    pub link: SerialSensor,
    /// Longest gap without an accepted frame before the IMU counts as silent, s
    /// (`silence_timeout_ms`, default 200).
    pub silence_timeout_s: f64,
    /// Mounting on the boom.
    pub mounting: ImuMounting,
}

/// Modbus register table read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RegisterKind {
    /// Holding registers, function 0x03.
    Holding,
    /// Input registers, function 0x04.
    Input,
}

impl RegisterKind {
    /// Parses `holding` or `input`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "holding" => Some(Self::Holding),
            "input" => Some(Self::Input),
            _ => None,
        }
    }
}

/// How the DAQ encodes the LVDT reading in its registers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RegisterType {
    /// One register, unsigned counts.
    U16,
    /// One register, two's-complement counts.
    I16,
    /// Two registers, an IEEE-754 single holding volts.
    F32,
}

impl RegisterType {
    /// Parses `u16`, `i16` or `f32`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "u16" => Some(Self::U16),
            "i16" => Some(Self::I16),
            "f32" => Some(Self::F32),
            _ => None,
        }
    }

    /// The name as written in configs.
    pub fn name(self) -> &'static str {
        match self {
            Self::U16 => "u16",
            Self::I16 => "i16",
            Self::F32 => "f32",
        }
    }

    /// Registers the value occupies.
    pub fn register_count(self) -> u16 {
        match self {
            Self::U16 | Self::I16 => 1,
            Self::F32 => 2,
        }
    }
}

/// Order of the two registers of a 32-bit value (bytes within a register are always
/// big-endian, as Modbus sends them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WordOrder {
    /// High word first (bytes A B C D on the wire), the Modbus-natural order.
    Abcd,
    /// Low word first (C D A B), "word-swapped", common on PLC-style DAQs.
    Cdab,
}

impl WordOrder {
    /// Parses `abcd` or `cdab`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "abcd" => Some(Self::Abcd),
            "cdab" => Some(Self::Cdab),
            _ => None,
        }
    }

    /// The name as written in configs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Abcd => "abcd",
            Self::Cdab => "cdab",
        }
    }
}

/// LVDT calibration, raw → volts → millimetres:
/// `volts = counts · volts_per_count` (integer registers; an f32 register holds volts) and
/// `mm = offset_mm + gain_mm_per_volt · volts`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LvdtCalibration {
    /// Volts per count of an integer register; `None` for f32 registers.
    pub volts_per_count: Option<f64>,
    /// Sensitivity, mm per volt (non-zero; negative if the LVDT is mounted reversed).
    pub gain_mm_per_volt: f64,
    /// Displacement at 0 V, mm.
    pub offset_mm: f64,
}

impl LvdtCalibration {
    /// Gain and offset through two calibration points `(volts, mm)`; `None` if the two
    /// voltages coincide or a value is not finite.
    pub fn from_points(
        volts_per_count: Option<f64>,
        (v1, mm1): (f64, f64),
        (v2, mm2): (f64, f64),
    ) -> Option<Self> {
        let all_finite = [v1, mm1, v2, mm2].iter().all(|x| x.is_finite());
        if !all_finite || v1 == v2 {
            return None;
        }
        let gain_mm_per_volt = (mm2 - mm1) / (v2 - v1);
        if gain_mm_per_volt == 0.0 || !gain_mm_per_volt.is_finite() {
            return None;
        }
        Some(Self {
            volts_per_count,
            gain_mm_per_volt,
            offset_mm: mm1 - gain_mm_per_volt * v1,
        })
    }
}

/// The LVDT DAQ: a Modbus RTU slave sampling the LVDT's voltage.
#[derive(Debug, Clone, PartialEq)]
pub struct LvdtSensor {
    /// Serial link (`port`, `baud_rate`).
    pub link: SerialSensor,
    /// Modbus slave address, 1..=247 (`slave_id`).
    pub slave_id: u8,
    /// Address of the (first) register, as sent on the wire, 0-based (`register`).
    pub register: u16,
    /// Holding or input registers (`register_kind`, default holding).
    pub register_kind: RegisterKind,
    /// Value encoding (`register_type`).
    pub register_type: RegisterType,
    /// Word order of f32 values (`word_order`, default abcd).
    pub word_order: WordOrder,
    /// Poll rate, Hz (`poll_rate_hz`).
    pub poll_rate_hz: f64,
    /// Reply timeout, s (`timeout_ms`).
    pub timeout_s: f64,
    /// Raw → mm.
    pub calibration: LvdtCalibration,
    /// Valid measuring range `[min, max]`, mm (`range_mm`, default ±125).
    pub range_mm: [f64; 2],
}

const AXES: &str = "\"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\"";

pub(super) fn imu(c: &mut Checker, raw: &RawImu) -> Option<ImuSensor> {
    let link = serial(c, "sensors.imu", &raw.port, raw.baud_rate);
    let silence_ms = raw.silence_timeout_ms.unwrap_or(200);
    let silence_ok = (1..=60_000).contains(&silence_ms);
    if !silence_ok {
        c.fail(
            "sensors.imu.silence_timeout_ms",
            format!("= {silence_ms} must be between 1 and 60000 ms"),
        );
    }
    let mounting = mounting(c, &raw.mounting);
    match (link, mounting, silence_ok) {
        (Some(link), Some(mounting), true) => Some(ImuSensor {
            link,
            silence_timeout_s: silence_ms as f64 / 1000.0,
            mounting,
        }),
        _ => None,
    }
}

fn mounting(c: &mut Checker, m: &RawImuMounting) -> Option<ImuMounting> {
    const KEY: &str = "sensors.imu.mounting";
    let axis = |c: &mut Checker, name: &str, v: &str| {
        let a = SensorAxis::from_name(v);
        if a.is_none() {
            c.fail(
                format!("{KEY}.{name}"),
                format!("= \"{v}\" is not a sensor axis (expected one of {AXES})"),
            );
        }
        a
    };
    let x = axis(c, "boom_x_axis", &m.boom_x_axis);
    let y = axis(c, "boom_y_axis", &m.boom_y_axis);
    let mut ok = true;
    if let (Some(x), Some(y)) = (x, y)
        && x.index == y.index
    {
        c.fail(
            format!("{KEY}.boom_y_axis"),
            format!(
                "= \"{}\" must be perpendicular to boom_x_axis = \"{}\"",
                y.name(),
                x.name()
            ),
        );
        ok = false;
    }
    let mut zero = [0.0; 3];
    for (k, (name, v)) in [
        ("roll_zero_deg", m.roll_zero_deg),
        ("pitch_zero_deg", m.pitch_zero_deg),
        ("yaw_zero_deg", m.yaw_zero_deg),
    ]
    .into_iter()
    .enumerate()
    {
        if !(v.is_finite() && v.abs() <= 180.0) {
            c.fail(
                format!("{KEY}.{name}"),
                format!("= {v} must be a finite angle within ±180 degrees"),
            );
            ok = false;
        }
        zero[k] = v.to_radians();
    }
    match (x, y, ok) {
        (Some(x), Some(y), true) => Some(ImuMounting {
            boom_x_in_sensor: x,
            boom_y_in_sensor: y,
            zero_offset_rad: zero,
        }),
        _ => None,
    }
}

pub(super) fn lvdt(c: &mut Checker, raw: &RawLvdt) -> Option<LvdtSensor> {
    const KEY: &str = "sensors.lvdt";
    let link = serial(c, KEY, &raw.port, raw.baud_rate);
    let mut ok = true;
    if !(1..=247).contains(&raw.slave_id) {
        c.fail(
            format!("{KEY}.slave_id"),
            format!("= {} must be a Modbus slave address 1..247", raw.slave_id),
        );
        ok = false;
    }
    let register_kind = match raw.register_kind.as_deref() {
        None => Some(RegisterKind::Holding),
        Some(name) => {
            let k = RegisterKind::from_name(name);
            if k.is_none() {
                c.fail(
                    format!("{KEY}.register_kind"),
                    format!("= \"{name}\" is unknown (expected \"holding\" or \"input\")"),
                );
            }
            k
        }
    };
    let register_type = RegisterType::from_name(&raw.register_type);
    if register_type.is_none() {
        c.fail(
            format!("{KEY}.register_type"),
            format!(
                "= \"{}\" is unknown (expected \"u16\", \"i16\" or \"f32\")",
                raw.register_type
            ),
        );
    }
    let word_order = match raw.word_order.as_deref() {
        None => Some(WordOrder::Abcd),
        Some(name) => {
            let w = WordOrder::from_name(name);
            if w.is_none() {
                c.fail(
                    format!("{KEY}.word_order"),
                    format!("= \"{name}\" is unknown (expected \"abcd\" or \"cdab\")"),
                );
            }
            w
        }
    };
    let count = i64::from(register_type.map_or(1, RegisterType::register_count));
    if !(0..=65_536 - count).contains(&raw.register) {
        c.fail(
            format!("{KEY}.register"),
            format!(
                "= {} must be a register address 0..{} (the value takes {count} register(s))",
                raw.register,
                65_536 - count
            ),
        );
        ok = false;
    }
    if !(raw.poll_rate_hz.is_finite() && (1.0..=1000.0).contains(&raw.poll_rate_hz)) {
        c.fail(
            format!("{KEY}.poll_rate_hz"),
            format!("= {} must be between 1 and 1000 Hz", raw.poll_rate_hz),
        );
        ok = false;
    }
    if !(1..=5_000).contains(&raw.timeout_ms) {
        c.fail(
            format!("{KEY}.timeout_ms"),
            format!("= {} must be between 1 and 5000 ms", raw.timeout_ms),
        );
        ok = false;
    }
    let volts_per_count = volts_per_count(c, raw, register_type);
    let calibration = volts_per_count.and_then(|vpc| calibration(c, &raw.calibration, vpc));
    let range_mm = match raw.range_mm.as_deref() {
        None => Some([-125.0, 125.0]),
        Some(&[lo, hi]) if lo.is_finite() && hi.is_finite() && lo < hi => Some([lo, hi]),
        Some(v) => {
            c.fail(
                format!("{KEY}.range_mm"),
                format!("= {v:?} must be finite [min, max] with min < max"),
            );
            None
        }
    };
    match (
        link,
        register_kind,
        register_type,
        word_order,
        calibration,
        range_mm,
        ok,
    ) {
        (
            Some(link),
            Some(register_kind),
            Some(register_type),
            Some(word_order),
            Some(calibration),
            Some(range_mm),
            true,
        ) => Some(LvdtSensor {
            link,
            slave_id: raw.slave_id as u8,
            register: raw.register as u16,
            register_kind,
            register_type,
            word_order,
            poll_rate_hz: raw.poll_rate_hz,
            timeout_s: raw.timeout_ms as f64 / 1000.0,
            calibration,
            range_mm,
        }),
        _ => None,
    }
}

/// `Some(None)` for f32 registers, `Some(Some(v))` for integer ones, `None` on a problem.
fn volts_per_count(
    c: &mut Checker,
    raw: &RawLvdt,
    register_type: Option<RegisterType>,
) -> Option<Option<f64>> {
    const KEY: &str = "sensors.lvdt.volts_per_count";
    match (register_type?, raw.volts_per_count) {
        (RegisterType::F32, None) => Some(None),
        (RegisterType::F32, Some(v)) => {
            c.fail(
                KEY,
                format!(
                    "= {v} must not be set with register_type = \"f32\" (the register holds volts)"
                ),
            );
            None
        }
        (t, None) => {
            c.fail(
                KEY,
                format!("is required with register_type = \"{}\"", t.name()),
            );
            None
        }
        (_, Some(v)) if v.is_finite() && v != 0.0 => Some(Some(v)),
        (_, Some(v)) => {
            c.fail(KEY, format!("= {v} must be a finite number other than 0"));
            None
        }
    }
}

fn calibration(
    c: &mut Checker,
    cal: &RawLvdtCalibration,
    volts_per_count: Option<f64>,
) -> Option<LvdtCalibration> {
    const KEY: &str = "sensors.lvdt.calibration";
    match (cal.gain_mm_per_volt, &cal.points) {
        (Some(_), Some(_)) | (None, None) => {
            c.fail(
                KEY,
                "must have either gain_mm_per_volt (with optional offset_mm) or points",
            );
            None
        }
        (Some(gain), None) => {
            let offset = cal.offset_mm.unwrap_or(0.0);
            let mut ok = true;
            if !(gain.is_finite() && gain != 0.0) {
                c.fail(
                    format!("{KEY}.gain_mm_per_volt"),
                    format!("= {gain} must be a finite number other than 0"),
                );
                ok = false;
            }
            ok &= c.finite(&format!("{KEY}.offset_mm"), offset);
            ok.then_some(LvdtCalibration {
                volts_per_count,
                gain_mm_per_volt: gain,
                offset_mm: offset,
            })
        }
        (None, Some(points)) => {
            if cal.offset_mm.is_some() {
                c.fail(
                    format!("{KEY}.offset_mm"),
                    "must not be set with points (the points give the offset)",
                );
                return None;
            }
            let pair = |p: &Vec<f64>| match p.as_slice() {
                &[v, mm] => Some((v, mm)),
                _ => None,
            };
            let parsed = match points.as_slice() {
                [a, b] => pair(a).zip(pair(b)),
                _ => None,
            };
            let Some((a, b)) = parsed else {
                c.fail(
                    format!("{KEY}.points"),
                    format!("= {points:?} must be two points [[volts, mm], [volts, mm]]"),
                );
                return None;
            };
            let cal = LvdtCalibration::from_points(volts_per_count, a, b);
            if cal.is_none() {
                c.fail(
                    format!("{KEY}.points"),
                    format!(
                        "= {points:?} must be finite, with two different voltages and two \
                         different displacements"
                    ),
                );
            }
            cal
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_names_round_trip() {
        for name in ["+x", "-x", "+y", "-y", "+z", "-z"] {
            assert_eq!(
                SensorAxis::from_name(name).map(SensorAxis::name),
                Some(name)
            );
        }
        for bad in ["x", "+w", "++x", "", "-X"] {
            assert_eq!(SensorAxis::from_name(bad), None, "{bad}");
        }
        assert_eq!(
            SensorAxis::from_name("-y").map(SensorAxis::unit_in_sensor),
            Some([0.0, -1.0, 0.0])
        );
    }

    #[test]
    fn two_point_calibration_gives_gain_and_offset() {
        // ±10 V over ±125 mm: 12.5 mm/V through the origin.
        let c = LvdtCalibration::from_points(None, (-10.0, -125.0), (10.0, 125.0)).unwrap();
        assert_eq!((c.gain_mm_per_volt, c.offset_mm), (12.5, 0.0));
        // 0.5 V → 2 mm, 4.5 V → 102 mm: 25 mm/V, −10.5 mm at 0 V.
        let c = LvdtCalibration::from_points(Some(1e-3), (0.5, 2.0), (4.5, 102.0)).unwrap();
        assert_eq!((c.gain_mm_per_volt, c.offset_mm), (25.0, -10.5));
        assert_eq!(c.volts_per_count, Some(1e-3));
        assert!(LvdtCalibration::from_points(None, (1.0, 0.0), (1.0, 5.0)).is_none());
        assert!(LvdtCalibration::from_points(None, (1.0, 5.0), (2.0, 5.0)).is_none());
        assert!(LvdtCalibration::from_points(None, (f64::NAN, 0.0), (2.0, 5.0)).is_none());
    }
}
