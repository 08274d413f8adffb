//! `--watch`: start a run and follow it to its end.
//!
//! Progress is redrawn in place on a terminal (at most 10 times a second) and printed as
//! plain lines otherwise (one per second of run time). Ctrl-C once asks the daemon for a
//! controlled stop and keeps watching; twice stops watching (the daemon carries on).

use std::io::{IsTerminal, Write};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use rigd::api::{
    Client, ClientError, Event, Push, RunInfo, RunOutcome, RunRequest, ServerMessage, Telemetry,
};
use tokio::signal::unix::{SignalKind, signal};

use super::render;

/// How often the run is looked up by `status`, in case its end event was lost.
const POLL: Duration = Duration::from_secs(2);

pub async fn run(
    client: &mut Client,
    run: RunRequest,
    json: bool,
) -> Result<ExitCode, ClientError> {
    let mut sigint = signal(SignalKind::interrupt()).map_err(ClientError::Io)?;
    client.subscribe(None).await?;
    let ack = client.start_run(run).await?;
    let name = ack.run.as_ref().map(|r| r.name.clone());
    let mut out = Output::new(json);
    if json {
        out.json_line(&ack);
    } else {
        out.note(&ack.message);
        if let Some(p) = ack.run.as_ref().and_then(|r| r.recording_path.as_ref()) {
            out.note(&format!("recording: {p}"));
        }
    }
    let mut stop_sent = false;
    let mut poll = tokio::time::interval(POLL);
    poll.tick().await;
    loop {
        tokio::select! {
            push = client.next_push() => match push? {
                None => {
                    out.clear();
                    eprintln!("rigctl: rigd closed the connection before the run ended");
                    return Ok(ExitCode::from(1));
                }
                Some(Push::Telemetry { dropped_frames, dropped_events, sample }) => {
                    if json {
                        out.json_line(&ServerMessage::Telemetry { dropped_frames, dropped_events, sample });
                    } else {
                        out.progress(&sample, dropped_frames);
                    }
                }
                Some(Push::Event(event)) => {
                    if json {
                        out.json_line(&ServerMessage::Event { event: event.clone() });
                    }
                    match event {
                        Event::RunEnded { run, .. }
                            if name.as_ref().is_none_or(|n| *n == run.name) =>
                        {
                            return Ok(out.finish(&run));
                        }
                        Event::Fault { fault, .. } if !json => out.note(&format!(
                            "FAULT: {} ({}, stop category {})",
                            fault.reason, fault.code, fault.stop_category
                        )),
                        Event::StateChanged { from, to, .. } if !json => {
                            out.note(&format!("state {from} -> {to}"));
                        }
                        Event::Notice { message, .. } if !json => out.note(&message),
                        _ => {}
                    }
                }
            },
            _ = sigint.recv() => {
                if stop_sent {
                    out.clear();
                    eprintln!("rigctl: stopped watching; the daemon carries on (see rigctl status)");
                    return Ok(ExitCode::from(1));
                }
                stop_sent = true;
                match client.stop().await {
                    Ok(ack) => out.note(&format!(
                        "{} (Ctrl-C again to stop watching)", ack.message
                    )),
                    Err(e) => out.note(&format!("stop failed: {e}")),
                }
            }
            _ = poll.tick() => {
                if let Some(run) = ended_without_event(client, name.as_deref()).await? {
                    if json {
                        let t_s = client.status().await?.status.t_s;
                        out.json_line(&ServerMessage::Event { event: Event::RunEnded { t_s, run: run.clone() } });
                    }
                    return Ok(out.finish(&run));
                }
            }
        }
    }
}

/// Our run, if the daemon says it has ended (for when its `run_ended` event was lost).
async fn ended_without_event(
    client: &mut Client,
    name: Option<&str>,
) -> Result<Option<RunInfo>, ClientError> {
    let Some(name) = name else { return Ok(None) };
    let status = client.status().await?;
    if status.status.run.as_ref().is_some_and(|r| r.name == name) {
        return Ok(None);
    }
    let runs = client.list_runs(Some(50)).await?;
    Ok(runs
        .runs
        .into_iter()
        .rev()
        .find(|r| r.name == name && r.outcome != RunOutcome::Active))
}

/// Progress output: in place on a terminal, plain lines otherwise, JSON lines with --json.
struct Output {
    json: bool,
    tty: bool,
    drawn: bool,
    last_draw: Option<Instant>,
    next_plain_s: f64,
}

impl Output {
    fn new(json: bool) -> Self {
        Self {
            json,
            tty: !json && std::io::stdout().is_terminal(),
            drawn: false,
            last_draw: None,
            next_plain_s: 0.0,
        }
    }

    fn json_line(&self, value: &impl serde::Serialize) {
        match serde_json::to_string(value) {
            Ok(line) => println!("{line}"),
            Err(e) => eprintln!("rigctl: cannot print JSON: {e}"),
        }
    }

    fn progress(&mut self, sample: &Telemetry, dropped_frames: u64) {
        let line = render::progress_line(sample, dropped_frames);
        if self.tty {
            if self
                .last_draw
                .is_some_and(|t| t.elapsed() < Duration::from_millis(100))
            {
                return;
            }
            print!("\r\x1b[2K{line}");
            let _ = std::io::stdout().flush();
            self.drawn = true;
            self.last_draw = Some(rigd::hw::wall::now());
        } else {
            let t = sample.run_elapsed_s.unwrap_or(sample.t_s);
            if t + 1e-9 >= self.next_plain_s {
                println!("{line}");
                self.next_plain_s = t.floor() + 1.0;
            }
        }
    }

    /// A line of its own above the progress line.
    fn note(&mut self, text: &str) {
        self.clear();
        println!("{text}");
    }

    fn clear(&mut self) {
        if self.tty && self.drawn {
            print!("\r\x1b[2K");
            let _ = std::io::stdout().flush();
            self.drawn = false;
            self.last_draw = None;
        }
    }

    /// Prints the final report; exit 0 only for a completed run.
    fn finish(&mut self, run: &RunInfo) -> ExitCode {
        if !self.json {
            self.clear();
            print!("{}", render::final_report(run));
        }
        if run.outcome == RunOutcome::Completed {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        }
    }
}
