//! The report's rasterizer section: `vislab bench raster` on the machine the report runs
//! on, against the rasterizer's speed targets (issue 3). These are wall-clock figures, so
//! unlike the simulated times elsewhere in the report they vary with the machine and its
//! load.

use crate::error::Result;
use crate::experiment::OutDir;
use std::fmt::Write as _;
use vislab_raster::block::Kernels;

/// What a workload's figures must reach.
enum Target {
    /// One thread, at least this many Mtri/s.
    Mtri(f64),
    /// One thread, at most this many ns a query.
    Ns(f64),
    /// Two threads at least this many times one thread's Mtri/s.
    Scaling(f64),
}

const WORKLOADS: [(&str, &str, Target); 7] = [
    ("random10_b2f", "100,000 triangles with 10 px legs at 1080p, back to front", Target::Mtri(10.0)),
    ("random10_f2b", "10 px, front to back", Target::Mtri(10.0)),
    ("random50_b2f", "50 px, back to front", Target::Mtri(2.0)),
    ("random50_f2b", "50 px, front to back", Target::Mtri(4.0)),
    ("city_frame", "a frame of the default city, 1024×768", Target::Scaling(1.7)),
    ("query_hiz_reject", "96×54 box query rejected by hierarchical z", Target::Ns(100.0)),
    ("query_partial", "96×54 box over a half-covered buffer", Target::Ns(2000.0)),
];

/// Runs the benchmark on one and two threads (the queries only with `quick`) and returns
/// the section; the JSON goes to `raster_bench.json`.
pub fn raster_section(out: &OutDir, quick: bool) -> Result<String> {
    let only = if quick { "query" } else { "" };
    let v = crate::bench::raster(&[1, 2], only, Kernels::detect())?;
    out.write_json("raster_bench.json", &v)?;
    let figure = |name: &str, threads: u64| {
        v["workloads"]
            .as_array()?
            .iter()
            .find(|w| w["name"] == name && w["threads"] == threads)
            .and_then(|w| w["mtri_per_s"].as_f64().or(w["ns_per_query"].as_f64()))
    };
    let mut rows = String::new();
    for (name, about, target) in WORKLOADS {
        // The benchmark's own selection rule: a workload it ran must have both figures, so
        // a renamed workload fails the report instead of dropping its row.
        if !name.contains(only) {
            continue;
        }
        let missing = || crate::Error::new("raster_bench.json", format!("no figures for {name}"));
        let (one, two) = (figure(name, 1).ok_or_else(missing)?, figure(name, 2).ok_or_else(missing)?);
        let (unit, goal, met) = match target {
            Target::Mtri(t) => ("Mtri/s", format!("1 thread ≥ {t} Mtri/s"), one >= t),
            Target::Ns(t) => ("ns", format!("1 thread ≤ {t} ns"), one <= t),
            Target::Scaling(t) => ("Mtri/s", format!("2 threads ≥ {t}× (here {:.2}×)", two / one), two / one >= t),
        };
        let _ = writeln!(
            rows,
            "<tr class=\"target {met}\"><td>{name}</td><td>{about}</td><td>{one:.2} {unit}</td><td>{two:.2} {unit}</td><td>{goal}</td><td>{met}</td></tr>",
            met = if met { "met" } else { "missed" }
        );
    }
    let machine = v["machine"].as_str().unwrap_or("");
    Ok(format!(
        "<h2>The rasterizer on this machine</h2>\n<p>The exact tile rasterizer that plays the GPU in every experiment, timed with the wall clock on \
{machine} (each figure the median of eleven runs, the two thread counts taking turns; other load on the machine lowers them, and CPUs of one name differ: the README gives the figures of a Zen 3 and of a Zen 1, both sold as AMD EPYC, whose family and model numbers tell them apart). Raw figures: <a href=\"raster_bench.json\">raster_bench.json</a>. \
<code>vislab bench raster</code>{}</p>\n<table><tr><th>workload</th><th>what</th><th>1 thread</th><th>2 threads</th><th>target</th><th></th></tr>\n{rows}</table>\n",
        if quick { " (the quick report runs the queries only: <code>--only query</code>)" } else { "" }
    ))
}
