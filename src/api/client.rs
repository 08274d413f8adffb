//! The client side of the operator API, used by `rigctl`: connect (with `hello`), one
//! method per request, answers matched to requests by `id`, and the push stream after
//! [`Client::subscribe`].
//!
//! A reader task parses every server line and hands it over a bounded channel, so
//! [`Client::next_push`] is cancel safe and can sit in a `tokio::select!` next to a signal
//! handler. Pushes that arrive while a request waits for its answer are kept (up to
//! [`Client::MAX_BUFFERED_PUSHES`], oldest dropped first) and returned by `next_push`.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::de::DeserializeOwned;
use tokio::io::{AsyncWriteExt, BufReader};
use tokio::net::UnixStream;
use tokio::net::unix::OwnedWriteHalf;
use tokio::sync::mpsc;
use tokio::task::JoinHandle;

use super::backend::{ApiError, CommandAck, RunRequest};
use super::fault::FaultRequest;
use super::line::{self, Line};
use super::protocol::{
    ControlInfo, HelloReply, PROTOCOL_VERSION, Request, RunList, ServerMessage, StatusReply,
    SubscribeReply,
};
use super::types::{Event, Telemetry};

/// Why a client call failed.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// No daemon to talk to.
    #[error("cannot connect to rigd at {}: {source} (is the daemon running?)", path.display())]
    Connect {
        /// The socket path tried.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The daemon answered with an error.
    #[error("rigd: {0}")]
    Daemon(#[from] ApiError),
    /// The daemon speaks another protocol version.
    #[error("rigd speaks protocol version {server}, this client version {client}")]
    Version {
        /// The server's version.
        server: u32,
        /// Ours.
        client: u32,
    },
    /// No answer in time.
    #[error("rigd did not answer `{request}` within {timeout_s} s")]
    Timeout {
        /// The request type.
        request: &'static str,
        /// The time waited, s.
        timeout_s: f64,
    },
    /// The daemon closed the connection.
    #[error("rigd closed the connection")]
    Closed,
    /// Reading or writing the socket failed.
    #[error("talking to rigd failed: {0}")]
    Io(#[source] std::io::Error),
    /// The daemon sent something this client does not understand.
    #[error("unexpected message from rigd: {0}")]
    Protocol(String),
}

impl ClientError {
    /// The daemon's error answer, if that is what this is.
    pub fn api_error(&self) -> Option<&ApiError> {
        match self {
            Self::Daemon(e) => Some(e),
            _ => None,
        }
    }
}

/// A message the server pushed after `subscribe`.
#[derive(Debug, Clone, PartialEq)]
pub enum Push {
    /// A telemetry sample, with this connection's loss counters.
    Telemetry {
        /// Frames lost so far because this client read too slowly.
        dropped_frames: u64,
        /// Events lost so far.
        dropped_events: u64,
        /// The sample.
        sample: Telemetry,
    },
    /// An event.
    Event(Event),
}

/// What the reader task hands over.
type Incoming = Result<ServerMessage, ClientError>;

/// A connection to rigd.
#[derive(Debug)]
pub struct Client {
    socket_path: PathBuf,
    writer: OwnedWriteHalf,
    incoming: mpsc::Receiver<Incoming>,
    pushes: VecDeque<Push>,
    lost_pushes: u64,
    next_id: u64,
    hello: HelloReply,
    timeout: Duration,
    reader: JoinHandle<()>,
}

impl Drop for Client {
    fn drop(&mut self) {
        self.reader.abort();
    }
}

impl Client {
    /// Answer timeout used unless changed with [`Client::set_timeout`].
    pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(10);
    /// Pushes kept while a request waits for its answer.
    pub const MAX_BUFFERED_PUSHES: usize = 4096;
    /// Longest server line accepted, bytes (a long run list is the largest answer).
    pub const MAX_LINE_BYTES: usize = 16 * 1024 * 1024;

    /// Connects to the daemon at `socket_path` and says `hello` as `client_name`.
    pub async fn connect(
        socket_path: impl AsRef<Path>,
        client_name: &str,
    ) -> Result<Self, ClientError> {
        let socket_path = socket_path.as_ref().to_path_buf();
        let connect_error = |source| ClientError::Connect {
            path: socket_path.clone(),
            source,
        };
        let stream =
            match tokio::time::timeout(Self::DEFAULT_TIMEOUT, UnixStream::connect(&socket_path))
                .await
            {
                Ok(Ok(s)) => s,
                Ok(Err(e)) => return Err(connect_error(e)),
                Err(_) => {
                    return Err(connect_error(std::io::Error::new(
                        std::io::ErrorKind::TimedOut,
                        "connection timed out",
                    )));
                }
            };
        let (read_half, writer) = stream.into_split();
        let (tx, incoming) = mpsc::channel(256);
        let reader = tokio::spawn(read_loop(BufReader::new(read_half), tx));
        let mut client = Self {
            socket_path,
            writer,
            incoming,
            pushes: VecDeque::new(),
            lost_pushes: 0,
            next_id: 1,
            hello: HelloReply {
                protocol: PROTOCOL_VERSION,
                server: String::new(),
                rig: String::new(),
                client_id: 0,
                control: ControlInfo {
                    holder: None,
                    you: false,
                },
            },
            timeout: Self::DEFAULT_TIMEOUT,
            reader,
        };
        let hello: HelloReply = client
            .call(&Request::Hello {
                protocol: PROTOCOL_VERSION,
                client: client_name.to_string(),
            })
            .await?;
        if hello.protocol != PROTOCOL_VERSION {
            return Err(ClientError::Version {
                server: hello.protocol,
                client: PROTOCOL_VERSION,
            });
        }
        client.hello = hello;
        Ok(client)
    }

    /// The socket path connected to.
    pub fn socket_path(&self) -> &Path {
        &self.socket_path
    }

    /// The server's `hello` answer.
    pub fn hello(&self) -> &HelloReply {
        &self.hello
    }

    /// Changes how long requests wait for their answer.
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    /// Pushes this client dropped itself because they piled up while it waited for an
    /// answer (server-side losses are in the telemetry counters).
    pub fn lost_pushes(&self) -> u64 {
        self.lost_pushes
    }

    /// Sends `request` and returns its `ok` payload decoded as `T`.
    pub async fn call<T: DeserializeOwned>(&mut self, request: &Request) -> Result<T, ClientError> {
        let id = self.next_id;
        self.next_id += 1;
        let line = request
            .encode(id)
            .map_err(|e| ClientError::Protocol(format!("cannot encode the request: {e}")))?;
        self.writer
            .write_all(line.as_bytes())
            .await
            .map_err(ClientError::Io)?;
        let timeout = self.timeout;
        let wait = async {
            loop {
                match self.incoming.recv().await {
                    None => return Err(ClientError::Closed),
                    Some(Err(e)) => return Err(e),
                    Some(Ok(msg)) => match msg {
                        ServerMessage::Ok { id: got, result } if got == id => {
                            return serde_json::from_value(result).map_err(|e| {
                                ClientError::Protocol(format!(
                                    "answer to `{}` has an unexpected shape: {e}",
                                    request.type_name()
                                ))
                            });
                        }
                        ServerMessage::Error {
                            id: Some(got),
                            error,
                        } if got == id => return Err(ClientError::Daemon(error)),
                        // An error about a line the server could not read: it was ours.
                        ServerMessage::Error { id: None, error } => {
                            return Err(ClientError::Daemon(error));
                        }
                        // An answer to an earlier request whose caller gave up waiting.
                        ServerMessage::Ok { .. } | ServerMessage::Error { .. } => {}
                        other => self.keep_push(other),
                    },
                }
            }
        };
        match tokio::time::timeout(timeout, wait).await {
            Ok(r) => r,
            Err(_) => Err(ClientError::Timeout {
                request: request.type_name(),
                timeout_s: timeout.as_secs_f64(),
            }),
        }
    }

    fn keep_push(&mut self, msg: ServerMessage) {
        if let Some(p) = as_push(msg) {
            if self.pushes.len() >= Self::MAX_BUFFERED_PUSHES {
                self.pushes.pop_front();
                self.lost_pushes += 1;
            }
            self.pushes.push_back(p);
        }
    }

    /// Daemon status and who holds control.
    pub async fn status(&mut self) -> Result<StatusReply, ClientError> {
        self.call(&Request::Status).await
    }

    /// Starts a run (takes control if nobody holds it).
    pub async fn start_run(&mut self, run: RunRequest) -> Result<CommandAck, ClientError> {
        self.call(&Request::StartRun { run }).await
    }

    /// Controlled park.
    pub async fn stop(&mut self) -> Result<CommandAck, ClientError> {
        self.call(&Request::Stop).await
    }

    /// Emergency stop.
    pub async fn estop(&mut self) -> Result<CommandAck, ClientError> {
        self.call(&Request::Estop).await
    }

    /// Re-arms after a latched fault.
    pub async fn reset_fault(&mut self) -> Result<CommandAck, ClientError> {
        self.call(&Request::ResetFault).await
    }

    /// Mock rig only: switches a simulated fault (takes control if nobody holds it). A
    /// daemon on the lab hardware answers `invalid_state`.
    pub async fn inject_fault(&mut self, fault: FaultRequest) -> Result<CommandAck, ClientError> {
        self.call(&Request::InjectFault { fault }).await
    }

    /// The newest `limit` runs (all up to the protocol's maximum if `None`).
    pub async fn list_runs(&mut self, limit: Option<usize>) -> Result<RunList, ClientError> {
        self.call(&Request::ListRuns { limit }).await
    }

    /// Starts the push stream (telemetry at `rate_hz`, default 20 Hz, plus events).
    pub async fn subscribe(&mut self, rate_hz: Option<f64>) -> Result<SubscribeReply, ClientError> {
        self.call(&Request::Subscribe { rate_hz }).await
    }

    /// Takes control.
    pub async fn take_control(&mut self) -> Result<ControlInfo, ClientError> {
        self.call(&Request::TakeControl).await
    }

    /// Releases control.
    pub async fn release_control(&mut self) -> Result<ControlInfo, ClientError> {
        self.call(&Request::ReleaseControl).await
    }

    /// The next pushed message; `Ok(None)` once the server has closed the connection.
    /// Cancel safe.
    pub async fn next_push(&mut self) -> Result<Option<Push>, ClientError> {
        if let Some(p) = self.pushes.pop_front() {
            return Ok(Some(p));
        }
        loop {
            match self.incoming.recv().await {
                None => return Ok(None),
                Some(Err(e)) => return Err(e),
                Some(Ok(msg)) => {
                    if let Some(p) = as_push(msg) {
                        return Ok(Some(p));
                    }
                }
            }
        }
    }
}

fn as_push(msg: ServerMessage) -> Option<Push> {
    match msg {
        ServerMessage::Telemetry {
            dropped_frames,
            dropped_events,
            sample,
        } => Some(Push::Telemetry {
            dropped_frames,
            dropped_events,
            sample,
        }),
        ServerMessage::Event { event } => Some(Push::Event(event)),
        ServerMessage::Ok { .. } | ServerMessage::Error { .. } => None,
    }
}

async fn read_loop<R>(mut reader: BufReader<R>, tx: mpsc::Sender<Incoming>)
where
    R: tokio::io::AsyncRead + Unpin,
{
    let mut buf = Vec::new();
    loop {
        let item = match line::read_line(&mut reader, &mut buf, Client::MAX_LINE_BYTES).await {
            Ok(Line::Eof) => return,
            Ok(Line::Oversized { len }) => Err(ClientError::Protocol(format!(
                "a line of {len} bytes exceeds the client's limit of {} bytes",
                Client::MAX_LINE_BYTES
            ))),
            Ok(Line::Complete) => ServerMessage::decode(&buf).map_err(|e| {
                ClientError::Protocol(format!("{e}: {}", String::from_utf8_lossy(&buf)))
            }),
            Err(e) => Err(ClientError::Io(e)),
        };
        let fatal = matches!(item, Err(ClientError::Io(_)));
        if tx.send(item).await.is_err() || fatal {
            return;
        }
    }
}
