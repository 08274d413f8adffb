//! The daemon side of the operator API: a Unix-socket server on the tokio runtime that
//! talks to the daemon only through [`DaemonBackend`].
//!
//! - Every connection is its own task with a bounded outbound queue
//!   ([`ServerConfig::outbound_queue`] lines). Answers wait for room in it (so only a client
//!   that does not read its answers stalls, and only itself); pushed telemetry and events
//!   never wait: what does not fit is dropped and counted, reported to the client in the
//!   `dropped_frames` / `dropped_events` fields of later telemetry. Nothing a client does
//!   can block the backend or another client.
//! - Control: one client at a time. `take_control` takes it; every request that needs it
//!   (`start_run`, `stop`, `reset_fault`) takes it implicitly when nobody holds it (and
//!   gives it back if the request fails). It is
//!   released by `release_control` or when the holder disconnects; a run keeps running when
//!   its client goes away. `estop` is accepted from every client, in control or not.
//! - A bad line (not JSON, wrong shape, over 64 KiB) gets an error answer, changes nothing,
//!   and the connection stays open.

mod connection;
mod control;
mod socket;
mod subscription;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Duration;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{UnixListener, UnixStream};
use tokio::sync::watch;
use tokio::task::{JoinHandle, JoinSet};

use super::backend::{ApiError, ClientInfo, DaemonBackend};
use super::protocol::ServerMessage;
use crate::config::ApiConfig;

/// Why the server could not start.
#[derive(Debug, thiserror::Error)]
pub enum ServerError {
    /// A server already answers on the socket path.
    #[error(
        "{}: another process is listening on this socket (is rigd already running?)",
        path.display()
    )]
    InUse {
        /// The socket path.
        path: PathBuf,
    },
    /// Something other than a socket is in the way.
    #[error("{}: exists and is not a socket; not removing it", path.display())]
    NotASocket {
        /// The socket path.
        path: PathBuf,
    },
    /// The path cannot be a Unix socket path.
    #[error("{}: {reason}", path.display())]
    BadPath {
        /// The socket path.
        path: PathBuf,
        /// Why not.
        reason: String,
    },
    /// A file-system or socket call failed.
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        /// The path involved.
        path: PathBuf,
        /// What we tried, e.g. `bind`.
        action: &'static str,
        /// The operating system's error.
        source: std::io::Error,
    },
}

/// Server settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ServerConfig {
    /// Socket path to listen on.
    pub socket_path: PathBuf,
    /// Name and version the server gives in `hello`, e.g. `rigd 0.1.0`.
    pub server_name: String,
    /// Lines each connection may have queued for sending (answers, telemetry, events).
    pub outbound_queue: usize,
    /// Clients served fully at once. Up to as many again are served e-stop only (`hello`
    /// and `estop`; everything else is answered `busy`), so an e-stop always gets through;
    /// beyond that a connection is answered `busy` and closed.
    pub max_clients: usize,
}

impl ServerConfig {
    /// Default outbound queue length per connection, lines.
    pub const DEFAULT_OUTBOUND_QUEUE: usize = 64;
    /// Default limit of concurrent clients.
    pub const DEFAULT_MAX_CLIENTS: usize = 32;

    /// Settings for `socket_path` with the defaults, named after this crate's version.
    pub fn new(socket_path: impl Into<PathBuf>) -> Self {
        Self {
            socket_path: socket_path.into(),
            server_name: concat!("rigd ", env!("CARGO_PKG_VERSION")).to_string(),
            outbound_queue: Self::DEFAULT_OUTBOUND_QUEUE,
            max_clients: Self::DEFAULT_MAX_CLIENTS,
        }
    }

    /// Settings from the rig config's `[api]` section.
    pub fn from_rig(api: &ApiConfig) -> Self {
        Self::new(api.socket_path.clone())
    }

    /// Queue slots kept free of telemetry for answers and events: a quarter of the queue.
    fn answer_reserve(&self) -> usize {
        (self.outbound_queue / 4).max(1)
    }
}

/// What the connection tasks share.
struct Shared {
    backend: Arc<dyn DaemonBackend>,
    config: ServerConfig,
    control: control::Control,
    /// Fully served connections.
    clients: AtomicUsize,
    /// Connections over `max_clients`, served e-stop only.
    estop_only_clients: AtomicUsize,
}

impl Shared {
    fn counter(&self, estop_only: bool) -> &AtomicUsize {
        if estop_only {
            &self.estop_only_clients
        } else {
            &self.clients
        }
    }
}

/// A running API server. [`ApiServer::shutdown`] stops it; dropping it stops it too
/// (without waiting for the connections to close).
pub struct ApiServer {
    socket_path: PathBuf,
    socket_id: socket::FileId,
    shared: Arc<Shared>,
    shutdown: watch::Sender<bool>,
    accept_task: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for ApiServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ApiServer")
            .field("socket_path", &self.socket_path)
            .finish_non_exhaustive()
    }
}

impl ApiServer {
    /// Binds the socket (mode 0660; a stale socket file is replaced, a live one refused)
    /// and starts serving on the current tokio runtime.
    pub async fn start(
        config: ServerConfig,
        backend: Arc<dyn DaemonBackend>,
    ) -> Result<Self, ServerError> {
        let (listener, socket_id) = socket::bind(&config.socket_path).await?;
        let socket_path = config.socket_path.clone();
        let shared = Arc::new(Shared {
            backend,
            config: ServerConfig {
                outbound_queue: config.outbound_queue.max(4),
                max_clients: config.max_clients.max(1),
                ..config
            },
            control: control::Control::default(),
            clients: AtomicUsize::new(0),
            estop_only_clients: AtomicUsize::new(0),
        });
        let (shutdown, shutdown_rx) = watch::channel(false);
        let accept_task = tokio::spawn(accept_loop(listener, shared.clone(), shutdown_rx));
        Ok(Self {
            socket_path,
            socket_id,
            shared,
            shutdown,
            accept_task: Some(accept_task),
        })
    }

    /// The socket path served.
    pub fn socket_path(&self) -> &Path {
        &self.socket_path
    }

    /// Clients connected now (fully served and e-stop only).
    pub fn connected_clients(&self) -> usize {
        self.shared.clients.load(Ordering::Relaxed)
            + self.shared.estop_only_clients.load(Ordering::Relaxed)
    }

    /// The client holding control, if any.
    pub fn control_holder(&self) -> Option<ClientInfo> {
        self.shared.control.holder()
    }

    /// Stops accepting, closes every connection (queued answers get a short grace to go
    /// out), waits for the tasks, and removes the socket file.
    pub async fn shutdown(mut self) {
        let _ = self.shutdown.send(true);
        if let Some(task) = self.accept_task.take() {
            let _ = task.await;
        }
        socket::remove_own(&self.socket_path, self.socket_id);
    }
}

impl Drop for ApiServer {
    fn drop(&mut self) {
        if self.accept_task.is_some() {
            let _ = self.shutdown.send(true);
            socket::remove_own(&self.socket_path, self.socket_id);
        }
    }
}

/// How long connections get to finish after shutdown before they are aborted.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(3);

/// Pause after a failed accept (e.g. out of file descriptors) before the next.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(100);

async fn accept_loop(
    listener: UnixListener,
    shared: Arc<Shared>,
    mut shutdown: watch::Receiver<bool>,
) {
    let next_id = AtomicU64::new(1);
    let mut connections = JoinSet::new();
    loop {
        tokio::select! {
            _ = shutdown.changed() => break,
            Some(_) = connections.join_next(), if !connections.is_empty() => {}
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => {
                    let max = shared.config.max_clients;
                    let estop_only = if shared.clients.load(Ordering::Relaxed) < max {
                        false
                    } else if shared.estop_only_clients.load(Ordering::Relaxed) < max {
                        true
                    } else {
                        connections.spawn(turn_away(stream, max));
                        continue;
                    };
                    shared.counter(estop_only).fetch_add(1, Ordering::Relaxed);
                    let client_id = next_id.fetch_add(1, Ordering::Relaxed);
                    let shared = shared.clone();
                    let shutdown = shutdown.clone();
                    connections.spawn(async move {
                        connection::serve(stream, shared.clone(), client_id, estop_only, shutdown)
                            .await;
                        shared.counter(estop_only).fetch_sub(1, Ordering::Relaxed);
                    });
                }
                Err(_) => tokio::time::sleep(ACCEPT_BACKOFF).await,
            },
        }
    }
    drop(listener);
    let drain = async { while connections.join_next().await.is_some() {} };
    if tokio::time::timeout(SHUTDOWN_GRACE, drain).await.is_err() {
        connections.abort_all();
        while connections.join_next().await.is_some() {}
    }
}

async fn turn_away(mut stream: UnixStream, max_clients: usize) {
    let line = ServerMessage::Error {
        id: None,
        error: ApiError::busy(format!(
            "too many clients ({} connected); try again later",
            2 * max_clients
        )),
    }
    .encode();
    // Say why, then linger until the client hangs up (at most a second), so its first
    // request does not meet a closed socket before it has read the answer.
    let _ = tokio::time::timeout(Duration::from_secs(1), async {
        stream.write_all(line.as_bytes()).await?;
        stream.shutdown().await?;
        let mut sink = [0u8; 1024];
        while stream.read(&mut sink).await? > 0 {}
        Ok::<(), std::io::Error>(())
    })
    .await;
}
