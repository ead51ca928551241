//! The report's wgpu section (issue 9): the cross-check of the wgpu backend against the
//! CPU rasterizer on every scene, the calibrated lavapipe profile, and the simulator's
//! fidelity on a walkthrough run on both. Without an adapter the section says so.

use crate::cull::{Algorithm, Setup};
use crate::error::Result;
use crate::experiment::OutDir;
use crate::scenes::{self, Scale};
use std::fmt::Write as _;

/// Runs the wgpu checks; returns the section.
pub fn wgpu_section(out: &OutDir, quick: bool) -> Result<String> {
    let mut html = String::from("<h2>wgpu backend against the simulator</h2>\n");
    let scale = if quick { Scale::Tiny } else { Scale::Default };
    let probe = scenes::load("cathedral", Scale::Tiny, 1)?;
    if let Err(e) = vislab_raster::device::gpu::GpuDevice::new(&probe.scene, 1, 1, None) {
        let _ = writeln!(html, "<p>Skipped: {e}.</p>");
        return Ok(html);
    }
    html += "<p>The same frame drawn on the wgpu backend and on the CPU rasterizer (320×240, a quarter into the first walkthrough), then every hierarchy node queried \
against half of the objects drawn.</p>\n<table><tr><th>scene</th><th>adapter</th><th>depth pixels differing</th><th>id pixels differing</th><th>queries classified alike</th></tr>\n";
    for name in ["city", "powerplant", "office", "cathedral"] {
        let s = scenes::load(name, scale, 1)?;
        let c = crate::fidelity::cross_check(&s, 320, 240, None)?;
        let _ = writeln!(
            html,
            "<tr><td>{name}</td><td>{}</td><td>{:.3}%</td><td>{:.3}%</td><td>{:.2}% of {}</td></tr>",
            c.adapter,
            100.0 * c.depth_differ,
            100.0 * c.ids_differ,
            100.0 * c.queries_agree,
            c.queries
        );
    }
    html += "</table>\n";
    let s = scenes::load("office", scale, 1)?;
    let path = s.path("walk")?;
    let frames = if quick { 16 } else { 60 };
    let setup = Setup {
        scene: &s,
        frames,
        path,
        profile: crate::profiles::load("lavapipe")?,
        width: 320,
        height: 240,
        shader_mode: vislab_raster::device::ShaderMode::Materials,
        hierarchy: vislab_culling::HierarchyParams::default(),
    };
    let names: Vec<String> = ["vfc", "chc", "chcpp"].map(String::from).to_vec();
    let specs = names.iter().map(|n| Algorithm::parse(n, &[], 0, 8)).collect::<Result<Vec<_>>>()?;
    let dir = OutDir::create(&out.root().join("wgpu_office"), true)?;
    let v = crate::fidelity::cull_wgpu(&dir, &setup, &names, &specs, None)?;
    let f = &v["fidelity"];
    let command = format!(
        "vislab cull --scene office --scale {} --path walk --frames {frames} --width 320 --height 240 --algorithms vfc,chc,chcpp --backend wgpu --profile lavapipe --out DIR",
        scale.name()
    );
    let _ = writeln!(
        html,
        "<p>Fidelity on {}: the walkthrough measured on wgpu against the simulator with the <code>lavapipe</code> profile (<code>profiles/lavapipe.toml</code>, measured by \
<code>vislab calibrate --backend wgpu --out profiles/lavapipe.toml</code>). <code>{command}</code> — raw data: <a href=\"wgpu_office/fidelity.json\">fidelity.json</a>, \
<a href=\"wgpu_office/frames.csv\">frames.csv</a>. Wall-clock times on a shared 2-core machine are noisy.</p>\n\
<table><tr><th>algorithm</th><th>measured ms</th><th>simulated ms</th><th>frame time r</th><th>simulated / measured</th><th>queries r</th><th>state changes r</th></tr>",
        f["adapter"].as_str().unwrap_or("")
    );
    for (i, n) in names.iter().enumerate() {
        let a = &f["algorithms"][n];
        let num = |x: &serde_json::Value| x.as_f64().map_or("–".into(), |x| format!("{x:.3}"));
        let _ = writeln!(
            html,
            "<tr><td>{n}</td><td>{:.2}</td><td>{:.2}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            v["measured"][i].as_f64().unwrap_or(f64::NAN),
            v["simulated"][i].as_f64().unwrap_or(f64::NAN),
            num(&a["frame_ms"]["pearson_r"]),
            num(&a["frame_ms"]["mean_ratio"]),
            num(&a["queries"]["pearson_r"]),
            num(&a["state_changes"]["pearson_r"])
        );
    }
    html += "</table>\n";
    let _ = writeln!(
        html,
        "<figure><img src=\"wgpu_office/fidelity.svg\" alt=\"fidelity\" width=\"520\"><figcaption>Per-frame times measured on wgpu and simulated with the calibrated profile.<br>\
Look at whether the simulated curves follow the measured ones up and down (r) and how far apart they lie (ratio). <code>{command}</code></figcaption></figure>"
    );
    Ok(html)
}
