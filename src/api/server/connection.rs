//! One client connection: a reader loop that answers requests in order, a writer task that
//! drains the connection's bounded outbound queue, and, after `subscribe`, a push stream.

use std::sync::Arc;
use std::time::Duration;

use tokio::io::{AsyncWriteExt, BufReader};
use tokio::net::UnixStream;
use tokio::net::unix::OwnedWriteHalf;
use tokio::sync::{mpsc, watch};

use super::Shared;
use super::subscription::{Drops, Subscription};
use crate::api::backend::{ApiError, ClientInfo, ErrorCode, OperatorCommand};
use crate::api::line::{self, Line};
use crate::api::protocol::{
    self, DEFAULT_TELEMETRY_RATE_HZ, HelloReply, MAX_LIST_RUNS, MAX_REQUEST_LINE_BYTES,
    PROTOCOL_VERSION, Request, RunList, ServerMessage, StatusReply, SubscribeReply,
};

/// How long queued answers may take to reach a client that has closed its side, before
/// the connection is dropped anyway.
const FLUSH_TIMEOUT: Duration = Duration::from_secs(2);

/// Longest client name kept from `hello`, characters.
const MAX_CLIENT_NAME_CHARS: usize = 120;

/// Serves one client until it disconnects or the server shuts down.
pub(super) async fn serve(
    stream: UnixStream,
    shared: Arc<Shared>,
    client_id: u64,
    estop_only: bool,
    mut shutdown: watch::Receiver<bool>,
) {
    let cred = stream.peer_cred().ok();
    let info = ClientInfo {
        client_id,
        name: String::new(),
        uid: cred.as_ref().map(|c| c.uid()),
        pid: cred.as_ref().and_then(|c| c.pid()),
    };
    let (read_half, write_half) = stream.into_split();
    let (tx, rx) = mpsc::channel::<String>(shared.config.outbound_queue);
    let mut writer = tokio::spawn(write_loop(write_half, rx));
    let mut conn = Connection {
        shared: shared.clone(),
        info,
        out: tx,
        subscription: None,
        drops: Arc::new(Drops::default()),
        estop_only,
    };
    let mut reader = BufReader::new(read_half);
    let mut buf = Vec::new();
    loop {
        let read = tokio::select! {
            _ = shutdown.changed() => break,
            r = line::read_line(&mut reader, &mut buf, MAX_REQUEST_LINE_BYTES) => r,
        };
        let reply = match read {
            Err(_) | Ok(Line::Eof) => break,
            Ok(Line::Oversized { len }) => ServerMessage::Error {
                id: None,
                error: ApiError::malformed(format!(
                    "request line of {len} bytes is longer than the limit of \
                     {MAX_REQUEST_LINE_BYTES} bytes; ignored"
                )),
            },
            Ok(Line::Complete) if buf.iter().all(u8::is_ascii_whitespace) => continue,
            Ok(Line::Complete) => conn.handle_line(&buf),
        };
        // Answers wait for room (they are never dropped); only this client stalls if it
        // does not read them.
        let sent = tokio::select! {
            _ = shutdown.changed() => break,
            r = conn.out.send(reply.encode()) => r,
        };
        if sent.is_err() {
            break; // the writer ended: the client closed its side
        }
    }
    shared.control.release(client_id);
    let Connection {
        subscription, out, ..
    } = conn;
    drop(subscription);
    drop(out);
    if tokio::time::timeout(FLUSH_TIMEOUT, &mut writer)
        .await
        .is_err()
    {
        writer.abort();
    }
}

async fn write_loop(mut write_half: OwnedWriteHalf, mut rx: mpsc::Receiver<String>) {
    while let Some(line) = rx.recv().await {
        if write_half.write_all(line.as_bytes()).await.is_err() {
            return;
        }
    }
    let _ = write_half.shutdown().await;
}

struct Connection {
    shared: Arc<Shared>,
    info: ClientInfo,
    out: mpsc::Sender<String>,
    subscription: Option<Subscription>,
    drops: Arc<Drops>,
    /// Over the client limit: only `hello` and `estop` are served.
    estop_only: bool,
}

impl Connection {
    fn handle_line(&mut self, line: &[u8]) -> ServerMessage {
        match protocol::decode_request(line) {
            Ok((id, request)) => self.handle(id, request),
            Err(bad) => ServerMessage::Error {
                id: bad.id,
                error: bad.error,
            },
        }
    }

    fn handle(&mut self, id: u64, request: Request) -> ServerMessage {
        let error = |error: ApiError| ServerMessage::Error {
            id: Some(id),
            error,
        };
        if self.estop_only && !matches!(request, Request::Hello { .. } | Request::Estop) {
            return error(ApiError::busy(format!(
                "too many clients ({} connected): this connection is served e-stop only; \
                 try again later",
                self.shared.config.max_clients
            )));
        }
        // A request that needs control takes it when nobody holds it, and gives it back if
        // it fails, so that an error answer changes nothing.
        let mut took_control = false;
        if request.needs_control() {
            match self.shared.control.acquire(&self.info) {
                Ok(took) => took_control = took,
                Err(holder) => {
                    return error(ApiError::new(
                        ErrorCode::NotInControl,
                        format!(
                            "{} needs control, which {holder} holds; only e-stop is open to \
                             everyone",
                            request.type_name()
                        ),
                    ));
                }
            }
        }
        let backend = &self.shared.backend;
        match request {
            Request::Hello { protocol, client } => {
                if protocol != PROTOCOL_VERSION {
                    return error(ApiError::refused(
                        format!(
                            "protocol version {protocol} is not supported; this daemon speaks \
                             version {PROTOCOL_VERSION}"
                        ),
                        Vec::new(),
                    ));
                }
                self.info.name = client.chars().take(MAX_CLIENT_NAME_CHARS).collect();
                self.shared.control.update(&self.info);
                ServerMessage::ok(
                    id,
                    &HelloReply {
                        protocol: PROTOCOL_VERSION,
                        server: self.shared.config.server_name.clone(),
                        rig: backend.status().rig,
                        client_id: self.info.client_id,
                        control: self.shared.control.info_for(self.info.client_id),
                    },
                )
            }
            Request::Status => ServerMessage::ok(
                id,
                &StatusReply {
                    status: backend.status(),
                    control: self.shared.control.info_for(self.info.client_id),
                },
            ),
            Request::StartRun { run } => {
                self.submit(id, OperatorCommand::StartRun(run), took_control)
            }
            Request::Stop => self.submit(id, OperatorCommand::Stop, took_control),
            Request::Estop => self.submit(id, OperatorCommand::EStop, false),
            Request::ResetFault => self.submit(id, OperatorCommand::ResetFault, took_control),
            Request::InjectFault { fault } => {
                self.submit(id, OperatorCommand::InjectFault(fault), took_control)
            }
            Request::ListRuns { limit } => {
                let mut runs = backend.list_runs();
                let total = runs.len();
                let keep = limit.unwrap_or(MAX_LIST_RUNS).min(total);
                runs.drain(..total - keep);
                ServerMessage::ok(id, &RunList { total, runs })
            }
            Request::Subscribe { rate_hz } => {
                let rate_hz = rate_hz.unwrap_or(DEFAULT_TELEMETRY_RATE_HZ);
                match &self.subscription {
                    Some(s) => s.set_rate(rate_hz),
                    None => {
                        self.subscription = Some(Subscription::start(
                            backend.telemetry(),
                            backend.events(),
                            self.out.clone(),
                            rate_hz,
                            self.shared.config.answer_reserve(),
                            self.drops.clone(),
                        ));
                    }
                }
                ServerMessage::ok(id, &SubscribeReply { rate_hz })
            }
            Request::TakeControl => match self.shared.control.acquire(&self.info) {
                Ok(_) => ServerMessage::ok(id, &self.shared.control.info_for(self.info.client_id)),
                Err(holder) => error(ApiError::busy(format!("control is held by {holder}"))),
            },
            Request::ReleaseControl => {
                if self.shared.control.release(self.info.client_id) {
                    ServerMessage::ok(id, &self.shared.control.info_for(self.info.client_id))
                } else {
                    error(ApiError::new(
                        ErrorCode::NotInControl,
                        "release_control: this client does not hold control",
                    ))
                }
            }
        }
    }

    fn submit(&self, id: u64, cmd: OperatorCommand, took_control: bool) -> ServerMessage {
        match self.shared.backend.submit(cmd, &self.info) {
            Ok(ack) => ServerMessage::ok(id, &ack),
            Err(error) => {
                if took_control {
                    self.shared.control.release(self.info.client_id);
                }
                ServerMessage::Error {
                    id: Some(id),
                    error,
                }
            }
        }
    }
}
