//! The Gantt chart of a frame's timeline: CPU and GPU lanes, work by kind, CPU stalls
//! in red and GPU starvation in grey — the teaching view of where time goes.

use crate::error::{Error, Result};
use crate::experiment::OutDir;
use plotters::coord::Shift;
use plotters::prelude::*;
use vislab_raster::device::{Lane, Timeline};

fn colour(kind: &str) -> RGBColor {
    match kind {
        "draw" => RGBColor(70, 130, 180),
        "query" => RGBColor(255, 165, 0),
        "state" => RGBColor(148, 103, 189),
        "poll" | "wait" => RGBColor(44, 160, 44),
        "stall" => RGBColor(214, 39, 40),
        "idle" => RGBColor(190, 190, 190),
        _ => RGBColor(140, 86, 75),
    }
}

/// Writes `name.png` and `name.svg`.
pub fn save(out: &OutDir, name: &str, title: &str, timeline: &Timeline) -> Result<()> {
    crate::charts::ensure_font();
    let size = (1200u32, 360u32);
    let end = timeline.events.iter().map(|e| e.start_us + e.dur_us).fold(1e-3, f64::max);
    let fail = |e: String| Error::new(format!("{name} chart"), e);
    let svg = out.path(&format!("{name}.svg"))?;
    draw(SVGBackend::new(&svg, size).into_drawing_area(), title, timeline, end).map_err(fail)?;
    let mut pixels = vec![0u8; (size.0 * size.1 * 3) as usize];
    draw(BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area(), title, timeline, end).map_err(fail)?;
    let png = out.path(&format!("{name}.png"))?;
    image::save_buffer(&png, &pixels, size.0, size.1, image::ExtendedColorType::Rgb8).map_err(|e| fail(e.to_string()))
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    timeline: &Timeline,
    end: f64,
) -> std::result::Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut c = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..end, 0.0..2.0)
        .map_err(|e| e.to_string())?;
    c.configure_mesh()
        .x_desc("simulated time (µs)")
        .y_labels(2)
        .y_label_formatter(&|y| if *y < 1.0 { "GPU".into() } else { "CPU".into() })
        .disable_y_mesh()
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    c.draw_series(timeline.events.iter().map(|e| {
        let y = if e.lane == Lane::Cpu { 1.1 } else { 0.1 };
        Rectangle::new([(e.start_us, y), (e.start_us + e.dur_us, y + 0.8)], colour(e.kind).filled())
    }))
    .map_err(|e| e.to_string())?;
    for (i, kind) in ["draw", "query", "state", "poll", "nodes", "stall", "idle"].iter().enumerate() {
        let x = end * (0.02 + 0.1 * i as f64);
        c.draw_series([Rectangle::new([(x, 1.93), (x + end * 0.015, 1.99)], colour(kind).filled())])
            .map_err(|e| e.to_string())?;
        c.draw_series([Text::new(kind.to_string(), (x + end * 0.02, 1.99), ("sans-serif", 13))])
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}
