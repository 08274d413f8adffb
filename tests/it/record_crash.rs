//! A recording whose daemon died: no summary, no footer, maybe half a chunk. The reader must
//! return every intact chunk and say `truncated`, never fail.
//!
//! Deterministic kill: the recorder's status barrier guarantees every queued record has been
//! handled, so a copy of the file then is exactly what a SIGKILL at that moment leaves on
//! disk (the open chunk lives only in memory). Cutting that copy, and the finished file, at
//! arbitrary byte offsets covers every state a crash can leave, since the file only ever
//! grows by whole chunks written in one go. Expected contents come from the `mcap` crate's
//! own summary of the finished file. A second test kills a real child process.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed step is a failed test

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

use rigd::record::message::{RecordedEvent, metadata, topic};
use rigd::record::reader::{self, Recording};
use rigd::record::{Record, RecordSender, Recorder, TickRecord, queue};

use crate::support::record_common::*;

fn send_run(tx: &RecordSender, n: u64) -> Vec<TickRecord> {
    let mut sent = Vec::new();
    for k in 0..n {
        if let Some(e) = event_before(k, PERIOD_NS) {
            tx.try_send(Record::Event(e)).unwrap();
        }
        let t = tick(k, PERIOD_NS);
        tx.try_send(Record::Tick(t)).unwrap();
        sent.push(t);
    }
    sent
}

/// (end offset, ticks) of each chunk of a finished file, per the mcap crate.
fn chunk_ticks(finished: &[u8]) -> Vec<(usize, u64)> {
    let summary = mcap::Summary::read(finished).unwrap().unwrap();
    let pose = summary
        .channels
        .values()
        .find(|c| c.topic == topic::POSE_COMMANDED)
        .unwrap()
        .id;
    let mut chunks: Vec<_> = summary.chunk_indexes.iter().collect();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    chunks
        .into_iter()
        .map(|c| {
            let ticks = summary
                .stream_chunk(finished, c)
                .unwrap()
                .filter(|m| m.as_ref().unwrap().channel.id == pose)
                .count() as u64;
            ((c.chunk_start_offset + c.chunk_length) as usize, ticks)
        })
        .collect()
}

fn ticks_in_prefix(chunks: &[(usize, u64)], len: usize) -> u64 {
    chunks
        .iter()
        .filter(|(end, _)| *end <= len)
        .map(|(_, n)| n)
        .sum()
}

fn read_prefix(dir: &Path, bytes: &[u8], len: usize) -> Recording {
    let path = dir.join(format!("cut-{len}.mcap"));
    std::fs::write(&path, &bytes[..len]).unwrap();
    let rec = reader::read(&path).unwrap_or_else(|e| panic!("cut at {len}: {e}"));
    std::fs::remove_file(&path).unwrap();
    rec
}

fn assert_prefix_of(rec: &Recording, sent: &[TickRecord]) {
    for (row, t) in rec.ticks.iter().zip(sent) {
        assert_tick_matches(row, t);
    }
}

#[test]
fn a_killed_recording_reads_up_to_its_last_flushed_chunk() {
    let dir = temp_dir("crash");
    let (tx, rx) = queue(8_192);
    let handle = Recorder::start(&dir, "crash", metadata(), rx).unwrap();
    // 3.5 s of ticks at 500 Hz, with faults at ticks 1000 and 1001 (each flushed at once).
    let sent = send_run(&tx, 1_750);
    let status = handle.status().unwrap();
    assert_eq!(status.ticks, 1_750);
    let crashed = std::fs::read(handle.path()).unwrap();
    assert_eq!(crashed.len() as u64, status.bytes_on_disk);
    assert!(status.chunks_flushed >= 4, "{status:?}");
    let info = handle.finish(vec![("result".into(), "ok".into())]).unwrap();
    let finished = std::fs::read(&info.path).unwrap();
    assert!(finished.len() > crashed.len());
    assert!(finished.starts_with(&crashed), "the file only ever grows");

    let chunks = chunk_ticks(&finished);
    assert_eq!(chunks.iter().map(|c| c.1).sum::<u64>(), 1_750);

    // The file as the kill left it.
    let rec = read_prefix(&dir, &crashed, crashed.len());
    assert!(rec.truncated);
    assert!(
        rec.warnings.iter().any(|w| w.contains("cut short")),
        "{:?}",
        rec.warnings
    );
    assert_eq!(
        rec.ticks.len() as u64,
        ticks_in_prefix(&chunks, crashed.len())
    );
    assert_prefix_of(&rec, &sent);
    // No record older than 1 s of tick time was lost.
    let last_ns = sent.last().unwrap().tick_time_ns;
    let old = sent
        .iter()
        .filter(|t| t.tick_time_ns + 1_000_000_000 <= last_ns)
        .count();
    assert!(rec.ticks.len() >= old, "{} < {old}", rec.ticks.len());
    assert!(rec.ticks.len() < sent.len(), "the open chunk is lost");
    // Faults reached the disk as soon as they were recorded.
    let rules: Vec<&str> = rec
        .events
        .iter()
        .filter_map(|e| match &e.msg.event {
            RecordedEvent::Fault { rule_id, .. } => Some(&**rule_id),
            _ => None,
        })
        .collect();
    assert_eq!(rules, ["SAF-003", "SAF-002"]);
    assert_eq!(
        rec.metadata[metadata::RIG_CONFIG]["toml"],
        rig_config_text()
    );
    assert!(!rec.metadata.contains_key(metadata::RUN_SUMMARY));

    // Every other moment of the crash: cut the finished file anywhere in its data section.
    let data_end = chunks.last().unwrap().0;
    let mut cuts: Vec<usize> = (0..=data_end).step_by(29_989).collect();
    cuts.extend([1, 7, 8, 9, 30]);
    for (end, _) in &chunks {
        cuts.extend([end - 1, *end, end + 1]);
    }
    for cut in cuts {
        let rec = read_prefix(&dir, &finished, cut);
        assert!(rec.truncated, "cut at {cut}");
        assert_eq!(
            rec.ticks.len() as u64,
            ticks_in_prefix(&chunks, cut),
            "cut at {cut}"
        );
        assert_prefix_of(&rec, &sent);
    }

    // Cut inside the summary section: all data, still flagged.
    let rec = read_prefix(&dir, &finished, finished.len() - 10);
    assert!(rec.truncated);
    assert_eq!(rec.ticks.len(), 1_750);
    assert!(rec.metadata.contains_key(metadata::RUN_SUMMARY));
    // The whole file: complete.
    let rec = reader::read(&info.path).unwrap();
    assert!(!rec.truncated);
    assert_eq!(rec.ticks.len(), 1_750);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_damaged_chunk_stops_reading_with_a_warning() {
    let dir = temp_dir("damaged");
    let (tx, rx) = queue(8_192);
    let handle = Recorder::start(&dir, "damaged", metadata(), rx).unwrap();
    let sent = send_run(&tx, 1_500);
    let info = handle.finish(Vec::new()).unwrap();
    let mut bytes = std::fs::read(&info.path).unwrap();
    let chunks = chunk_ticks(&bytes);
    // Flip a byte in the middle of the third chunk's compressed data.
    let (start, end) = (chunks[1].0, chunks[2].0);
    bytes[(start + end) / 2] ^= 0x55;
    let rec = read_prefix(&dir, &bytes, bytes.len());
    assert!(rec.truncated);
    assert!(
        rec.warnings.iter().any(|w| w.contains("damaged")),
        "{:?}",
        rec.warnings
    );
    assert_eq!(rec.ticks.len() as u64, chunks[0].1 + chunks[1].1);
    assert_prefix_of(&rec, &sent);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Child side of the SIGKILL test: records 3 s of ticks, reports, then waits to be killed.
fn child(dir: &str) {
    let (tx, rx) = queue(8_192);
    let handle = Recorder::start(dir, "killed", metadata(), rx).unwrap();
    send_run(&tx, 1_500);
    let status = handle.status().unwrap();
    println!("READY {} {}", handle.path().display(), status.ticks);
    // Block until the parent kills us (stdin stays open and empty).
    let mut line = String::new();
    let _ = std::io::stdin().read_line(&mut line);
    panic!("the parent should have killed this process");
}

#[test]
fn a_sigkilled_process_leaves_a_readable_file() {
    if let Ok(dir) = std::env::var("RIGD_RECORD_KILL_CHILD") {
        return child(&dir);
    }
    let dir = temp_dir("sigkill");
    // The harness names a test by its module path below the crate root (`record_crash::…`
    // in the `it` binary): `--exact` needs that whole name, or the child runs no test.
    let module = module_path!()
        .split_once("::")
        .map(|(_, m)| format!("{m}::"))
        .unwrap_or_default();
    let this_test = format!("{module}a_sigkilled_process_leaves_a_readable_file");
    let mut proc = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", &this_test, "--nocapture"])
        .env("RIGD_RECORD_KILL_CHILD", &dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = proc.stdout.take().unwrap();
    let ready = BufReader::new(stdout)
        .lines()
        .map(Result::unwrap)
        // Single-threaded, the harness writes `test NAME ... ` before the test's own output
        // on the same line.
        .find_map(|l| l.find("READY ").map(|at| l[at..].to_string()))
        .expect("child reports READY");
    proc.kill().unwrap();
    let status = proc.wait().unwrap();
    assert!(!status.success());
    let mut parts = ready.split_whitespace().skip(1);
    let path = parts.next().unwrap().to_string();
    let sent: usize = parts.next().unwrap().parse().unwrap();
    assert_eq!(sent, 1_500);

    let rec = reader::read(&path).unwrap();
    assert!(rec.truncated);
    let expected: Vec<TickRecord> = (0..1_500).map(|k| tick(k, PERIOD_NS)).collect();
    assert_prefix_of(&rec, &expected);
    // Ticks at least 1 s older than the last one were flushed before the kill.
    assert!(
        rec.ticks.len() >= 1_000,
        "{} ticks survived",
        rec.ticks.len()
    );
    assert_eq!(rec.metadata[metadata::RUN]["run_name"], "killed");
    let _ = std::fs::remove_dir_all(&dir);
}
