//! `vislab trace`: the Chrome trace is valid, the Gantt chart is written, script errors
//! name their line.

mod common;

use common::TempDir;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `script` (written into `dir`) on the tiny city, output into `dir/out`.
fn trace(script: &str, dir: &Path) -> (std::process::Output, PathBuf) {
    let (file, out) = (dir.join("test.script"), dir.join("out"));
    std::fs::write(&file, script).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_vislab"))
        .args([
            "trace", "--scene", "city", "--scale", "tiny", "--path", "street", "--frame", "3", "--width", "320",
            "--height", "240",
        ])
        .arg("--script")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    (o, out)
}

#[test]
fn trace_json_is_chrome_trace_format_and_the_gantt_chart_is_written() {
    let dir = TempDir::new("trace-ok");
    let (o, out) =
        trace("draw 0\ndraw 1\nquery q 20 21 22\nnodes 100\npoll q\nwait q\nquery r 5\nwait r\ndraw all\n", &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("trace.json")).unwrap()).unwrap();
    let events = v["traceEvents"].as_array().expect("traceEvents array");
    let mut last_end = [0.0f64; 3];
    let mut kinds = std::collections::HashSet::new();
    for e in events {
        let ph = e["ph"].as_str().unwrap();
        assert!(ph == "X" || ph == "M", "{e}");
        assert!(e["name"].is_string() && e["pid"].is_u64());
        let tid = e["tid"].as_u64().unwrap() as usize;
        assert!(tid == 1 || tid == 2);
        if ph == "X" {
            let (ts, dur) = (e["ts"].as_f64().unwrap(), e["dur"].as_f64().unwrap());
            assert!(ts >= 0.0 && dur > 0.0, "{e}");
            assert!(ts + 2e-3 >= last_end[tid], "events on one lane overlap: {e}"); // times are printed to 1 ns
            last_end[tid] = ts + dur;
            kinds.insert(e["cat"].as_str().unwrap().to_string());
        }
    }
    for k in ["draw", "query", "state", "poll", "wait", "stall", "idle", "nodes"] {
        assert!(kinds.contains(k), "no {k} event in {kinds:?}");
    }
    let png = std::fs::read(out.join("timeline.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["stats"]["multi_queries"], 1);
    assert_eq!(summary["stats"]["single_queries"], 1);
    assert!(summary["stats"]["cpu_stall_ms"].as_f64().unwrap() > 0.0);
}

#[test]
fn script_errors_name_the_line_and_exit_with_2() {
    for (script, expect) in [
        ("draw 0\ndraw 999999\n", ":2: '999999' is not an object id"),
        ("wait q\n", ":1: query 'q' was not issued before"),
        ("draw 0\n\nfly away\n", ":3: cannot read 'fly away'"),
        ("# nothing\n", "the script has no commands"),
    ] {
        let dir = TempDir::new("trace-bad");
        let (o, _) = trace(script, &dir);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{script}: {err}");
        assert!(err.contains(expect), "{script}: {err}");
        assert_eq!(err.lines().count(), 1);
    }
}
