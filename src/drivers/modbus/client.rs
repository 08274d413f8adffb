//! One LVDT poll over Modbus RTU: a read of the configured register(s) with a timeout,
//! errors sorted into device exceptions and link failures. Used by the reader task and by
//! `rigctl daq read`. Transport-generic: any `AsyncRead + AsyncWrite` (a serial port, a
//! duplex stream in tests).

use std::io;
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncWrite};
use tokio_modbus::client::{Client as _, Context};
use tokio_modbus::{ProtocolError, Request, Response, Slave};

use super::error::{DaqError, LinkFailure, ModbusException};
use super::registers::{RawValue, RegisterWords, decode};
use crate::config::{LvdtSensor, RegisterKind, RegisterType, WordOrder};

/// What to read and how long to wait.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PollSettings {
    /// Slave address, 1..=247.
    pub slave_id: u8,
    /// First register, wire address.
    pub register: u16,
    /// Holding (0x03) or input (0x04) registers.
    pub register_kind: RegisterKind,
    /// Value encoding.
    pub register_type: RegisterType,
    /// Word order of f32 values.
    pub word_order: WordOrder,
    /// Reply timeout.
    pub timeout: Duration,
}

impl PollSettings {
    /// From the rig config's `[sensors.lvdt]`.
    pub fn from_rig(s: &LvdtSensor) -> Self {
        Self {
            slave_id: s.slave_id,
            register: s.register,
            register_kind: s.register_kind,
            register_type: s.register_type,
            word_order: s.word_order,
            timeout: Duration::from_secs_f64(s.timeout_s),
        }
    }

    /// The Modbus function code of the read.
    pub fn function_code(&self) -> u8 {
        match self.register_kind {
            RegisterKind::Holding => 0x03,
            RegisterKind::Input => 0x04,
        }
    }
}

/// A reply: the words and their decoded value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// Register words as received.
    pub words: RegisterWords,
    /// Decoded value.
    pub raw: RawValue,
}

/// A Modbus RTU client bound to one slave and register.
pub struct DaqClient {
    ctx: Context,
    settings: PollSettings,
}

impl std::fmt::Debug for DaqClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DaqClient")
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

impl DaqClient {
    /// Attaches to an open transport.
    pub fn attach<T>(transport: T, settings: PollSettings) -> Self
    where
        T: AsyncRead + AsyncWrite + Unpin + Send + 'static,
    {
        Self {
            ctx: tokio_modbus::client::rtu::attach_slave(transport, Slave(settings.slave_id)),
            settings,
        }
    }

    /// The settings.
    pub fn settings(&self) -> &PollSettings {
        &self.settings
    }

    /// One read of the value's registers. The request is abandoned at the timeout; a reply
    /// arriving later is discarded before the next request is sent.
    pub async fn read(&mut self) -> Result<Reading, DaqError> {
        let s = self.settings;
        let count = s.register_type.register_count();
        // `call` rather than tokio-modbus's `read_*_registers`: those debug-assert that the
        // reply carries the requested register count, so a short reply would panic in a
        // debug build. The count is checked by `decode` below instead.
        let request = match s.register_kind {
            RegisterKind::Holding => Request::ReadHoldingRegisters(s.register, count),
            RegisterKind::Input => Request::ReadInputRegisters(s.register, count),
        };
        let call = self.ctx.call(request);
        let words = match tokio::time::timeout(s.timeout, call).await {
            Err(_elapsed) => {
                return Err(LinkFailure::Timeout {
                    slave: s.slave_id,
                    timeout_ms: s.timeout.as_millis() as u64,
                }
                .into());
            }
            Ok(Err(tokio_modbus::Error::Transport(source))) => {
                return Err(LinkFailure::Io {
                    slave: s.slave_id,
                    source,
                }
                .into());
            }
            Ok(Err(tokio_modbus::Error::Protocol(p))) => {
                return Err(LinkFailure::Protocol {
                    slave: s.slave_id,
                    reason: protocol_reason(&p),
                }
                .into());
            }
            Ok(Ok(Err(code))) => {
                return Err(ModbusException {
                    slave: s.slave_id,
                    function: s.function_code(),
                    code: code.into(),
                }
                .into());
            }
            Ok(Ok(Ok(
                Response::ReadHoldingRegisters(words) | Response::ReadInputRegisters(words),
            ))) => words,
            // tokio-modbus checks the function code, so this is another reply kind only if it
            // misbehaves; refuse it like any mismatched reply.
            Ok(Ok(Ok(other))) => {
                return Err(LinkFailure::Protocol {
                    slave: s.slave_id,
                    reason: format!("reply {other:?} does not answer a register read"),
                }
                .into());
            }
        };
        let raw = decode(&words, s.register_type, s.word_order)
            .map_err(|e| LinkFailure::register(s.slave_id, e))?;
        let words = RegisterWords::from_slice(&words).ok_or_else(|| LinkFailure::Io {
            slave: s.slave_id,
            source: io::Error::new(io::ErrorKind::InvalidData, "too many registers"),
        })?;
        Ok(Reading { words, raw })
    }
}

fn protocol_reason(p: &ProtocolError) -> String {
    match p {
        ProtocolError::HeaderMismatch { message, .. } => format!("header mismatch: {message}"),
        ProtocolError::FunctionCodeMismatch { request, .. } => {
            format!("function code mismatch (request {request})")
        }
    }
}
