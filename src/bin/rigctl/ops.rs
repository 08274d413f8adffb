//! Operator commands that talk to a running rigd over its socket: `status`, `run`,
//! `release`, `hold`, `stop`, `estop`, `reset`, `runs`.
//!
//! Exit codes: 0 ok; 1 the daemon refused or failed (or a watched run did not complete);
//! 2 cannot connect, or bad usage.

mod render;
mod watch;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{ArgGroup, Args, Subcommand};
use rigd::api::{
    Client, ClientError, FilePose, HoldRun, ReleaseRun, ReleaseTarget, RunRequest, SignalRun,
};
use rigd::config::ApiConfig;
use serde::Serialize;

/// How to reach the daemon and how to print.
#[derive(Args, Debug, Clone)]
pub struct Conn {
    /// The daemon's socket (the rig config's `[api] socket_path`).
    #[arg(long, value_name = "PATH", default_value = ApiConfig::DEFAULT_SOCKET_PATH)]
    socket: PathBuf,
    /// Print JSON for scripts instead of tables (one object; with --watch, one per line).
    #[arg(long)]
    json: bool,
}

/// Watching a started run.
#[derive(Args, Debug, Clone, Copy)]
pub struct Watch {
    /// Follow the run: progress, time left and live sim-vs-measured figures, then the final
    /// comparison and the recording. Ctrl-C once asks for a controlled stop, twice detaches.
    #[arg(long)]
    watch: bool,
}

#[derive(Subcommand, Debug)]
pub enum OpsCommand {
    /// Show the daemon's state, fault, run progress, drives, sensors and loop timing.
    Status {
        #[command(flatten)]
        conn: Conn,
    },
    /// Start a drive-signal run from a signal spec (engage, ramp in, play, ramp out, park).
    Run {
        /// Signal spec (TOML); sent as an absolute path when it exists here.
        spec: PathBuf,
        /// Factor on every sample of the drive signal (> 0).
        #[arg(long, default_value_t = 1.0, value_name = "X")]
        amplitude_scale: f64,
        /// Suspension-model parameter set for this run instead of the rig config's.
        #[arg(long, value_parser = SignalRun::PARAMETER_SETS)]
        parameters: Option<String>,
        /// Free text stored with the recording.
        #[arg(long)]
        label: Option<String>,
        #[command(flatten)]
        watch: Watch,
        #[command(flatten)]
        conn: Conn,
    },
    /// Step-release test: tilt or raise the boom, then release it.
    #[command(group(ArgGroup::new("target").required(true).args(["roll_deg", "lift_mm"])))]
    Release {
        /// Tilt the boom by this roll before the release, deg (paper: 5.7).
        #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
        roll_deg: Option<f64>,
        /// Raise the boom centre by this much before the release, mm (paper: 50).
        #[arg(long, value_name = "MM", allow_negative_numbers = true)]
        lift_mm: Option<f64>,
        /// Record this long after the release, s (daemon default otherwise).
        #[arg(long, value_name = "S")]
        record_s: Option<f64>,
        #[command(flatten)]
        watch: Watch,
        #[command(flatten)]
        conn: Conn,
    },
    /// Hold one platform pose for a time, then park.
    Hold {
        /// Surge, m.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        surge_m: f64,
        /// Sway, m.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        sway_m: f64,
        /// Heave, m.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        heave_m: f64,
        /// Roll, deg (positive lifts the left side).
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        roll_deg: f64,
        /// Pitch, deg (positive puts the nose down).
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        pitch_deg: f64,
        /// Yaw, deg.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        yaw_deg: f64,
        /// How long to hold, s.
        #[arg(long, value_name = "S")]
        duration_s: f64,
        #[command(flatten)]
        watch: Watch,
        #[command(flatten)]
        conn: Conn,
    },
    /// Controlled park: ramp out of the run, park, disable.
    Stop {
        #[command(flatten)]
        conn: Conn,
    },
    /// Emergency stop (quick stop, then drives disabled); accepted from any client.
    Estop {
        #[command(flatten)]
        conn: Conn,
    },
    /// Re-arm after a latched fault. Never restarts motion.
    Reset {
        #[command(flatten)]
        conn: Conn,
    },
    /// List the daemon's runs with their outcome and figures.
    Runs {
        /// Show only the newest N runs.
        #[arg(long, value_name = "N")]
        limit: Option<usize>,
        #[command(flatten)]
        conn: Conn,
    },
}

const CLIENT_NAME: &str = concat!("rigctl ", env!("CARGO_PKG_VERSION"));

pub fn run(cmd: OpsCommand) -> anyhow::Result<ExitCode> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    Ok(runtime.block_on(dispatch(cmd)))
}

/// A command's own failure: bad usage (2) or what the client reported.
enum Failure {
    Usage(String),
    Client(ClientError),
}

impl From<ClientError> for Failure {
    fn from(e: ClientError) -> Self {
        Self::Client(e)
    }
}

async fn dispatch(cmd: OpsCommand) -> ExitCode {
    let json = match &cmd {
        OpsCommand::Status { conn }
        | OpsCommand::Run { conn, .. }
        | OpsCommand::Release { conn, .. }
        | OpsCommand::Hold { conn, .. }
        | OpsCommand::Stop { conn }
        | OpsCommand::Estop { conn }
        | OpsCommand::Reset { conn }
        | OpsCommand::Runs { conn, .. } => conn.json,
    };
    match execute(cmd).await {
        Ok(code) => code,
        Err(Failure::Usage(m)) => {
            eprintln!("rigctl: {m}");
            ExitCode::from(2)
        }
        Err(Failure::Client(e)) => {
            if let (true, Some(api)) = (json, e.api_error()) {
                print_json(&serde_json::json!({ "error": api }));
            }
            eprintln!("rigctl: {e}");
            match e {
                ClientError::Connect { .. } => ExitCode::from(2),
                _ => ExitCode::from(1),
            }
        }
    }
}

async fn connect(conn: &Conn) -> Result<Client, Failure> {
    Ok(Client::connect(&conn.socket, CLIENT_NAME).await?)
}

async fn execute(cmd: OpsCommand) -> Result<ExitCode, Failure> {
    match cmd {
        OpsCommand::Status { conn } => {
            let reply = connect(&conn).await?.status().await?;
            if conn.json {
                print_json(&reply);
            } else {
                print!("{}", render::status(&reply));
            }
            Ok(ExitCode::SUCCESS)
        }
        OpsCommand::Run {
            spec,
            amplitude_scale,
            parameters,
            label,
            watch,
            conn,
        } => {
            let spec = spec_for_daemon(&spec)?;
            let run = SignalRun::new(spec, amplitude_scale, parameters, label).map_err(usage)?;
            start(RunRequest::Signal(run), watch, &conn).await
        }
        OpsCommand::Release {
            roll_deg,
            lift_mm,
            record_s,
            watch,
            conn,
        } => {
            let target = match (roll_deg, lift_mm) {
                (Some(r), None) => ReleaseTarget::RollDeg(r),
                (None, Some(l)) => ReleaseTarget::LiftMm(l),
                _ => return Err(usage("give --roll-deg or --lift-mm")),
            };
            let run = ReleaseRun::new(target, record_s).map_err(usage)?;
            start(RunRequest::Release(run), watch, &conn).await
        }
        OpsCommand::Hold {
            surge_m,
            sway_m,
            heave_m,
            roll_deg,
            pitch_deg,
            yaw_deg,
            duration_s,
            watch,
            conn,
        } => {
            let pose = FilePose {
                surge_m,
                sway_m,
                heave_m,
                roll_deg,
                pitch_deg,
                yaw_deg,
            };
            let run = HoldRun::new(pose, duration_s).map_err(usage)?;
            start(RunRequest::Hold(run), watch, &conn).await
        }
        OpsCommand::Stop { conn } => {
            let ack = connect(&conn).await?.stop().await?;
            print_ack(&ack, conn.json);
            Ok(ExitCode::SUCCESS)
        }
        OpsCommand::Estop { conn } => {
            let ack = connect(&conn).await?.estop().await?;
            print_ack(&ack, conn.json);
            Ok(ExitCode::SUCCESS)
        }
        OpsCommand::Reset { conn } => {
            let ack = connect(&conn).await?.reset_fault().await?;
            print_ack(&ack, conn.json);
            Ok(ExitCode::SUCCESS)
        }
        OpsCommand::Runs { limit, conn } => {
            if limit == Some(0) {
                return Err(usage("--limit must be at least 1"));
            }
            let list = connect(&conn).await?.list_runs(limit).await?;
            if conn.json {
                print_json(&list);
            } else {
                print!("{}", render::runs(&list));
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

async fn start(run: RunRequest, watch: Watch, conn: &Conn) -> Result<ExitCode, Failure> {
    let mut client = connect(conn).await?;
    if watch.watch {
        return Ok(watch::run(&mut client, run, conn.json).await?);
    }
    let ack = client.start_run(run).await?;
    print_ack(&ack, conn.json);
    Ok(ExitCode::SUCCESS)
}

fn usage(m: impl Into<String>) -> Failure {
    Failure::Usage(m.into())
}

/// The spec path as the daemon should see it: absolute if the file exists here (the daemon
/// runs in another folder), as given otherwise (the daemon may know it).
fn spec_for_daemon(spec: &Path) -> Result<String, Failure> {
    let path = std::fs::canonicalize(spec).unwrap_or_else(|_| spec.to_path_buf());
    path.to_str()
        .map(str::to_string)
        .ok_or_else(|| usage(format!("{}: path is not valid UTF-8", spec.display())))
}

fn print_ack(ack: &rigd::api::CommandAck, json: bool) {
    if json {
        print_json(ack);
    } else {
        println!("{}", ack.message);
        if let Some(path) = ack.run.as_ref().and_then(|r| r.recording_path.as_ref()) {
            println!("recording: {path}");
        }
    }
}

fn print_json(value: &impl Serialize) {
    match serde_json::to_string_pretty(value) {
        Ok(text) => println!("{text}"),
        Err(e) => eprintln!("rigctl: cannot print JSON: {e}"),
    }
}
