//! The rig under test: where its API socket is, how to kill and restart its daemon, whether
//! it takes fault injections, and the two backends (a `rigd` spawned on the mock rig per
//! test; the lab daemon named by environment variables).

use std::future::Future;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::pin::Pin;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rigd::api::Client;

/// Config of the lab daemon (the file the daemon was started with).
pub const ENV_CONFIG: &str = "RIGD_HIL_CONFIG";
/// Socket of the lab daemon.
pub const ENV_SOCKET: &str = "RIGD_HIL_SOCKET";
/// Shell command that SIGKILLs the lab daemon and starts it again (restart scenario).
pub const ENV_RESTART: &str = "RIGD_HIL_RESTART_CMD";
/// Folder of the drive signals as the lab daemon sees them (default: this checkout's).
pub const ENV_SIGNALS: &str = "RIGD_HIL_SIGNALS";
/// Pid of the lab daemon (the soak samples its memory when set).
pub const ENV_PID: &str = "RIGD_HIL_PID";
/// `1`: the lab daemon takes `inject_fault` (it runs a mock config); fault scenarios run.
pub const ENV_INJECT: &str = "RIGD_HIL_INJECT";
/// Mock only: `--time-scale` of the spawned daemons (default 0: simulated, as fast as
/// possible; `system`: real time on the system clock).
pub const ENV_TIME_SCALE: &str = "RIGD_HIL_TIME_SCALE";

/// How long a spawned daemon may take to print `rigd: ready on …`.
const READY_TIMEOUT: Duration = Duration::from_secs(120);
/// How long a daemon may take to exit after SIGTERM (park, close the recording).
const EXIT_TIMEOUT: Duration = Duration::from_secs(60);

/// A rig the scenarios can run against.
pub trait RigUnderTest {
    /// `mock` or `lab`, for messages.
    fn backend(&self) -> &'static str;
    /// The daemon's API socket.
    fn socket(&self) -> &Path;
    /// SIGKILLs the daemon and starts it again; returns once the new daemon answers. `Err`
    /// with a skip reason when this backend cannot do it.
    fn kill_and_restart(&mut self) -> Result<(), String>;
    /// Whether the daemon takes `inject_fault` (mock configs only). `Err` with a skip reason.
    fn fault_injection(&self) -> Result<(), String>;
    /// The daemon's process id, when known (memory samples of the soak).
    fn daemon_pid(&self) -> Option<u32>;
    /// The folder holding the shipped drive signals, as the daemon sees it.
    fn signals_dir(&self) -> PathBuf;
    /// The rig config the daemon runs on (read here for the park pose and the rate).
    fn config_path(&self) -> PathBuf;
    /// Wall seconds a rig second may take at most (timeouts only; the mock's gated clock is
    /// normally faster than real time, a loaded debug build may be slower).
    fn wall_per_rig_s(&self) -> f64;
    /// The daemon's output so far (mock), for failure messages.
    fn log(&self) -> String;
}

/// The checkout's root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A boxed scenario future borrowing the rig.
pub type ScenarioFuture<'a> = Pin<Box<dyn Future<Output = ()> + 'a>>;

/// Connects a client to the rig's daemon (answer timeout generous for loaded machines).
pub async fn connect(rig: &dyn RigUnderTest) -> Client {
    let mut c = match Client::connect(rig.socket(), "rigd hil-tests scenarios").await {
        Ok(c) => c,
        Err(e) => panic!(
            "{} rig: {e}\n--- daemon log ---\n{}",
            rig.backend(),
            rig.log()
        ),
    };
    c.set_timeout(Duration::from_secs(30));
    c
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("tokio runtime")
}

/// Runs `scenario` against a fresh `rigd` on the mock rig.
pub fn run_on_mock<F>(name: &str, scenario: F)
where
    F: for<'a> FnOnce(&'a mut dyn RigUnderTest) -> ScenarioFuture<'a>,
{
    let mut rig = MockDaemon::start(name);
    runtime().block_on(scenario(&mut rig));
    rig.shutdown();
}

/// Runs `scenario` against a fresh mock daemon on the system clock (real time, the sensor
/// emulators on pseudo-terminals read by the daemon's serial reader tasks).
pub fn run_on_mock_system_clock<F>(name: &str, scenario: F)
where
    F: for<'a> FnOnce(&'a mut dyn RigUnderTest) -> ScenarioFuture<'a>,
{
    let mut rig = MockDaemon::start_with(name, None);
    runtime().block_on(scenario(&mut rig));
    rig.shutdown();
}

/// Lab scenarios share one daemon: one at a time even when the harness runs tests in
/// parallel.
static LAB_LOCK: Mutex<()> = Mutex::new(());

/// Runs `scenario` against the lab daemon, or prints why it is skipped.
pub fn run_on_lab<F>(name: &str, scenario: F)
where
    F: for<'a> FnOnce(&'a mut dyn RigUnderTest) -> ScenarioFuture<'a>,
{
    let mut rig = match LabRig::from_env() {
        Ok(r) => r,
        Err(var) => {
            println!("skipped: {var} is not set (lab scenario {name})");
            return;
        }
    };
    let _guard = LAB_LOCK.lock().unwrap_or_else(|p| p.into_inner());
    runtime().block_on(scenario(&mut rig));
}

/// Prints a skip line and tells the caller to return: `if skip(rig.fault_injection()) { return }`.
pub fn skipped(r: Result<(), String>) -> bool {
    match r {
        Ok(()) => false,
        Err(why) => {
            println!("skipped: {why}");
            true
        }
    }
}

/// A `rigd` on `rig-configs/mock-rig.toml`, spawned for one test, with its own socket and
/// recording folder under the temp dir.
pub struct MockDaemon {
    dir: PathBuf,
    socket: PathBuf,
    child: Option<Child>,
    log: Arc<Mutex<String>>,
    /// `--time-scale` (`None`: the system clock).
    time_scale: Option<String>,
}

impl MockDaemon {
    /// Spawns the daemon on the clock `RIGD_HIL_TIME_SCALE` names (default simulated,
    /// unpaced) and waits for `rigd: ready on <socket>`.
    pub fn start(name: &str) -> Self {
        let time_scale = match std::env::var(ENV_TIME_SCALE) {
            Ok(s) if s == "system" => None,
            Ok(s) => Some(s),
            Err(_) => Some("0".to_string()),
        };
        Self::start_with(name, time_scale)
    }

    /// Spawns the daemon with `--time-scale` `time_scale` (`None`: on the system clock).
    pub fn start_with(name: &str, time_scale: Option<String>) -> Self {
        let dir = std::env::temp_dir().join(format!("rigd-hil-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let mut d = Self {
            socket: dir.join("rigd.sock"),
            dir,
            child: None,
            log: Arc::new(Mutex::new(String::new())),
            time_scale,
        };
        d.spawn();
        d
    }

    /// The recording folder.
    pub fn runs_dir(&self) -> PathBuf {
        self.dir.join("runs")
    }

    fn spawn(&mut self) {
        let mut command = Command::new(env!("CARGO_BIN_EXE_rigd"));
        command
            .arg("--config")
            .arg(repo_root().join("rig-configs/mock-rig.toml"))
            .arg("--socket")
            .arg(&self.socket)
            .arg("--recording-folder")
            .arg(self.runs_dir());
        if let Some(scale) = &self.time_scale {
            command.arg("--time-scale").arg(scale);
        }
        let mut child = command
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn rigd");
        let (ready_tx, ready_rx) = mpsc::channel();
        let stderr = child.stderr.take().expect("stderr");
        let stdout = child.stdout.take().expect("stdout");
        let log = Arc::clone(&self.log);
        std::thread::spawn(move || collect(stderr, &log, Some(ready_tx)));
        let log = Arc::clone(&self.log);
        std::thread::spawn(move || collect(stdout, &log, None));
        let deadline = Instant::now() + READY_TIMEOUT;
        loop {
            match ready_rx.recv_timeout(Duration::from_millis(100)) {
                Ok(()) => break,
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    let status = child.wait().ok();
                    panic!(
                        "rigd exited ({status:?}) before it was ready\n--- daemon log ---\n{}",
                        self.log()
                    );
                }
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                let _ = child.wait();
                panic!(
                    "rigd was not ready within {READY_TIMEOUT:?}\n--- daemon log ---\n{}",
                    self.log()
                );
            }
        }
        self.child = Some(child);
    }

    /// SIGTERM and wait for the exit; a daemon that does not exit cleanly fails the test
    /// (unless it is already failing).
    pub fn shutdown(&mut self) {
        let Some(mut child) = self.child.take() else {
            return;
        };
        let _ = Command::new("kill")
            .arg("-TERM")
            .arg(child.id().to_string())
            .status();
        let deadline = Instant::now() + EXIT_TIMEOUT;
        let status = loop {
            match child.try_wait() {
                Ok(Some(s)) => break Some(s),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(20));
                }
                _ => {
                    let _ = child.kill();
                    let _ = child.wait();
                    break None;
                }
            }
        };
        if std::thread::panicking() {
            eprintln!("--- daemon log ---\n{}", self.log());
            return;
        }
        match status {
            Some(s) if s.success() => {
                let _ = std::fs::remove_dir_all(&self.dir);
            }
            other => panic!(
                "rigd did not exit 0 after SIGTERM within {EXIT_TIMEOUT:?}: {other:?}\n--- daemon log ---\n{}",
                self.log()
            ),
        }
    }
}

impl Drop for MockDaemon {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
            if std::thread::panicking() {
                eprintln!("--- daemon log ---\n{}", self.log());
            }
        }
    }
}

/// Copies a daemon stream into `log`; signals `ready` at the ready line.
fn collect(stream: impl Read, log: &Mutex<String>, ready: Option<mpsc::Sender<()>>) {
    for line in BufReader::new(stream).lines() {
        let Ok(line) = line else { return };
        if let Some(tx) = &ready
            && line.starts_with("rigd: ready on ")
        {
            let _ = tx.send(());
        }
        let mut l = log.lock().unwrap_or_else(|p| p.into_inner());
        l.push_str(&line);
        l.push('\n');
    }
}

impl RigUnderTest for MockDaemon {
    fn backend(&self) -> &'static str {
        "mock"
    }

    fn socket(&self) -> &Path {
        &self.socket
    }

    fn kill_and_restart(&mut self) -> Result<(), String> {
        if let Some(mut child) = self.child.take() {
            child.kill().map_err(|e| format!("SIGKILL rigd: {e}"))?;
            let _ = child.wait();
        }
        self.spawn();
        Ok(())
    }

    fn fault_injection(&self) -> Result<(), String> {
        Ok(())
    }

    fn daemon_pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    fn signals_dir(&self) -> PathBuf {
        repo_root().join("drive-signals")
    }

    fn config_path(&self) -> PathBuf {
        repo_root().join("rig-configs/mock-rig.toml")
    }

    fn wall_per_rig_s(&self) -> f64 {
        3.0
    }

    fn log(&self) -> String {
        self.log.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }
}

/// The lab daemon, already running, named by the environment.
pub struct LabRig {
    config: PathBuf,
    socket: PathBuf,
    restart: Option<String>,
    signals: PathBuf,
    pid: Option<u32>,
    inject: bool,
}

impl LabRig {
    /// From `RIGD_HIL_*`; `Err(name)` of the first required variable that is not set.
    pub fn from_env() -> Result<Self, &'static str> {
        let var = |name| std::env::var(name).ok().filter(|v| !v.is_empty());
        let config = var(ENV_CONFIG).ok_or(ENV_CONFIG)?;
        let socket = var(ENV_SOCKET).ok_or(ENV_SOCKET)?;
        Ok(Self {
            config: PathBuf::from(config),
            socket: PathBuf::from(socket),
            restart: var(ENV_RESTART),
            signals: var(ENV_SIGNALS)
                .map_or_else(|| repo_root().join("drive-signals"), PathBuf::from),
            pid: var(ENV_PID).and_then(|p| p.parse().ok()),
            inject: var(ENV_INJECT).as_deref() == Some("1"),
        })
    }
}

impl RigUnderTest for LabRig {
    fn backend(&self) -> &'static str {
        "lab"
    }

    fn socket(&self) -> &Path {
        &self.socket
    }

    fn kill_and_restart(&mut self) -> Result<(), String> {
        let cmd = self
            .restart
            .as_ref()
            .ok_or_else(|| format!("{ENV_RESTART} is not set"))?;
        let status = Command::new("sh")
            .arg("-c")
            .arg(cmd)
            .status()
            .map_err(|e| format!("{ENV_RESTART}: {e}"))?;
        if !status.success() {
            panic!("{ENV_RESTART} `{cmd}` failed: {status}");
        }
        // The restarted daemon: wait until its socket answers.
        let deadline = Instant::now() + READY_TIMEOUT;
        while std::os::unix::net::UnixStream::connect(&self.socket).is_err() {
            assert!(
                Instant::now() < deadline,
                "the lab daemon did not answer on {} within {READY_TIMEOUT:?} of the restart",
                self.socket.display()
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        Ok(())
    }

    fn fault_injection(&self) -> Result<(), String> {
        if self.inject {
            Ok(())
        } else {
            Err(format!(
                "{ENV_INJECT} is not set (fault injection needs a daemon on a mock config)"
            ))
        }
    }

    fn daemon_pid(&self) -> Option<u32> {
        self.pid
    }

    fn signals_dir(&self) -> PathBuf {
        self.signals.clone()
    }

    fn config_path(&self) -> PathBuf {
        self.config.clone()
    }

    fn wall_per_rig_s(&self) -> f64 {
        1.0
    }

    fn log(&self) -> String {
        String::from("(the lab daemon's log is in its journal: journalctl -u rigd)")
    }
}
