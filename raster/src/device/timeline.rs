//! The timeline of a frame: CPU and GPU events with their virtual times, exported as
//! Chrome trace event JSON (it opens in Perfetto and chrome://tracing).

use std::fmt::Write as _;

/// Which clock an event runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lane {
    Cpu,
    Gpu,
}

/// One event: what, where, and when (microseconds from the frame's start).
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub lane: Lane,
    /// draw, query, state, poll, wait, stall, nodes, sort, idle.
    pub kind: &'static str,
    /// Object id of a draw, query index of a query or wait, else empty.
    pub detail: String,
    pub start_us: f64,
    pub dur_us: f64,
}

/// A frame's events, in the order they were produced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Timeline {
    pub events: Vec<Event>,
}

impl Timeline {
    /// Chrome trace event format: one complete ("X") event per entry, CPU on thread 1,
    /// GPU on thread 2, times in microseconds.
    pub fn to_chrome_trace(&self) -> String {
        let mut s = String::from("{\"displayTimeUnit\":\"ms\",\"traceEvents\":[\n");
        s += "{\"name\":\"thread_name\",\"ph\":\"M\",\"pid\":1,\"tid\":1,\"args\":{\"name\":\"CPU\"}},\n";
        s += "{\"name\":\"thread_name\",\"ph\":\"M\",\"pid\":1,\"tid\":2,\"args\":{\"name\":\"GPU\"}}";
        for e in &self.events {
            let tid = if e.lane == Lane::Cpu { 1 } else { 2 };
            let name = if e.detail.is_empty() { e.kind.to_string() } else { format!("{} {}", e.kind, e.detail) };
            let _ = write!(
                s,
                ",\n{{\"name\":\"{}\",\"cat\":\"{}\",\"ph\":\"X\",\"pid\":1,\"tid\":{tid},\"ts\":{:.3},\"dur\":{:.3}}}",
                escape(&name),
                e.kind,
                e.start_us,
                e.dur_us
            );
        }
        s += "\n]}\n";
        s
    }
}

fn escape(s: &str) -> String {
    s.chars()
        .flat_map(|c| match c {
            '"' => vec!['\\', '"'],
            '\\' => vec!['\\', '\\'],
            c if (c as u32) < 0x20 => format!("\\u{:04x}", c as u32).chars().collect(),
            c => vec![c],
        })
        .collect()
}
