//! The report's view cell section: `vislab viewcells` on the city and the office, with the
//! table of methods, the claims of thesis 3.4.5, the render cost curves (fig. 3.8) and
//! the cut through AV-M's cells (fig. 3.3, 3.6).

use crate::error::Result;
use crate::experiment::{progress, OutDir};
use crate::scenes::{self, Scale};
use crate::viewcells::{cut_image, objects, run, run_studies, write_outputs, ViewCellSetup};
use std::fmt::Write as _;

/// Sizes of the view cell runs in a report.
pub struct ViewCellPlan {
    pub scale: Scale,
    pub samples: u32,
    pub eval_samples: u32,
    pub cells: usize,
    pub elementary: usize,
}

impl ViewCellPlan {
    pub fn new(quick: bool) -> ViewCellPlan {
        if quick {
            ViewCellPlan { scale: Scale::Tiny, samples: 30_000, eval_samples: 60_000, cells: 60, elementary: 240 }
        } else {
            ViewCellPlan {
                scale: Scale::Default,
                samples: 300_000,
                eval_samples: 300_000,
                cells: 400,
                elementary: 2000,
            }
        }
    }
}

/// Runs the experiment on city (with the studies) and office; returns the section.
pub fn viewcell_section(out: &OutDir, plan: &ViewCellPlan) -> Result<String> {
    let profile = crate::profiles::load("gf8800")?;
    let model = crate::viewcells::cost_model(&profile);
    let mut html = String::from(
        "<h2>View cells from sampled visibility (thesis 3.2–3.4)</h2>\n<p>Visibility segments from a mixture of point-direction, two-point and object-surface samples \
(empty view space detected by back-face hits), then every method builds the same number of cells; each is judged by the expected render cost c_r (eq. 3.1) with its \
own PVSs computed from separate evaluation samples. r̄(O, V) = max(a, b·t, c·p) takes a, b, c from the <code>gf8800</code> profile (draw, triangle, fragment costs). \
Cells are boxes (axis-aligned splits only; the auto-partition BSP uses the axis-aligned polygons), except in the geometry-aligned planes study at the end.</p>\n",
    );
    for (scene, studies) in [("city", true), ("office", false)] {
        let s = scenes::load(scene, plan.scale, 1)?;
        let setup = ViewCellSetup::new(&s, plan.samples, plan.eval_samples, plan.cells, plan.elementary, model);
        let sub = format!("viewcells_{scene}");
        let dir = OutDir::create(&out.root().join(&sub), true)?;
        let bar = progress(0, &format!("viewcells {scene}"));
        let r = run(&setup, &|step| bar.set_message(step.to_string()))?;
        write_outputs(&dir, &setup, &r)?;
        if studies {
            run_studies(&dir, &setup, &r, &|step| bar.set_message(step.to_string()))?;
        }
        bar.finish_and_clear();
        let obj = objects(&s);
        let (w, h, px) =
            cut_image(&r.elementary, &r.history, &obj, &model, plan.cells, setup.view_space.min.y + 1.7, 800);
        vislab_raster::images::write_png(&dir.path("cut_avm.png")?, w, h, &px)
            .map_err(|e| crate::Error::new("cut_avm.png", e))?;
        let command = format!(
            "vislab viewcells --scene {scene} --scale {} --samples {} --eval-samples {} --cells {} --elementary {}{} --out DIR",
            plan.scale.name(),
            plan.samples,
            plan.eval_samples,
            plan.cells,
            plan.elementary,
            if studies { " --studies" } else { "" }
        );
        let _ = writeln!(
            html,
            "<h3>{scene}</h3>\n<p><code>{command}</code> — raw data: <a href=\"{sub}/summary.json\">summary.json</a>, <a href=\"{sub}/render_cost.csv\">render_cost.csv</a>, \
<a href=\"{sub}/timings.json\">timings.json</a>. Sampling {:.1} s, AV-S to {} elementary cells {:.1} s, merging {:.1} s (table 3.1).</p>\n\
<table><tr><th>method</th><th>cells</th><th>render cost (µs)</th><th>vs AV-M</th><th>build s</th><th>PVS memory (bytes)</th></tr>",
            r.sampling_s,
            r.elementary.cell_count(),
            r.subdivision_s,
            r.merging_s
        );
        let avm = r.results.iter().find(|m| m.name == "avm").map_or(f64::NAN, |m| m.render_cost);
        for m in &r.results {
            let _ = writeln!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.3}</td><td>{:.2}</td><td>{}</td></tr>",
                m.name,
                m.cells,
                m.render_cost,
                m.render_cost / avm,
                m.build_s,
                m.memory_bytes
            );
        }
        html += "</table>\n";
        let cost = |n: &str| r.results.iter().find(|m| m.name == n).map_or(f64::NAN, |m| m.render_cost);
        let best_kd = cost("kd-casm").min(cost("kd-lasm"));
        let mut claims = vec![
            (
                "AV-M is 20–30% better than the best baseline (3.4.5.3)",
                format!("AV-M / best kD = {:.3}", avm / best_kd),
                avm <= 0.8 * best_kd,
            ),
            (
                "merging improves on the subdivision alone (AV-M < AV-S)",
                format!("{:.1} vs {:.1}", avm, cost("avs")),
                avm < cost("avs"),
            ),
            (
                "auto-partition BSP performs worst",
                format!(
                    "BSP {:.1}; worst other {:.1}",
                    cost("bsp"),
                    ["avs", "avm", "kd-casm", "kd-lasm", "kd-vt"].map(cost).iter().copied().fold(0.0, f64::max)
                ),
                ["avs", "avm", "kd-casm", "kd-lasm", "kd-vt"].iter().all(|&n| cost("bsp") >= cost(n)),
            ),
        ];
        // The thesis makes this claim of its city only (3.4.5.3).
        if scene == "city" {
            claims.push((
                "KD-CASM beats KD-LASM in the city (horizontal splits matter)",
                format!("{:.1} vs {:.1}", cost("kd-casm"), cost("kd-lasm")),
                cost("kd-casm") < cost("kd-lasm"),
            ));
        }
        html += &crate::report::claims_table(&claims);
        let mut figures = vec![
            ("render_cost.svg", "Expected render cost against the number of view cells for every method (fig. 3.8)."),
            ("render_cost_ratio.svg", "The same relative to AV-M: above 1 is worse than AV-M (fig. 3.8 right)."),
        ];
        if studies {
            figures.extend([
                ("stability.svg", "AV-M built from 50k, 200k and all construction samples, judged with the same evaluation samples (fig. 3.7)."),
                ("cost_histogram.svg", "How the view space volume spreads over cell render costs, AV-M against breadth-first KD-VT (fig. 3.10)."),
                ("kdvt_merging.svg", "Merging applied to a breadth-first KD-VT subdivision, next to AV-M (fig. 3.11 left)."),
                ("pvs_error.svg", "Sampled PVSs are aggressive: wrong pixels of PVS rendering along the first walkthrough (60 frames, 320×240) against construction samples."),
            ]);
        }
        for (file, caption) in figures {
            let _ = writeln!(html, "<figure><img src=\"{sub}/{file}\" alt=\"{file}\" width=\"520\"><figcaption>{caption}<br><code>{command}</code></figcaption></figure>");
        }
        let eye = s.paths[0].camera(0).position;
        let (pw, ph, ppx, seen) = crate::explain_viewcells::picture(&s, &setup, &r, plan.cells, eye);
        vislab_raster::images::write_png(&dir.path("pvs_of_cell.png")?, pw, ph, &ppx)
            .map_err(|e| crate::Error::new("pvs_of_cell.png", e))?;
        let _ = writeln!(
            html,
            "<figure><img src=\"{sub}/pvs_of_cell.png\" alt=\"PVS of a cell\" width=\"520\"><figcaption>The cut at the eye height of {}'s first frame: the camera (red cross) is in the white cell, \
whose PVS of {seen} objects is outlined in green.<br>Look at how far the PVS reaches along open lines of sight. <code>{command}</code>; as a single image (200 cells): \
<code>vislab explain viewcells --scene {scene} --scale {} --path {} --frame 0 --out DIR</code></figcaption></figure>",
            s.paths[0].name,
            plan.scale.name(),
            s.paths[0].name
        );
        let _ = writeln!(
            html,
            "<figure><img src=\"{sub}/cut_avm.png\" alt=\"cut through the view cells\" width=\"520\"><figcaption>A horizontal cut 1.7 m above the view space floor through AV-M's {} cells, \
coloured by render cost from blue (cheap) to yellow (expensive), boundaries black (fig. 3.3, 3.6).<br>Look at how cell shapes follow the streets and walls where visibility changes.</figcaption></figure>",
            plan.cells
        );
    }
    html += &crate::report_geometry::geometry_section(out, plan, model)?;
    Ok(html)
}
