//! The mock rig's sensors in lock-step with the control tick, on rig time: what the daemon
//! runs on a mock clock (`--time-scale`). No pseudo-terminal, no task, no wall clock.
//!
//! * **IMU**: the [`ImuDevice`] runs its main-loop cycles on the rig-time grid (5 ms at
//!   200 Hz) with the truth of the cycle's instant less the configured latency; each frame
//!   crosses a [`SerialLine`] at the IMU's baud rate and reaches the real sbgECom decoder
//!   ([`ImuLockstepReader`]) when its last byte does.
//! * **LVDT**: the real poller ([`LvdtLockstepReader`]) sends its RTU request on the
//!   configured grid; it crosses the request line, the [`DaqDevice`] answers after the
//!   RTU inter-frame silence (3.5 characters) plus its response delay with the truth of
//!   that instant less the latency, and the reply crosses the reply line back.
//!
//! Every event between two steps is taken in time order, so the rates the loop sees are the
//! configured ones and the latency in the comparison is the modelled one, at any speed.
//! Faults act at the step they are applied, on rig time. Allocation-free per step.

use crate::config::{ImuSensor, LvdtSensor};
use crate::drivers::modbus::reader::LvdtLockstepReader;
use crate::drivers::modbus::rtu::{self, MAX_REPLY_LEN, REQUEST_LEN};
use crate::drivers::modbus::{LvdtOutputs, LvdtReaderConfig};
use crate::drivers::sbg::reader::{ImuLockstepReader, ImuOutputs, ImuReaderConfig};
use crate::mock::daq_emulator::{DaqDevice, DaqEmulatorStats, DeviceAnswer};
use crate::mock::imu_emulator::{BoomTruth, EmulatorError, ImuDevice, ImuEmulatorStats};
use crate::mock::serial_line::{LineStats, SerialLine};

use super::sensors::{
    SensorFault, TruthFeed, boom_truth, daq_emulator_config, imu_emulator_config,
};
use super::{MockFault, MockRigOptions, TruthHistory};

/// Bytes a line holds in flight: far more than a tick's worth at any baud rate used here.
const LINE_CAPACITY: usize = 4096;

/// What the lock-step sensors publish: the same slots the pseudo-terminal readers fill.
#[derive(Debug, Clone)]
pub struct LockstepOutputs {
    /// The IMU reader's slots.
    pub imu: ImuOutputs,
    /// The LVDT reader's slots.
    pub lvdt: LvdtOutputs,
}

/// Counters of the lock-step sensors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LockstepStats {
    /// The IMU device.
    pub imu: ImuEmulatorStats,
    /// The IMU's line.
    pub imu_line: LineStats,
    /// The DAQ device.
    pub daq: DaqEmulatorStats,
    /// Requests, master to DAQ.
    pub request_line: LineStats,
    /// Replies, DAQ to master.
    pub reply_line: LineStats,
}

/// A reply the DAQ has computed and will put on the line.
#[derive(Debug, Clone, Copy)]
struct PendingReply {
    at_ns: u64,
    bytes: [u8; MAX_REPLY_LEN],
    len: usize,
}

/// The lock-step sensors; see the module doc.
#[derive(Debug)]
pub(super) struct Lockstep {
    imu: ImuDevice,
    imu_line: SerialLine,
    imu_reader: ImuLockstepReader,
    imu_period_ns: u64,
    imu_next_ns: Option<u64>,
    imu_plugged: bool,
    imu_latency_ns: u64,
    daq: DaqDevice,
    request_line: SerialLine,
    reply_line: SerialLine,
    lvdt_reader: LvdtLockstepReader,
    daq_rx: [u8; REQUEST_LEN],
    daq_rx_len: usize,
    reply: Option<PendingReply>,
    turnaround_ns: u64,
    lvdt_latency_ns: u64,
}

fn secs_to_ns(s: f64) -> u64 {
    (s.max(0.0) * 1e9) as u64
}

impl Lockstep {
    pub(super) fn new(
        imu: &ImuSensor,
        lvdt: &LvdtSensor,
        options: &MockRigOptions,
    ) -> Result<(Self, LockstepOutputs), EmulatorError> {
        let imu_device = ImuDevice::new(imu_emulator_config(imu, options, None))?;
        let daq = DaqDevice::new(daq_emulator_config(lvdt, options, None));
        let (imu_reader, imu_out) = ImuLockstepReader::new(&ImuReaderConfig::from_rig(imu));
        let (lvdt_reader, lvdt_out) = LvdtLockstepReader::new(&LvdtReaderConfig::from_rig(lvdt));
        let request_line = SerialLine::new(lvdt.link.baud_rate, LINE_CAPACITY);
        // The RTU end of frame: 3.5 characters of silence, then the device's own delay.
        let turnaround_ns = request_line.wire_time_ns(7) / 2
            + u64::try_from(daq.config().response_delay.as_nanos()).unwrap_or(u64::MAX);
        let s = Self {
            imu_period_ns: imu_device.period_ns(),
            imu: imu_device,
            imu_line: SerialLine::new(imu.link.baud_rate, LINE_CAPACITY),
            imu_reader,
            imu_next_ns: None,
            imu_plugged: true,
            imu_latency_ns: secs_to_ns(options.imu.latency_s),
            daq,
            request_line,
            reply_line: SerialLine::new(lvdt.link.baud_rate, LINE_CAPACITY),
            lvdt_reader,
            daq_rx: [0; REQUEST_LEN],
            daq_rx_len: 0,
            reply: None,
            turnaround_ns,
            lvdt_latency_ns: secs_to_ns(options.lvdt.latency_s),
        };
        let outputs = LockstepOutputs {
            imu: imu_out,
            lvdt: lvdt_out,
        };
        Ok((s, outputs))
    }

    /// Switches a sensor fault now; `false` if `fault` is not one.
    pub(super) fn apply(&mut self, fault: MockFault) -> bool {
        match SensorFault::of(fault) {
            Some(SensorFault::Imu(f)) => self.imu.apply(f),
            Some(SensorFault::Daq(f)) => self.daq.apply(f),
            None => return false,
        }
        true
    }

    /// Counters so far.
    pub(super) fn stats(&self) -> LockstepStats {
        LockstepStats {
            imu: self.imu.stats(),
            imu_line: self.imu_line.stats(),
            daq: self.daq.stats(),
            request_line: self.request_line.stats(),
            reply_line: self.reply_line.stats(),
        }
    }

    /// Runs every sensor event up to `now_ns`, with the truth from `history`.
    pub(super) fn step(&mut self, now_ns: u64, history: &TruthHistory, feed: &TruthFeed) {
        if self.imu_next_ns.is_none() {
            // Powered with the rig: the first cycle and the first poll are now.
            self.imu_next_ns = Some(now_ns);
            self.imu_reader.connect(now_ns);
            self.lvdt_reader.connect(now_ns);
        }
        self.step_imu(now_ns, history);
        self.step_lvdt(now_ns, history, feed);
    }

    fn step_imu(&mut self, now_ns: u64, history: &TruthHistory) {
        while let Some(t) = self.imu_next_ns.filter(|&t| t <= now_ns) {
            self.imu_next_ns = Some(t + self.imu_period_ns);
            // Bytes that arrived before this cycle are read before its plug state changes.
            let reader = &mut self.imu_reader;
            self.imu_line.deliver(t, |b, at| reader.receive(b, at));
            match (self.imu.unplugged(), self.imu_plugged) {
                (true, true) => {
                    self.imu_plugged = false;
                    self.imu_line.cut();
                    self.imu_reader.disconnect(t);
                }
                (false, false) => {
                    self.imu_plugged = true;
                    self.imu_reader.connect(t);
                }
                _ => {}
            }
            if !self.imu_plugged {
                continue;
            }
            let latency = self.imu_latency_ns;
            let line = &mut self.imu_line;
            self.imu.cycle(
                t,
                |t_ns| truth_at(history, t_ns.saturating_sub(latency)),
                |segment| {
                    line.send(t, segment);
                },
            );
        }
        let reader = &mut self.imu_reader;
        self.imu_line.deliver(now_ns, |b, at| reader.receive(b, at));
        self.imu_reader.poll(now_ns);
    }

    fn step_lvdt(&mut self, now_ns: u64, history: &TruthHistory, feed: &TruthFeed) {
        loop {
            // The earliest event due; ties in the order a reply beats its own timeout.
            let events = [
                self.reply_line.next_arrival_ns(),
                self.lvdt_reader.deadline_ns(),
                self.reply.map(|r| r.at_ns),
                self.request_line.next_arrival_ns(),
                self.lvdt_reader.next_poll_ns(),
            ];
            let Some((kind, t)) = events
                .iter()
                .enumerate()
                .filter_map(|(k, t)| t.map(|t| (k, t)))
                .min_by_key(|&(k, t)| (t, k))
            else {
                break;
            };
            if t > now_ns {
                break;
            }
            match kind {
                0 => {
                    let reader = &mut self.lvdt_reader;
                    self.reply_line.deliver(t, |b, at| reader.receive(b, at));
                }
                1 => self.lvdt_reader.expire(t),
                2 => {
                    if let Some(r) = self.reply.take() {
                        self.reply_line.send(r.at_ns, &r.bytes[..r.len]);
                    }
                }
                3 => {
                    let mut rx = self.daq_rx;
                    let mut len = self.daq_rx_len;
                    self.request_line.deliver(t, |b, _| {
                        let n = b.len().min(REQUEST_LEN - len);
                        rx[len..len + n].copy_from_slice(&b[..n]);
                        len += n;
                    });
                    self.daq_rx = rx;
                    self.daq_rx_len = len;
                    self.device_hears(t, history, feed);
                }
                _ => {
                    let request = self.lvdt_reader.start(t);
                    self.request_line.send(t, &request);
                }
            }
        }
        self.lvdt_reader.poll(now_ns);
    }

    /// The DAQ has the bytes in `daq_rx` at `t`: a whole request is answered.
    fn device_hears(&mut self, t: u64, history: &TruthHistory, feed: &TruthFeed) {
        let decoded = rtu::decode_request(&self.daq_rx[..self.daq_rx_len]);
        let request = match decoded {
            Ok(None) => return,
            Ok(Some(r)) => r,
            // A corrupted request: the device stays silent.
            Err(_) => {
                self.daq_rx_len = 0;
                return;
            }
        };
        self.daq_rx_len = 0;
        let at_ns = t + self.turnaround_ns;
        // The answer's instant may lie past the last step: its truth is then the newest one.
        let disp_m = history
            .at_or_before(at_ns.saturating_sub(self.lvdt_latency_ns))
            .map_or(0.0, |s| s.disp_m);
        let volts = feed.volts_for_disp_m(disp_m);
        let answer = self.daq.answer(
            request.slave,
            request.function,
            request.address,
            request.count,
            volts,
        );
        let mut bytes = [0u8; MAX_REPLY_LEN];
        let len = match answer {
            DeviceAnswer::Silent => return,
            DeviceAnswer::Exception(code) => {
                let e = rtu::encode_exception(request.slave, request.function, code);
                bytes[..e.len()].copy_from_slice(&e);
                e.len()
            }
            DeviceAnswer::Registers(words) => rtu::encode_registers_reply(
                request.slave,
                request.function,
                words.as_slice(),
                &mut bytes,
            ),
        };
        self.reply = Some(PendingReply { at_ns, bytes, len });
    }
}

/// The IMU's truth at `t_ns` (the newest rig step not later).
fn truth_at(history: &TruthHistory, t_ns: u64) -> BoomTruth {
    history
        .at_or_before(t_ns)
        .map_or(BoomTruth::AT_REST, boom_truth)
}
