//! An in-process classic-CAN bus: several endpoints, broadcast delivery into bounded queues,
//! arbitration by identifier, fault injection (bus-off, error counters, dropped frames) and an
//! optional frame log.
//!
//! Delivery happens in batches: every frame queued since the previous delivery is put on the
//! "wire" when any endpoint receives (or on [`MockCanBus::deliver`]). Within a batch the bus
//! arbitrates like CAN: each endpoint's transmit queue is a FIFO (as in a SocketCAN qdisc and
//! a single-mailbox controller), and among the queue heads the lowest identifier wins. A
//! sender does not receive its own frames.
//!
//! The endpoints share the bus through a mutex: uncontended (the mock rig steps master and
//! drives on one thread), it costs a few tens of nanoseconds and never blocks in practice.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use crate::hw::{BusState, BusStatus, CanFrame, CanIoError, CanTransport};

/// Default transmit queue length per endpoint, frames.
pub const DEFAULT_TX_CAPACITY: usize = 64;
/// Default receive queue length per endpoint, frames.
pub const DEFAULT_RX_CAPACITY: usize = 256;

/// Identifies an endpoint of a [`MockCanBus`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EndpointId(pub usize);

/// A frame as it went over the wire, with its sender.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoggedFrame {
    /// Delivery order since the log was started.
    pub seq: u64,
    /// Sending endpoint.
    pub from: EndpointId,
    /// The frame.
    pub frame: CanFrame,
}

#[derive(Debug)]
struct Endpoint {
    name: &'static str,
    tx: VecDeque<CanFrame>,
    rx: VecDeque<CanFrame>,
    status: BusStatus,
}

#[derive(Debug, Clone, Copy)]
struct DropRule {
    id: Option<u16>,
    from: Option<EndpointId>,
    remaining: u32,
}

#[derive(Debug)]
struct Inner {
    endpoints: Vec<Endpoint>,
    tx_capacity: usize,
    rx_capacity: usize,
    drops: Vec<DropRule>,
    dropped: u64,
    delivered: u64,
    log: Option<Vec<LoggedFrame>>,
    seq: u64,
}

impl Inner {
    fn deliver(&mut self) {
        loop {
            // Arbitration: the lowest identifier among the queue heads wins.
            let mut winner: Option<(usize, u16)> = None;
            for (i, e) in self.endpoints.iter().enumerate() {
                if let Some(f) = e.tx.front()
                    && winner.is_none_or(|(_, id)| f.id() < id)
                {
                    winner = Some((i, f.id()));
                }
            }
            let Some((from, _)) = winner else { return };
            let Some(frame) = self.endpoints[from].tx.pop_front() else {
                return;
            };
            if self.take_drop(from, &frame) {
                self.dropped += 1;
                continue;
            }
            self.delivered += 1;
            if let Some(log) = &mut self.log {
                log.push(LoggedFrame {
                    seq: self.seq,
                    from: EndpointId(from),
                    frame,
                });
            }
            self.seq += 1;
            let cap = self.rx_capacity;
            for (i, e) in self.endpoints.iter_mut().enumerate() {
                if i == from || e.status.state == BusState::BusOff {
                    continue;
                }
                if e.rx.len() >= cap {
                    e.status.rx_overrun_count = e.status.rx_overrun_count.saturating_add(1);
                } else {
                    e.rx.push_back(frame);
                }
            }
        }
    }

    fn take_drop(&mut self, from: usize, frame: &CanFrame) -> bool {
        for rule in &mut self.drops {
            if rule.remaining > 0
                && rule.id.is_none_or(|id| id == frame.id())
                && rule.from.is_none_or(|f| f.0 == from)
            {
                rule.remaining -= 1;
                return true;
            }
        }
        false
    }
}

/// The bus. Cloning gives another handle to the same bus.
#[derive(Debug, Clone)]
pub struct MockCanBus {
    inner: Arc<Mutex<Inner>>,
}

impl Default for MockCanBus {
    fn default() -> Self {
        Self::new()
    }
}

impl MockCanBus {
    /// A bus with the default queue lengths.
    pub fn new() -> Self {
        Self::with_capacity(DEFAULT_TX_CAPACITY, DEFAULT_RX_CAPACITY)
    }

    /// A bus whose endpoints queue at most `tx_capacity` frames to send and `rx_capacity`
    /// received frames (at least 1 each).
    pub fn with_capacity(tx_capacity: usize, rx_capacity: usize) -> Self {
        Self {
            inner: Arc::new(Mutex::new(Inner {
                endpoints: Vec::new(),
                tx_capacity: tx_capacity.max(1),
                rx_capacity: rx_capacity.max(1),
                drops: Vec::new(),
                dropped: 0,
                delivered: 0,
                log: None,
                seq: 0,
            })),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        lock(&self.inner)
    }

    /// Attaches a new endpoint named `name` (for diagnostics).
    pub fn endpoint(&self, name: &'static str) -> MockCanEndpoint {
        let mut g = self.lock();
        let (tx, rx) = (g.tx_capacity, g.rx_capacity);
        g.endpoints.push(Endpoint {
            name,
            tx: VecDeque::with_capacity(tx),
            rx: VecDeque::with_capacity(rx),
            status: BusStatus::default(),
        });
        MockCanEndpoint {
            inner: Arc::clone(&self.inner),
            id: EndpointId(g.endpoints.len() - 1),
        }
    }

    /// Puts every queued frame on the wire now (receiving does this too).
    pub fn deliver(&self) {
        self.lock().deliver();
    }

    /// Name given to an endpoint.
    pub fn endpoint_name(&self, id: EndpointId) -> Option<&'static str> {
        self.lock().endpoints.get(id.0).map(|e| e.name)
    }

    /// Drives an endpoint's controller bus-off: its queued frames are lost, sends fail with
    /// [`CanIoError::BusOff`] and it receives nothing until [`MockCanBus::recover`].
    pub fn inject_bus_off(&self, id: EndpointId) {
        let mut g = self.lock();
        if let Some(e) = g.endpoints.get_mut(id.0) {
            e.tx.clear();
            e.rx.clear();
            if e.status.state != BusState::BusOff {
                e.status.bus_off_count = e.status.bus_off_count.saturating_add(1);
            }
            e.status.state = BusState::BusOff;
            e.status.tx_error_count = 255;
            e.status.error_report_count = e.status.error_report_count.saturating_add(1);
        }
    }

    /// Brings an endpoint back to error-active with zero error counters.
    pub fn recover(&self, id: EndpointId) {
        let mut g = self.lock();
        if let Some(e) = g.endpoints.get_mut(id.0) {
            e.status.state = BusState::ErrorActive;
            e.status.tx_error_count = 0;
            e.status.rx_error_count = 0;
        }
    }

    /// Sets an endpoint's error counters; its state follows the fault-confinement thresholds
    /// (a transmit count above 255 means bus-off, as [`MockCanBus::inject_bus_off`]).
    pub fn set_error_counters(&self, id: EndpointId, tx_error_count: u16, rx_error_count: u16) {
        let state = BusState::from_counters(tx_error_count, rx_error_count);
        if state == BusState::BusOff {
            self.inject_bus_off(id);
            return;
        }
        let mut g = self.lock();
        if let Some(e) = g.endpoints.get_mut(id.0) {
            e.status.state = state;
            e.status.tx_error_count = tx_error_count.min(255) as u8;
            e.status.rx_error_count = rx_error_count.min(255) as u8;
            e.status.error_report_count = e.status.error_report_count.saturating_add(1);
        }
    }

    /// Loses the next `count` frames with identifier `id` (any id if `None`) from sender
    /// `from` (any sender if `None`) on the wire.
    pub fn drop_frames(&self, id: Option<u16>, from: Option<EndpointId>, count: u32) {
        self.lock().drops.push(DropRule {
            id,
            from,
            remaining: count,
        });
    }

    /// Frames lost by [`MockCanBus::drop_frames`] so far.
    pub fn dropped_frames(&self) -> u64 {
        self.lock().dropped
    }

    /// Frames delivered so far.
    pub fn delivered_frames(&self) -> u64 {
        self.lock().delivered
    }

    /// Starts (or restarts, emptying) the frame log. Logging allocates; keep it off in
    /// allocation tests and benchmarks.
    pub fn start_log(&self) {
        self.lock().log = Some(Vec::new());
    }

    /// Takes the frames logged so far (logging continues).
    pub fn take_log(&self) -> Vec<LoggedFrame> {
        let mut g = self.lock();
        g.deliver();
        g.log.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// Status of an endpoint.
    pub fn status(&self, id: EndpointId) -> BusStatus {
        self.lock()
            .endpoints
            .get(id.0)
            .map(|e| e.status)
            .unwrap_or_default()
    }
}

fn lock(m: &Mutex<Inner>) -> MutexGuard<'_, Inner> {
    // A panic while holding the lock leaves plain queues behind; they are still usable.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// One node's attachment to a [`MockCanBus`].
#[derive(Debug)]
pub struct MockCanEndpoint {
    inner: Arc<Mutex<Inner>>,
    id: EndpointId,
}

impl MockCanEndpoint {
    /// This endpoint's id on the bus (for fault injection).
    pub fn id(&self) -> EndpointId {
        self.id
    }

    /// A handle to the bus this endpoint is on.
    pub fn bus(&self) -> MockCanBus {
        MockCanBus {
            inner: Arc::clone(&self.inner),
        }
    }
}

impl CanTransport for MockCanEndpoint {
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), CanIoError> {
        let mut g = lock(&self.inner);
        let cap = g.tx_capacity;
        let Some(e) = g.endpoints.get_mut(self.id.0) else {
            return Err(CanIoError::InterfaceDown { errno: 19 });
        };
        if e.status.state == BusState::BusOff {
            return Err(CanIoError::BusOff);
        }
        if e.tx.len() >= cap {
            return Err(CanIoError::WouldBlock);
        }
        e.tx.push_back(*frame);
        Ok(())
    }

    fn try_recv(&mut self) -> Result<CanFrame, CanIoError> {
        let mut g = lock(&self.inner);
        g.deliver();
        let Some(e) = g.endpoints.get_mut(self.id.0) else {
            return Err(CanIoError::InterfaceDown { errno: 19 });
        };
        e.rx.pop_front().ok_or(CanIoError::WouldBlock)
    }

    fn bus_status(&self) -> BusStatus {
        lock(&self.inner)
            .endpoints
            .get(self.id.0)
            .map(|e| e.status)
            .unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(id: u16) -> CanFrame {
        CanFrame::new(id, &[id as u8]).unwrap()
    }

    fn drain(e: &mut MockCanEndpoint) -> Vec<u16> {
        let mut ids = Vec::new();
        while let Ok(fr) = e.try_recv() {
            ids.push(fr.id());
        }
        ids
    }

    #[test]
    fn broadcast_to_all_but_the_sender() {
        let bus = MockCanBus::new();
        let mut a = bus.endpoint("a");
        let mut b = bus.endpoint("b");
        let mut c = bus.endpoint("c");
        a.try_send(&f(0x123)).unwrap();
        assert_eq!(drain(&mut b), [0x123]);
        assert_eq!(drain(&mut c), [0x123]);
        assert_eq!(drain(&mut a), Vec::<u16>::new());
        assert_eq!(a.try_recv(), Err(CanIoError::WouldBlock));
    }

    #[test]
    fn arbitration_lowest_id_among_queue_heads_each_sender_fifo() {
        let bus = MockCanBus::new();
        let mut master = bus.endpoint("master");
        let mut d1 = bus.endpoint("d1");
        let mut d2 = bus.endpoint("d2");
        let mut spy = bus.endpoint("spy");
        // The master queued RPDO then SYNC; the drives queue TPDOs.
        master.try_send(&f(0x201)).unwrap();
        master.try_send(&f(0x080)).unwrap();
        d2.try_send(&f(0x182)).unwrap();
        d1.try_send(&f(0x181)).unwrap();
        // TPDOs beat the RPDO; the master's own SYNC stays behind its RPDO (FIFO).
        assert_eq!(drain(&mut spy), [0x181, 0x182, 0x201, 0x080]);
        let _ = (&mut d1, &mut d2);
    }

    #[test]
    fn bounded_queues_would_block_and_count_overruns() {
        let bus = MockCanBus::with_capacity(2, 3);
        let mut a = bus.endpoint("a");
        let mut b = bus.endpoint("b");
        a.try_send(&f(1)).unwrap();
        a.try_send(&f(2)).unwrap();
        assert_eq!(a.try_send(&f(3)), Err(CanIoError::WouldBlock));
        bus.deliver();
        for id in 3..5 {
            a.try_send(&f(id)).unwrap();
        }
        bus.deliver();
        assert_eq!(b.bus_status().rx_overrun_count, 1);
        assert_eq!(drain(&mut b), [1, 2, 3]);
    }

    #[test]
    fn bus_off_and_recovery() {
        let bus = MockCanBus::new();
        let mut a = bus.endpoint("a");
        let mut b = bus.endpoint("b");
        a.try_send(&f(5)).unwrap();
        bus.inject_bus_off(a.id());
        assert_eq!(a.bus_status().state, BusState::BusOff);
        assert_eq!(a.bus_status().bus_off_count, 1);
        assert_eq!(a.try_send(&f(6)), Err(CanIoError::BusOff));
        // The queued frame was lost with the controller.
        assert_eq!(drain(&mut b), Vec::<u16>::new());
        b.try_send(&f(7)).unwrap();
        assert_eq!(drain(&mut a), Vec::<u16>::new());
        bus.recover(a.id());
        assert_eq!(a.bus_status().state, BusState::ErrorActive);
        a.try_send(&f(8)).unwrap();
        assert_eq!(drain(&mut b), [8]);
    }

    #[test]
    fn error_counters_set_the_state() {
        let bus = MockCanBus::new();
        let a = bus.endpoint("a");
        bus.set_error_counters(a.id(), 130, 0);
        assert_eq!(a.bus_status().state, BusState::ErrorPassive);
        assert_eq!(a.bus_status().tx_error_count, 130);
        bus.set_error_counters(a.id(), 100, 0);
        assert_eq!(a.bus_status().state, BusState::ErrorWarning);
        bus.set_error_counters(a.id(), 300, 0);
        assert_eq!(a.bus_status().state, BusState::BusOff);
    }

    #[test]
    fn dropped_frames_and_log() {
        let bus = MockCanBus::new();
        let mut a = bus.endpoint("a");
        let mut b = bus.endpoint("b");
        bus.start_log();
        bus.drop_frames(Some(0x201), None, 2);
        for _ in 0..3 {
            a.try_send(&f(0x201)).unwrap();
        }
        a.try_send(&f(0x202)).unwrap();
        assert_eq!(drain(&mut b), [0x201, 0x202]);
        assert_eq!(bus.dropped_frames(), 2);
        let log = bus.take_log();
        assert_eq!(log.len(), 2);
        assert_eq!(log[0].from, a.id());
        assert_eq!(log[1].seq, 1);
        assert_eq!(bus.endpoint_name(b.id()), Some("b"));
    }
}
