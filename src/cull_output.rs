//! Outputs of the culling experiment: `summary.json` with the documented keys,
//! `frames.csv` with every per-frame figure, and the charts.

use crate::charts::{self, Chart, Series};
use crate::cull::FrameRow;
use crate::error::Result;
use crate::experiment::OutDir;
use serde_json::{json, Map, Value};

/// Mean of a per-frame figure.
fn mean(rows: &[FrameRow], f: impl Fn(&FrameRow) -> f64) -> f64 {
    rows.iter().map(f).sum::<f64>() / rows.len().max(1) as f64
}

/// The `q` quantile (nearest rank) of a per-frame figure.
pub fn quantile(rows: &[FrameRow], q: f64, f: impl Fn(&FrameRow) -> f64) -> f64 {
    let mut v: Vec<f64> = rows.iter().map(f).collect();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return 0.0;
    }
    v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
}

/// The per-algorithm figures of `summary.json`.
pub fn algorithm_summary(rows: &[FrameRow]) -> Value {
    json!({
        "mean_frame_ms": mean(rows, |r| r.stats.frame_ms),
        "p95_frame_ms": quantile(rows, 0.95, |r| r.stats.frame_ms),
        "max_frame_ms": rows.iter().map(|r| r.stats.frame_ms).fold(0.0, f64::max),
        "queries_per_frame": mean(rows, |r| r.stats.queries() as f64),
        "wasted_queries_per_frame": mean(rows, |r| r.wasted_queries as f64),
        "state_changes_per_frame": mean(rows, |r| r.stats.state_changes as f64),
        "triangles_per_frame": mean(rows, |r| r.stats.triangles as f64),
        "stall_ms_per_frame": mean(rows, |r| r.stats.cpu_stall_ms),
        "gpu_idle_ms_per_frame": mean(rows, |r| r.stats.gpu_idle_ms),
        "false_negative_leaves": rows.iter().map(|r| r.false_negative_leaves).sum::<u64>(),
        "wrong_pixels": rows.iter().map(|r| r.wrong_pixels).sum::<u64>(),
    })
}

/// The summary object: `{"scene","path","profile","frames","width","height","algorithms":{...}}`.
#[allow(clippy::too_many_arguments)]
pub fn summary(
    scene: &str,
    path: &str,
    profile: &str,
    frames: usize,
    width: u32,
    height: u32,
    names: &[String],
    rows: &[Vec<FrameRow>],
) -> Value {
    let mut algorithms = Map::new();
    for (n, r) in names.iter().zip(rows) {
        algorithms.insert(n.clone(), algorithm_summary(r));
    }
    json!({"scene": scene, "path": path, "profile": profile, "frames": frames, "width": width, "height": height, "algorithms": algorithms})
}

/// Writes `frames.csv`: one row per algorithm and frame.
pub fn write_frames_csv(out: &OutDir, names: &[String], rows: &[Vec<FrameRow>]) -> Result<()> {
    let header = [
        "algorithm",
        "frame",
        "frame_ms",
        "cpu_busy_ms",
        "cpu_stall_ms",
        "gpu_busy_ms",
        "gpu_idle_ms",
        "draw_calls",
        "triangles",
        "fragments",
        "shaded_fragments",
        "single_queries",
        "multi_queries",
        "query_boxes",
        "query_fragments",
        "wasted_queries",
        "state_changes",
        "polls",
        "nodes",
        "rendered_leaves",
        "visible_leaves",
        "false_negative_leaves",
        "false_positive_leaves",
        "wrong_pixels",
    ];
    let mut lines = vec![];
    for (name, frames) in names.iter().zip(rows) {
        for (f, r) in frames.iter().enumerate() {
            let s = &r.stats;
            lines.push(vec![
                name.clone(),
                f.to_string(),
                format!("{:.6}", s.frame_ms),
                format!("{:.6}", s.cpu_busy_ms),
                format!("{:.6}", s.cpu_stall_ms),
                format!("{:.6}", s.gpu_busy_ms),
                format!("{:.6}", s.gpu_idle_ms),
                s.draw_calls.to_string(),
                s.triangles.to_string(),
                s.fragments.to_string(),
                s.shaded_fragments.to_string(),
                s.single_queries.to_string(),
                s.multi_queries.to_string(),
                s.query_boxes.to_string(),
                s.query_fragments.to_string(),
                r.wasted_queries.to_string(),
                s.state_changes.to_string(),
                s.polls.to_string(),
                s.nodes.to_string(),
                r.rendered_leaves.to_string(),
                r.visible_leaves.to_string(),
                r.false_negative_leaves.to_string(),
                r.false_positive_leaves.to_string(),
                r.wrong_pixels.to_string(),
            ]);
        }
    }
    out.write_csv("frames.csv", &header, &lines)?;
    Ok(())
}

/// A per-frame line per algorithm.
pub fn per_frame_chart(
    out: &OutDir,
    name: &str,
    title: &str,
    y: &str,
    names: &[String],
    rows: &[Vec<FrameRow>],
    f: impl Fn(&FrameRow) -> f64,
) -> Result<()> {
    let series = names
        .iter()
        .zip(rows)
        .map(|(n, r)| Series {
            label: n.clone(),
            points: r.iter().enumerate().map(|(i, x)| (i as f64, f(x))).collect(),
        })
        .collect();
    charts::save(out, name, &Chart::Line { title: title.into(), x_label: "frame".into(), y_label: y.into(), series })
}

/// The main charts: frame times (thesis fig. 4.1, 4.8), queries and state changes
/// (fig. 4.11).
pub fn write_main_charts(out: &OutDir, label: &str, names: &[String], rows: &[Vec<FrameRow>]) -> Result<()> {
    per_frame_chart(
        out,
        "frame_times",
        &format!("Frame times, {label}"),
        "simulated frame time (ms)",
        names,
        rows,
        |r| r.stats.frame_ms,
    )?;
    per_frame_chart(out, "queries", &format!("Queries per frame, {label}"), "occlusion queries", names, rows, |r| {
        r.stats.queries() as f64
    })?;
    per_frame_chart(
        out,
        "state_changes",
        &format!("State changes per frame, {label}"),
        "render state changes",
        names,
        rows,
        |r| r.stats.state_changes as f64,
    )
}
