//! The DAQ emulator: a Modbus RTU slave (tokio-modbus's RTU server) on the master side of a
//! pseudo-terminal, answering reads of the LVDT channel with the voltage from a truth
//! source, encoded as the configured register type (u16/i16 counts, saturated like an
//! ADC, or f32 volts in ABCD/CDAB order).
//!
//! It serves holding (0x03) and input (0x04) registers over the one-value block at the
//! configured address; requests outside it get ILLEGAL DATA ADDRESS, other functions
//! ILLEGAL FUNCTION, requests to other slaves no answer (as on a shared RS-485 bus).
//!
//! Faults, switched now ([`DaqEmulator::inject`]) or at a time of the injected clock
//! ([`DaqEmulator::schedule`]), checked on every request: no answer (the reader times out),
//! an exception code instead of data, and a stuck value (the register words freeze).

use std::collections::VecDeque;
use std::future::Future;
use std::path::PathBuf;
use std::pin::Pin;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use tokio::runtime::Handle;
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tokio_modbus::server::Service;
use tokio_modbus::server::rtu::Server;
use tokio_modbus::{Request, Response, SlaveRequest};

use super::imu_emulator::{EmulatorError, TruthFn};
use super::pty::PtyPort;
use super::rng::NoiseRng;
use crate::config::{RegisterType, WordOrder};
use crate::drivers::link::TimeSource;
use crate::drivers::modbus::registers::{RawValue, RegisterWords, encode};

/// Emulator settings.
#[derive(Debug, Clone, PartialEq)]
pub struct DaqEmulatorConfig {
    /// A symlink to keep pointed at the slave (`None`: use [`DaqEmulator::device_path`]).
    pub link_path: Option<PathBuf>,
    /// Slave address answered.
    pub slave_id: u8,
    /// Address of the value's first register.
    pub register: u16,
    /// Encoding.
    pub register_type: RegisterType,
    /// Word order of f32 values.
    pub word_order: WordOrder,
    /// Volts per count of integer registers.
    pub volts_per_count: f64,
    /// Gaussian noise on the voltage, 1σ, V.
    pub noise_std_volts: f64,
    /// Time from request to reply (conversion and turnaround).
    pub response_delay: Duration,
    /// A reply at t carries the truth of t − latency.
    pub latency: Duration,
    /// Noise seed.
    pub seed: u64,
}

impl Default for DaqEmulatorConfig {
    /// Slave 1, one i16 register at 0, ±10 V on ±32000 counts, no noise, no delay.
    fn default() -> Self {
        Self {
            link_path: None,
            slave_id: 1,
            register: 0,
            register_type: RegisterType::I16,
            word_order: WordOrder::Abcd,
            volts_per_count: 10.0 / 32_000.0,
            noise_std_volts: 0.0,
            response_delay: Duration::ZERO,
            latency: Duration::ZERO,
            seed: 1,
        }
    }
}

/// A fault switch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DaqFault {
    /// Stop answering (true) or answer again (false).
    NoAnswer(bool),
    /// Answer every read with this exception code (`None`: answer with data again).
    Exception(Option<u8>),
    /// Freeze (true) or release (false) the register words.
    Stuck(bool),
}

/// What the emulator did so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DaqEmulatorStats {
    /// Requests addressed to this slave.
    pub requests: u64,
    /// Answered with data.
    pub replies: u64,
    /// Answered with an exception.
    pub exceptions: u64,
    /// Left unanswered by the no-answer fault.
    pub unanswered: u64,
    /// Requests to other slaves (ignored).
    pub other_slaves: u64,
    /// Times the RTU server stopped on undecodable input and was restarted on a new pair.
    pub restarts: u64,
}

/// What the device answers to one request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeviceAnswer {
    /// Nothing (another slave's request, or the no-answer fault).
    Silent,
    /// An exception reply with this code.
    Exception(u8),
    /// The register words asked for.
    Registers(RegisterWords),
}

/// The DAQ's register logic without a port: faults, noise, encoding and the checks a real
/// module makes on a read. The pseudo-terminal emulator serves it through tokio-modbus's
/// RTU server; the mock rig's lock-step sensors call it directly with the request bytes
/// decoded by [`crate::drivers::modbus::rtu`]. Allocation-free.
#[derive(Debug, Clone)]
pub struct DaqDevice {
    config: DaqEmulatorConfig,
    rng: NoiseRng,
    no_answer: bool,
    exception: Option<u8>,
    stuck: Option<RegisterWords>,
    freeze_next: bool,
    stats: DaqEmulatorStats,
}

impl DaqDevice {
    /// A device as `config` describes (its port fields are not used).
    pub fn new(config: DaqEmulatorConfig) -> Self {
        Self {
            rng: NoiseRng::new(config.seed),
            config,
            no_answer: false,
            exception: None,
            stuck: None,
            freeze_next: false,
            stats: DaqEmulatorStats::default(),
        }
    }

    /// Its settings.
    pub fn config(&self) -> &DaqEmulatorConfig {
        &self.config
    }

    /// Switches `fault` from the next request on (a stuck value freezes at the words of
    /// the next answer).
    pub fn apply(&mut self, fault: DaqFault) {
        match fault {
            DaqFault::NoAnswer(on) => self.no_answer = on,
            DaqFault::Exception(code) => self.exception = code,
            DaqFault::Stuck(true) => self.freeze_next = self.stuck.is_none(),
            DaqFault::Stuck(false) => {
                self.stuck = None;
                self.freeze_next = false;
            }
        }
    }

    /// The answer to a read of `count` registers at `address` with function `function`,
    /// addressed to `slave`, while the LVDT gives `volts` (before the device's noise).
    pub fn answer(
        &mut self,
        slave: u8,
        function: u8,
        address: u16,
        count: u16,
        volts: f64,
    ) -> DeviceAnswer {
        let s = &mut self.stats;
        if slave != self.config.slave_id {
            s.other_slaves += 1;
            return DeviceAnswer::Silent;
        }
        s.requests += 1;
        if self.no_answer {
            s.unanswered += 1;
            return DeviceAnswer::Silent;
        }
        if let Some(code) = self.exception {
            s.exceptions += 1;
            return DeviceAnswer::Exception(code);
        }
        if function != 0x03 && function != 0x04 {
            s.exceptions += 1;
            return DeviceAnswer::Exception(ILLEGAL_FUNCTION);
        }
        let base = u32::from(self.config.register);
        let len = u32::from(self.config.register_type.register_count());
        let (addr, qty) = (u32::from(address), u32::from(count));
        if qty == 0 || qty > 125 {
            s.exceptions += 1;
            return DeviceAnswer::Exception(ILLEGAL_DATA_VALUE);
        }
        if addr < base || addr + qty > base + len {
            s.exceptions += 1;
            return DeviceAnswer::Exception(ILLEGAL_DATA_ADDRESS);
        }
        let words = match self.stuck {
            Some(w) => w,
            None => {
                let w = self.words(volts);
                if self.freeze_next {
                    self.stuck = Some(w);
                    self.freeze_next = false;
                }
                w
            }
        };
        let from = (addr - base) as usize;
        let part = words
            .as_slice()
            .get(from..from + qty as usize)
            .and_then(RegisterWords::from_slice)
            .unwrap_or_default();
        self.stats.replies += 1;
        DeviceAnswer::Registers(part)
    }

    /// Counters so far.
    pub fn stats(&self) -> DaqEmulatorStats {
        self.stats
    }

    /// The register words for `volts`, with noise.
    fn words(&mut self, mut volts: f64) -> RegisterWords {
        if self.config.noise_std_volts > 0.0 {
            volts += self.rng.gaussian(self.config.noise_std_volts);
        }
        let raw = match self.config.register_type {
            RegisterType::F32 => RawValue::Volts(volts as f32),
            RegisterType::U16 | RegisterType::I16 => {
                // Saturated by `encode`, like an ADC at its rails.
                let counts = volts / self.config.volts_per_count;
                RawValue::Counts(
                    counts
                        .round()
                        .clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32,
                )
            }
        };
        encode(raw, self.config.register_type, self.config.word_order)
    }
}

/// Modbus exception codes the device uses.
const ILLEGAL_FUNCTION: u8 = 0x01;
const ILLEGAL_DATA_ADDRESS: u8 = 0x02;
const ILLEGAL_DATA_VALUE: u8 = 0x03;

#[derive(Debug)]
struct State {
    pending: VecDeque<(u64, DaqFault)>,
    device: DaqDevice,
    restarts: u64,
}

fn lock(state: &Mutex<State>) -> MutexGuard<'_, State> {
    // Plain values behind the lock: still consistent after a panic elsewhere.
    state
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A running DAQ emulator. Dropping it stops the server and closes the pseudo-terminal.
#[derive(Debug)]
pub struct DaqEmulator {
    state: Arc<Mutex<State>>,
    path: watch::Receiver<Option<PathBuf>>,
    stop: watch::Sender<bool>,
    task: Option<JoinHandle<()>>,
}

impl DaqEmulator {
    /// Opens the pseudo-terminal and starts serving on `runtime`; `truth` gives the LVDT
    /// voltage at a time of the injected clock.
    pub fn start(
        runtime: &Handle,
        config: DaqEmulatorConfig,
        truth: TruthFn<f64>,
        time: TimeSource,
    ) -> Result<Self, EmulatorError> {
        let _entered = runtime.enter();
        let port = PtyPort::open(config.link_path.as_deref())?;
        let state = Arc::new(Mutex::new(State {
            pending: VecDeque::new(),
            device: DaqDevice::new(config.clone()),
            restarts: 0,
        }));
        let (path_tx, path) = watch::channel(Some(port.device_path().to_path_buf()));
        let (stop, stop_rx) = watch::channel(false);
        let service = DaqService {
            inner: Arc::new(ServiceInner {
                config: config.clone(),
                truth,
                time,
                state: Arc::clone(&state),
            }),
        };
        let task = runtime.spawn(serve(port, config.link_path, service, path_tx, stop_rx));
        Ok(Self {
            state,
            path,
            stop,
            task: Some(task),
        })
    }

    /// The path a reader should open.
    pub fn device_path(&self) -> Option<PathBuf> {
        self.path.borrow().clone()
    }

    /// Switches a fault for the next request.
    pub fn inject(&self, fault: DaqFault) {
        self.schedule(0, fault);
    }

    /// Switches a fault for requests at or after `at_ns` of the injected clock.
    pub fn schedule(&self, at_ns: u64, fault: DaqFault) {
        let mut s = lock(&self.state);
        let pos = s.pending.partition_point(|(t, _)| *t <= at_ns);
        s.pending.insert(pos, (at_ns, fault));
    }

    /// Counters so far.
    pub fn stats(&self) -> DaqEmulatorStats {
        let s = lock(&self.state);
        DaqEmulatorStats {
            restarts: s.restarts,
            ..s.device.stats()
        }
    }

    /// Stops the server and closes the pseudo-terminal.
    pub async fn stop(mut self) {
        let _ = self.stop.send(true);
        if let Some(task) = self.task.take() {
            let _ = task.await;
        }
    }
}

impl Drop for DaqEmulator {
    fn drop(&mut self) {
        if let Some(task) = &self.task {
            task.abort();
        }
    }
}

async fn serve(
    mut port: PtyPort,
    link: Option<PathBuf>,
    service: DaqService,
    path_tx: watch::Sender<Option<PathBuf>>,
    stop: watch::Receiver<bool>,
) {
    loop {
        let (master, guard) = port.into_master();
        let mut stop_signal = stop.clone();
        let abort = async move {
            let _ = stop_signal.wait_for(|&v| v).await;
        };
        let ended = Server::new(master)
            .serve_until(service.clone(), abort)
            .await;
        drop(guard);
        if matches!(ended, Ok(tokio_modbus::server::Terminated::Aborted)) || *stop.borrow() {
            break;
        }
        // The server gives up on undecodable input; come back on a fresh pair.
        lock(&service.inner.state).restarts += 1;
        port = loop {
            match PtyPort::open(link.as_deref()) {
                Ok(p) => break p,
                Err(_) => tokio::time::sleep(Duration::from_millis(50)).await,
            }
        };
        let _ = path_tx.send(Some(port.device_path().to_path_buf()));
    }
    let _ = path_tx.send(None);
}

struct ServiceInner {
    config: DaqEmulatorConfig,
    truth: TruthFn<f64>,
    time: TimeSource,
    state: Arc<Mutex<State>>,
}

#[derive(Clone)]
struct DaqService {
    inner: Arc<ServiceInner>,
}

type Reply = Result<Option<Response>, tokio_modbus::ExceptionCode>;

impl Service for DaqService {
    type Request = SlaveRequest<'static>;
    type Response = Option<Response>;
    type Exception = tokio_modbus::ExceptionCode;
    type Future = Pin<Box<dyn Future<Output = Reply> + Send>>;

    fn call(&self, req: Self::Request) -> Self::Future {
        let reply = self.inner.answer(req);
        let delay = self.inner.config.response_delay;
        Box::pin(async move {
            if !delay.is_zero() {
                tokio::time::sleep(delay).await;
            }
            reply
        })
    }
}

impl ServiceInner {
    fn answer(&self, req: SlaveRequest<'static>) -> Reply {
        let now_ns = self.time.now_ns();
        let mut s = lock(&self.state);
        while s.pending.front().is_some_and(|(t, _)| *t <= now_ns) {
            let Some((_, fault)) = s.pending.pop_front() else {
                break;
            };
            s.device.apply(fault);
        }
        let (function, address, count, holding) = match req.request {
            Request::ReadHoldingRegisters(a, q) => (0x03, a, q, true),
            Request::ReadInputRegisters(a, q) => (0x04, a, q, false),
            // Any other function: the device refuses it (after its fault switches).
            _ => (0x00, 0, 0, false),
        };
        let latency_ns = u64::try_from(self.config.latency.as_nanos()).unwrap_or(u64::MAX);
        let volts = (self.truth)(now_ns.saturating_sub(latency_ns));
        match s.device.answer(req.slave, function, address, count, volts) {
            DeviceAnswer::Silent => Ok(None),
            DeviceAnswer::Exception(code) => Err(tokio_modbus::ExceptionCode::new(code)),
            DeviceAnswer::Registers(words) => {
                let part = words.as_slice().to_vec();
                Ok(Some(if holding {
                    Response::ReadHoldingRegisters(part)
                } else {
                    Response::ReadInputRegisters(part)
                }))
            }
        }
    }
}
