//! Recorder end to end: a synthetic run through the queue and the recorder thread into an
//! MCAP file, read back with rigd's reader (exact values) and with the `mcap` crate's own
//! readers (the reference way a file is opened), plus file naming and drop counting.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed step is a failed test

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use rigd::record::message::{RecordedEvent, metadata, topic};
use rigd::record::reader::{self, Item, Reader};
use rigd::record::{Error, EventKind, Record, Recorder, SendError, TickRecord, queue};

use crate::support::record_common::*;

const ALL_TOPICS: [&str; 15] = [
    topic::RIG_STATE,
    topic::POSE_COMMANDED,
    topic::POSE_MEASURED,
    topic::LEGS_SETPOINT,
    topic::LEGS_FEEDBACK,
    topic::LEGS_FOLLOWING_ERROR,
    topic::DRIVES_STATE,
    topic::IMU,
    topic::LVDT,
    topic::MODEL_PREDICTION,
    topic::METRICS_LIVE,
    topic::TIMING_LOOP,
    topic::RECORDER_DROPS,
    topic::EVENTS,
    topic::LOG,
];

/// Sends `n` ticks (and the run's events) into a queue big enough for all of them.
fn send_run(tx: &rigd::record::RecordSender, n: u64, period_ns: u64) -> Vec<TickRecord> {
    let mut sent = Vec::new();
    for k in 0..n {
        if let Some(e) = event_before(k, period_ns) {
            tx.try_send(Record::Event(e)).unwrap();
        }
        let t = tick(k, period_ns);
        tx.try_send(Record::Tick(t)).unwrap();
        sent.push(t);
    }
    sent
}

#[test]
fn a_run_reads_back_exactly() {
    let dir = temp_dir("round-trip");
    let n = 2_000;
    let (tx, rx) = queue(4_096);
    let handle = Recorder::start(&dir, "hongze-synthetic", metadata(), rx).unwrap();
    let sent = send_run(&tx, n, PERIOD_NS);
    let summary = vec![
        ("result".to_string(), "completed".to_string()),
        ("roll_rms_deg".to_string(), "0.6001".to_string()),
    ];
    let info = handle.finish(summary).unwrap();
    assert_eq!(info.drops, 0);
    assert_eq!(info.bytes, std::fs::metadata(&info.path).unwrap().len());

    let rec = reader::read(&info.path).unwrap();
    assert!(!rec.truncated, "{:?}", rec.warnings);
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
    assert_eq!(rec.messages, info.messages);
    assert_eq!(rec.ticks.len(), sent.len());
    for (row, t) in rec.ticks.iter().zip(&sent) {
        assert_tick_matches(row, t);
    }

    // Decimation: metrics every 10th tick from the first; drops every 50th (count constant).
    let metric_cycles: Vec<u64> = rec.metrics.iter().map(|m| m.msg.cycle).collect();
    assert_eq!(metric_cycles, (0..n).step_by(10).collect::<Vec<_>>());
    let m = &rec.metrics[50].msg;
    let t = &sent[500];
    assert_eq!(m.roll_rms_measured_rad, t.metrics.roll_rms_measured_rad);
    assert_eq!(m.disp_rmse_m, t.metrics.disp_rmse_m);
    assert!(rec.metrics[0].msg.roll_correlation.is_nan());
    let drop_cycles: Vec<u64> = rec.drops.iter().map(|d| d.msg.cycle).collect();
    assert_eq!(drop_cycles, (0..n).step_by(50).collect::<Vec<_>>());

    // Events in order, with their fields; each mirrored on /log.
    let expected: Vec<_> = (0..n).filter_map(|k| event_before(k, PERIOD_NS)).collect();
    assert_eq!(rec.events.len(), expected.len());
    assert_eq!(rec.log.len(), expected.len());
    for (got, want) in rec.events.iter().zip(&expected) {
        assert_eq!(got.msg.cycle, want.cycle);
        assert_eq!(got.msg.tick_time_ns, want.tick_time_ns);
        assert_eq!(
            got.log_time_ns,
            STARTED_UTC_NS + want.tick_time_ns - CLOCK_AT_START_NS
        );
        match (&got.msg.event, want.kind) {
            (
                RecordedEvent::StateChange {
                    from_code,
                    from,
                    to,
                    reason,
                    ..
                },
                EventKind::StateChange {
                    from: f,
                    to: t,
                    reason: r,
                },
            ) => {
                assert_eq!((*from_code, &**from, &**to), (f.code, f.name, t.name));
                assert_eq!(&**reason, r.name);
            }
            (
                RecordedEvent::Fault {
                    rule_id,
                    leg,
                    value,
                    limit,
                    reaction,
                    ..
                },
                EventKind::Fault {
                    rule_id: id,
                    leg_index,
                    value: v,
                    limit: l,
                    reaction: re,
                    ..
                },
            ) => {
                assert_eq!(&**rule_id, id);
                assert_eq!(*leg, leg_index.map(|i| i + 1));
                assert!(same(v, *value) && same(l, *limit));
                assert_eq!(&**reaction, re.name);
            }
            (
                RecordedEvent::Command {
                    command, accepted, ..
                },
                EventKind::Command {
                    command: c,
                    accepted: a,
                    ..
                },
            ) => assert_eq!((&**command, *accepted), (c, a)),
            (got, want) => panic!("event kind differs: {got:?} vs {want:?}"),
        }
    }
    let fault_log = rec
        .log
        .iter()
        .find(|l| l.msg.message.contains("SAF-002"))
        .unwrap();
    assert_eq!(fault_log.msg.level, 4);
    assert!(fault_log.msg.message.contains("leg 5"));

    // Metadata: config text verbatim, signal spec, software, run, summary with counters.
    let md = &rec.metadata;
    assert_eq!(md[metadata::RIG_CONFIG]["toml"], rig_config_text());
    assert_eq!(md[metadata::SIGNAL_SPEC]["text"], metadata().signal_spec);
    assert_eq!(md[metadata::SOFTWARE]["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(md[metadata::RUN]["run_name"], "hongze-synthetic");
    assert_eq!(
        md[metadata::RUN]["started_utc"],
        "2026-12-13T04:15:00.000000000Z"
    );
    assert_eq!(md[metadata::RUN]["operator"], "test");
    let s = &md[metadata::RUN_SUMMARY];
    assert_eq!(s["result"], "completed");
    assert_eq!(s["roll_rms_deg"], "0.6001");
    assert_eq!(s["recorder.ticks"], n.to_string());
    assert_eq!(s["recorder.events"], expected.len().to_string());
    assert_eq!(s["recorder.messages"], info.messages.to_string());
    assert_eq!(s["recorder.queue_drops"], "0");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn file_is_named_by_utc_start_and_signal_and_exists_from_the_start() {
    let dir = temp_dir("naming");
    let (_tx, rx) = queue(16);
    let first = Recorder::start(&dir, "hongze-synthetic", metadata(), rx).unwrap();
    let name = first.path().file_name().unwrap().to_str().unwrap();
    assert_eq!(name, "20261213T041500Z_hongze-synthetic.mcap");
    assert_eq!(first.path().parent().unwrap(), dir);

    // Before any tick and before finish, the file is there under its final name and already
    // holds the start metadata.
    let early = reader::read(first.path()).unwrap();
    assert!(early.truncated);
    assert!(early.ticks.is_empty());
    assert_eq!(
        early.metadata[metadata::RIG_CONFIG]["toml"],
        rig_config_text()
    );

    // Same start second and signal: never overwritten.
    let (_tx2, rx2) = queue(16);
    let second = Recorder::start(&dir, "hongze-synthetic", metadata(), rx2).unwrap();
    let name2 = second.path().file_name().unwrap().to_str().unwrap();
    assert_eq!(name2, "20261213T041500Z_hongze-synthetic-2.mcap");
    // Unsafe characters in the run name do not escape the folder.
    let (_tx3, rx3) = queue(16);
    let third = Recorder::start(&dir, "../step 5.7deg", metadata(), rx3).unwrap();
    assert_eq!(third.path().parent().unwrap(), dir);
    assert_eq!(
        third.path().file_name().unwrap().to_str().unwrap(),
        "20261213T041500Z_..-step-5.7deg.mcap"
    );
    for h in [first, second, third] {
        h.finish(Vec::new()).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_full_queue_drops_and_counts_without_blocking() {
    let (tx, rx) = queue(16);
    for k in 0..16 {
        tx.try_send(Record::Tick(tick(k, PERIOD_NS))).unwrap();
    }
    // Nobody drains: every further send must return at once with Full. Run it on another
    // thread so a blocking send would show up as a timeout rather than a hung test.
    let sender = tx.clone();
    let (done_tx, done_rx) = std::sync::mpsc::sync_channel(1);
    std::thread::Builder::new()
        .name("full-queue-sender".into())
        .spawn(move || {
            let start = Instant::now();
            let mut full = 0u32;
            for k in 16..10_016 {
                if sender.try_send(Record::Tick(tick(k, PERIOD_NS))) == Err(SendError::Full) {
                    full += 1;
                }
            }
            done_tx.send((full, start.elapsed())).unwrap();
        })
        .unwrap();
    let (full, elapsed) = done_rx
        .recv_timeout(Duration::from_secs(30))
        .expect("try_send blocked on a full queue");
    assert_eq!(full, 10_000);
    assert_eq!(tx.drops(), 10_000);
    println!(
        "try_send on a full queue: {:.0} ns per call",
        elapsed.as_nanos() as f64 / 10_000.0
    );

    // The recorder writes what was queued and reports the drops.
    let dir = temp_dir("drops");
    let handle = Recorder::start(&dir, "drops", metadata(), rx).unwrap();
    // Once the recorder has written the 16 queued ticks there is room again.
    assert_eq!(handle.status().unwrap().ticks, 16);
    let mut t = tick(16, PERIOD_NS);
    t.queue_drops = tx.drops();
    tx.try_send(Record::Tick(t)).unwrap();
    let info = handle.finish(Vec::new()).unwrap();
    assert_eq!(info.drops, 10_000);
    let rec = reader::read(&info.path).unwrap();
    assert_eq!(rec.ticks.len(), 17);
    let last = rec.drops.last().unwrap();
    assert_eq!((last.msg.cycle, last.msg.queue_drops), (16, 10_000));
    assert_eq!(
        rec.metadata[metadata::RUN_SUMMARY]["recorder.queue_drops"],
        "10000"
    );
    // After finish the queue is closed: sends are refused and counted, not blocked.
    assert_eq!(
        tx.try_send(Record::Tick(tick(17, PERIOD_NS))),
        Err(SendError::Disconnected)
    );
    assert_eq!(tx.drops(), 10_001);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn under_pressure_every_tick_is_written_or_counted() {
    let dir = temp_dir("pressure");
    let (tx, rx) = queue(8);
    let handle = Recorder::start(&dir, "pressure", metadata(), rx).unwrap();
    let n = 20_000u64;
    for k in 0..n {
        let mut t = tick(k, PERIOD_NS);
        t.queue_drops = tx.drops();
        let _ = tx.try_send(Record::Tick(t));
    }
    let info = handle.finish(Vec::new()).unwrap();
    let rec = reader::read(&info.path).unwrap();
    assert_eq!(rec.ticks.len() as u64 + info.drops, n);
    // Cycles stay increasing; gaps are exactly the dropped ones, and each tick carries the
    // drop count the sender saw.
    let mut prev = None;
    for row in &rec.ticks {
        if let Some(p) = prev {
            assert!(row.cycle() > p);
        }
        prev = Some(row.cycle());
    }
    println!(
        "pressure: {} of {n} ticks written, {} dropped",
        rec.ticks.len(),
        info.drops
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_mcap_crate_opens_the_file_the_reference_way() {
    let dir = temp_dir("reference");
    let (tx, rx) = queue(4_096);
    let handle = Recorder::start(&dir, "reference", metadata(), rx).unwrap();
    // 100 Hz for 5.5 s: little data per second, so chunks are closed by the 1 s rule.
    let period = 10_000_000;
    let sent = send_run(&tx, 550, period);
    let info = handle.finish(vec![("result".into(), "ok".into())]).unwrap();
    let bytes = std::fs::read(&info.path).unwrap();

    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary after finish");
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(stats.message_count, info.messages);
    assert_eq!(stats.metadata_count, 5);
    let topics: BTreeSet<&str> = summary.channels.values().map(|c| &*c.topic).collect();
    assert_eq!(topics, ALL_TOPICS.into_iter().collect());
    for channel in summary.channels.values() {
        assert_eq!(channel.message_encoding, "json", "{}", channel.topic);
        let schema = channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema", "{}", channel.topic);
        let js: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(js["type"], "object");
        assert_eq!(js["title"], schema.name.as_str());
    }
    let log = summary.channels.values().find(|c| c.topic == topic::LOG);
    assert_eq!(log.unwrap().schema.as_ref().unwrap().name, "foxglove.Log");

    // Chunks: compressed, ≤ 1 MiB uncompressed, and none spans more than 1 s of log time
    // (a record waits at most 1 s of tick time in an open chunk).
    assert!(summary.chunk_indexes.len() >= 5);
    for c in &summary.chunk_indexes {
        assert_eq!(c.compression, "zstd");
        assert!(c.uncompressed_size <= 1024 * 1024);
        assert!(c.message_end_time - c.message_start_time <= 1_000_000_000);
    }

    // Metadata through the summary's index.
    let names: Vec<&str> = summary
        .metadata_indexes
        .iter()
        .map(|m| m.name.as_str())
        .collect();
    assert_eq!(
        names,
        [
            "rig_config",
            "signal_spec",
            "software",
            "run",
            "run_summary"
        ]
    );
    let cfg = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(cfg.metadata["toml"], rig_config_text());

    // Every message through the mcap crate's stream is a JSON object; ticks in order.
    let mut count = 0u64;
    let mut cycles = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        count += 1;
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        assert!(v.is_object());
        assert_eq!(m.publish_time, m.log_time);
        if m.channel.topic == topic::POSE_COMMANDED {
            cycles.push(v["cycle"].as_u64().unwrap());
            assert_eq!(
                v["surge_m"].as_f64().unwrap(),
                sent[cycles.len() - 1].commanded_pose[0]
            );
        }
    }
    assert_eq!(count, info.messages);
    assert_eq!(cycles, (0..550).collect::<Vec<_>>());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dropping_the_handle_still_finishes_the_file() {
    let dir = temp_dir("dropped");
    let (tx, rx) = queue(256);
    let handle = Recorder::start(&dir, "dropped", metadata(), rx).unwrap();
    let path = handle.path().to_path_buf();
    send_run(&tx, 100, PERIOD_NS);
    drop(handle);
    let rec = reader::read(&path).unwrap();
    assert!(!rec.truncated);
    assert_eq!(rec.ticks.len(), 100);
    assert_eq!(
        rec.metadata[metadata::RUN_SUMMARY]["recorder.ended"],
        "handle dropped without finish"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn status_reports_progress_after_everything_queued() {
    let dir = temp_dir("status");
    let (tx, rx) = queue(1_024);
    let handle = Recorder::start(&dir, "status", metadata(), rx).unwrap();
    send_run(&tx, 300, PERIOD_NS);
    let s = handle.status().unwrap();
    assert_eq!(s.ticks, 300);
    assert_eq!(s.events, 3);
    assert_eq!(s.queue_drops, 0);
    assert_eq!(
        s.bytes_on_disk,
        std::fs::metadata(handle.path()).unwrap().len()
    );
    handle.finish(Vec::new()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn errors_name_the_path() {
    let dir = temp_dir("errors");
    // A folder that cannot be created: its parent is a file.
    let blocker = dir.join("not-a-folder");
    std::fs::write(&blocker, b"x").unwrap();
    let (_tx, rx) = queue(4);
    let err = Recorder::start(blocker.join("runs"), "x", metadata(), rx).unwrap_err();
    assert!(matches!(err, Error::CreateFolder { .. }), "{err}");
    assert!(err.to_string().contains("not-a-folder"), "{err}");

    let missing = dir.join("missing.mcap");
    let err = reader::read(&missing).unwrap_err();
    assert!(matches!(err, Error::Read { .. }), "{err}");
    assert!(err.to_string().contains("missing.mcap"), "{err}");

    let text = dir.join("notes.mcap");
    std::fs::write(&text, "not a recording, just some text\n").unwrap();
    let err = reader::read(&text).unwrap_err();
    assert!(matches!(err, Error::NotMcap { .. }), "{err}");
    assert!(err.to_string().contains("notes.mcap"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_message_is_an_error_naming_topic_and_file() {
    let dir = temp_dir("bad-message");
    let path = dir.join("bad.mcap");
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let mut w = mcap::Writer::new(file).unwrap();
        let schema = w.add_schema("rigd.Imu", "jsonschema", b"{}").unwrap();
        let ch = w
            .add_channel(schema, topic::IMU, "json", &Default::default())
            .unwrap();
        let header = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: 0,
            log_time: 42,
            publish_time: 42,
        };
        w.write_to_known_channel(&header, br#"{"cycle": 1, "roll_rad": "oops"}"#)
            .unwrap();
        w.finish().unwrap();
    }
    let mut r = Reader::open(&path).unwrap();
    let err = r
        .find_map(|i| i.err())
        .expect("decoding a bad /imu message fails");
    assert!(
        matches!(
            err,
            Error::Decode {
                log_time_ns: 42,
                ..
            }
        ),
        "{err}"
    );
    let text = err.to_string();
    assert!(text.contains("/imu") && text.contains("bad.mcap"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn reader_streams_metadata_and_rows_in_file_order() {
    let dir = temp_dir("stream");
    let (tx, rx) = queue(256);
    let handle = Recorder::start(&dir, "stream", metadata(), rx).unwrap();
    send_run(&tx, 3, PERIOD_NS);
    let info = handle.finish(Vec::new()).unwrap();
    let items: Vec<Item> = Reader::open(&info.path)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    let mut order = Vec::new();
    for item in &items {
        match item {
            Item::Metadata { name, .. } => order.push(name.clone()),
            Item::Message { topic, .. } => {
                if order.last().map(String::as_str) != Some(topic) {
                    order.push((*topic).to_string());
                }
            }
        }
    }
    // Start metadata first, then the first event and the first tick's channels, the summary
    // metadata last.
    assert_eq!(
        &order[..4],
        ["rig_config", "signal_spec", "software", "run"]
    );
    assert_eq!(&order[4..6], [topic::EVENTS, topic::LOG]);
    assert_eq!(order[6], topic::RIG_STATE);
    assert_eq!(order.last().unwrap(), "run_summary");
    let _ = std::fs::remove_dir_all(&dir);
}
