//! The culling experiment's runs: the main comparison, the reproduction table against
//! thesis 4.4, and the studies of thesis fig. 4.4, 4.9, 4.10, 4.12, 4.13 and the
//! speed-versus-accuracy sweep of the visible-pixel threshold.

use crate::charts::{self, Chart, Group, Series};
use crate::cull::{run, Algorithm, FrameRow, Setup};
use crate::cull_output::{algorithm_summary, per_frame_chart, summary, write_frames_csv, write_main_charts};
use crate::error::Result;
use crate::experiment::{progress, OutDir};
use serde_json::{json, Value};
use vislab_culling::chcpp::{ChcPlusPlusParams, Components};
use vislab_culling::pkeep::{PKeep, MAX_PERSISTENCE};
use vislab_raster::device::ShaderMode;

fn mean(rows: &[FrameRow]) -> f64 {
    rows.iter().map(|r| r.stats.frame_ms).sum::<f64>() / rows.len().max(1) as f64
}

/// Runs the main comparison (and, with `studies`, the studies) and writes everything.
pub fn run_all(
    out: &OutDir,
    setup: &Setup<'_>,
    names: &[String],
    specs: &[Algorithm],
    studies: bool,
    study_frames: u32,
) -> Result<()> {
    let bar = progress(0, "culling");
    let frames_run = setup.frames.min(setup.path.frames);
    let keep = frames_run / 2;
    let (rows, extras) = run(setup, specs, Some(keep), &bar)?;
    bar.finish_and_clear();
    let frames = rows.first().map_or(0, |r| r.len());
    let label = format!("{} {} ({})", setup.scene.scene.name, setup.path.name, setup.profile.name);
    out.write_json(
        "summary.json",
        &summary(
            &setup.scene.scene.name,
            &setup.path.name,
            &setup.profile.name,
            frames,
            setup.width,
            setup.height,
            names,
            &rows,
        ),
    )?;
    write_frames_csv(out, names, &rows)?;
    write_main_charts(out, &label, names, &rows)?;
    let table = reproduction(names, &rows);
    out.write_json("reproduction.json", &table)?;
    crate::say!(
        "{:<8} {:>10} {:>10} {:>10} {:>9} {:>9} {:>9} {:>12} {:>6}",
        "algo",
        "mean_ms",
        "p95_ms",
        "max_ms",
        "queries",
        "wasted",
        "states",
        "triangles",
        "wrong"
    );
    for (n, r) in names.iter().zip(&rows) {
        let s = algorithm_summary(r);
        crate::say!(
            "{:<8} {:>10.3} {:>10.3} {:>10.3} {:>9.1} {:>9.1} {:>9.1} {:>12.0} {:>6}",
            n,
            s["mean_frame_ms"].as_f64().unwrap_or(0.0),
            s["p95_frame_ms"].as_f64().unwrap_or(0.0),
            s["max_frame_ms"].as_f64().unwrap_or(0.0),
            s["queries_per_frame"].as_f64().unwrap_or(0.0),
            s["wasted_queries_per_frame"].as_f64().unwrap_or(0.0),
            s["state_changes_per_frame"].as_f64().unwrap_or(0.0),
            s["triangles_per_frame"].as_f64().unwrap_or(0.0),
            s["wrong_pixels"]
        );
    }
    for claim in table["claims"].as_array().into_iter().flatten() {
        crate::say!(
            "{}: {} ({})",
            claim["claim"].as_str().unwrap_or(""),
            claim["measured"].as_str().unwrap_or(""),
            if claim["reproduced"] == true { "reproduced" } else { "not reproduced" }
        );
    }
    if let Some(Some(p)) = names.iter().position(|n| n == "chcpp").map(|k| extras.p_keep[k].as_ref()) {
        p_keep_chart(out, p)?;
    }
    classification_images(out, setup, names, &extras.reports, keep)?;
    if studies {
        run_studies(out, setup, study_frames)?;
    }
    crate::say!("wrote summary.json, frames.csv, reproduction.json and charts to {}", out.root().display());
    Ok(())
}

/// The node classification of frame `frame` for CHC and CHC++ side by side, and CHC++'s
/// multi-query groups (thesis fig. 2.16, 4.2): `classification_<algo>.png`,
/// `multiqueries_chcpp.png`.
pub fn classification_images(
    out: &OutDir,
    setup: &Setup<'_>,
    names: &[String],
    reports: &[vislab_culling::FrameReport],
    frame: u32,
) -> Result<()> {
    let s = setup.scene;
    let h = crate::build_hierarchy(&s.scene, frame, setup.hierarchy);
    let camera = setup.path.camera(frame);
    let (w, hgt) = (setup.width.min(640), setup.height.min(480));
    let mut r = vislab_raster::Rasterizer::new(w, hgt, vislab_raster::Channels { ids: true, gbuffer: true });
    let f = crate::render::render_all(&mut r, s, &camera, frame);
    let background = vislab_raster::images::shade(&f, &s.scene.materials, &[]);
    for (n, report) in names.iter().zip(reports) {
        if n == "chc" || n == "chcpp" {
            crate::explain::classification(
                out,
                &format!("classification_{n}"),
                &h,
                report,
                &background,
                &camera,
                w,
                hgt,
                false,
            )?;
        }
        if n == "chcpp" {
            crate::explain::classification(out, "multiqueries_chcpp", &h, report, &background, &camera, w, hgt, true)?;
        }
    }
    Ok(())
}

/// The thesis's claims for CHC++ (4.4, 4.5) against the measured figures.
pub fn reproduction(names: &[String], rows: &[Vec<FrameRow>]) -> Value {
    let find = |n: &str| names.iter().position(|x| x == n).map(|k| &rows[k]);
    let per = |r: &[FrameRow], f: &dyn Fn(&FrameRow) -> f64| r.iter().map(f).sum::<f64>() / r.len().max(1) as f64;
    let mut claims = vec![];
    let mut claim = |text: &str, measured: String, ok: bool| {
        claims.push(json!({"claim": text, "measured": measured, "reproduced": ok}))
    };
    if let (Some(chc), Some(pp)) = (find("chc"), find("chcpp")) {
        let speed = mean(chc) / mean(pp);
        claim("CHC++ about 2x faster than CHC", format!("{speed:.2}x"), speed >= 1.5);
        let q = per(chc, &|r| r.stats.queries() as f64) / per(pp, &|r| r.stats.queries() as f64).max(1e-9);
        claim("about one order of magnitude fewer queries than CHC", format!("{q:.1}x fewer"), q >= 5.0);
        let sc = per(chc, &|r| r.stats.state_changes as f64) / per(pp, &|r| r.stats.state_changes as f64).max(1e-9);
        claim("up to two orders of magnitude fewer state changes than CHC", format!("{sc:.1}x fewer"), sc >= 10.0);
    }
    if let (Some(nohc), Some(pp)) = (find("nohc"), find("chcpp")) {
        let speed = mean(nohc) / mean(pp);
        claim("CHC++ about 1.5x faster than NOHC", format!("{speed:.2}x"), speed >= 1.25);
    }
    if let (Some(opt), Some(pp)) = (find("opt"), find("chcpp")) {
        let over = 100.0 * (mean(pp) / mean(opt) - 1.0);
        claim("CHC++ within a few percent of OPT", format!("{over:+.1}% over OPT"), over <= 10.0);
    }
    if let (Some(vfc), Some(pp)) = (find("vfc"), find("chcpp")) {
        let slower = vfc.iter().zip(pp).filter(|(v, c)| c.stats.frame_ms > v.stats.frame_ms * 1.0001).count();
        let worst = vfc.iter().zip(pp).map(|(v, c)| c.stats.frame_ms / v.stats.frame_ms).fold(0.0, f64::max);
        claim(
            "CHC++ never slower than VFC",
            format!("slower on {slower} of {} frames (worst {worst:.2}x VFC)", vfc.len()),
            slower == 0,
        );
    }
    json!({"claims": claims})
}

/// Thesis fig. 4.4: p_keep(i) measured over the walkthrough against eq. 4.2.
pub fn p_keep_chart(out: &OutDir, p: &PKeep) -> Result<()> {
    let measured = (0..MAX_PERSISTENCE as u32)
        .filter(|&i| p.all[i as usize] > 0)
        .map(|i| (i as f64, p.keep[i as usize] as f64 / p.all[i as usize] as f64))
        .collect();
    let analytic = (0..MAX_PERSISTENCE as u32).map(|i| (i as f64, PKeep::analytic(i))).collect();
    charts::save(
        out,
        "p_keep",
        &Chart::Line {
            title: "p_keep(i): measured (eq. 4.1) vs analytic (eq. 4.2)".into(),
            x_label: "visibility persistence i (frames)".into(),
            y_label: "probability of keeping the classification".into(),
            series: vec![
                Series { label: "measured".into(), points: measured },
                Series { label: "0.99 - 0.7 exp(-i)".into(), points: analytic },
            ],
        },
    )
}

fn chcpp(components: Components, batch: usize, threshold: u64) -> Algorithm {
    Algorithm::ChcPlusPlus(ChcPlusPlusParams {
        components,
        batch_size: batch,
        threshold,
        ..ChcPlusPlusParams::default()
    })
}

/// The studies, each on the first `frames` frames.
pub fn run_studies(out: &OutDir, setup: &Setup<'_>, frames: u32) -> Result<()> {
    let short = Setup {
        frames: frames.min(setup.frames),
        path: setup.path.clone(),
        profile: setup.profile.clone(),
        shader_mode: setup.shader_mode,
        ..*setup
    };
    let bar = progress(0, "studies");
    // Fig. 4.9: from CHC, add one component at a time.
    let mut c = Components::NONE;
    let mut ladder = vec![("CHC".to_string(), c)];
    for (name, set) in [("+B", 0), ("+R", 1), ("+TB", 2), ("+MQ", 3), ("+PFC", 4), ("+RQ", 5)] {
        match set {
            0 => c.batching = true,
            1 => c.randomization = true,
            2 => c.tight_bounds = true,
            3 => c.multi_queries = true,
            4 => c.frustum_handling = true,
            _ => c.render_queue = true,
        }
        ladder.push((name.to_string(), c));
    }
    let specs: Vec<Algorithm> = ladder.iter().map(|(_, c)| chcpp(*c, 50, 0)).collect();
    let names: Vec<String> = ladder.iter().map(|(n, _)| n.clone()).collect();
    let (rows, _) = run(&short, &specs, None, &bar)?;
    per_frame_chart(
        out,
        "ablation",
        "Ablation: CHC plus one CHC++ component at a time (fig. 4.9)",
        "simulated frame time (ms)",
        &names,
        &rows,
        |r| r.stats.frame_ms,
    )?;
    let mut table = serde_json::Map::new();
    table.insert(
        "ablation".into(),
        json!(names.iter().zip(&rows).map(|(n, r)| json!({"config": n, "mean_frame_ms": mean(r)})).collect::<Vec<_>>()),
    );
    // Fig. 4.12: batch size.
    let sizes = [10usize, 30, 50, 100, 200, 300];
    let specs: Vec<Algorithm> = sizes.iter().map(|&b| chcpp(Components::ALL, b, 0)).collect();
    let (rows, _) = run(&short, &specs, None, &bar)?;
    let points: Vec<(f64, f64)> = sizes.iter().zip(&rows).map(|(&b, r)| (b as f64, mean(r))).collect();
    charts::save(
        out,
        "batch_size",
        &Chart::Line {
            title: "CHC++ mean frame time against batch size b (fig. 4.12)".into(),
            x_label: "batch size b".into(),
            y_label: "mean frame time (ms)".into(),
            series: vec![Series { label: "chcpp".into(), points: points.clone() }],
        },
    )?;
    table.insert(
        "batch_size".into(),
        json!(points.iter().map(|p| json!({"b": p.0, "mean_frame_ms": p.1})).collect::<Vec<_>>()),
    );
    // Speed against accuracy over the visible-pixel threshold.
    let thresholds = [0u64, 1, 4, 16, 64, 256];
    let specs: Vec<Algorithm> = thresholds.iter().map(|&t| chcpp(Components::ALL, 50, t)).collect();
    let (rows, _) = run(&short, &specs, None, &bar)?;
    let points: Vec<(String, f64, f64)> = thresholds
        .iter()
        .zip(&rows)
        .map(|(t, r)| {
            (format!("t={t}"), mean(r), r.iter().map(|x| x.wrong_pixels as f64).sum::<f64>() / r.len().max(1) as f64)
        })
        .collect();
    charts::save(
        out,
        "threshold",
        &Chart::Scatter {
            title: "CHC++ speed against accuracy over the visible-pixel threshold".into(),
            x_label: "mean frame time (ms)".into(),
            y_label: "wrong pixels per frame".into(),
            groups: vec![Group {
                label: "CHC++ by visible-pixel threshold t".into(),
                points: points.clone(),
                joined: true,
            }],
        },
    )?;
    table.insert(
        "threshold".into(),
        json!(points
            .iter()
            .map(|p| json!({"threshold": p.0, "mean_frame_ms": p.1, "wrong_pixels_per_frame": p.2}))
            .collect::<Vec<_>>()),
    );
    // Fig. 4.10: shader complexity.
    let mut series = vec![];
    let mut shader_rows = vec![];
    for (name, spec) in
        [("vfc", Algorithm::Vfc), ("nohc", Algorithm::Nohc { threshold: 0 }), ("chcpp", chcpp(Components::ALL, 50, 0))]
    {
        let mut points = vec![];
        for (k, (mode_name, mode)) in
            [("DP", ShaderMode::DepthOnly), ("FIX", ShaderMode::Fixed), ("SH", ShaderMode::Materials)]
                .iter()
                .enumerate()
        {
            let s = Setup { shader_mode: *mode, path: short.path.clone(), profile: short.profile.clone(), ..short };
            let (rows, _) = run(&s, std::slice::from_ref(&spec), None, &bar)?;
            points.push((k as f64, mean(&rows[0])));
            shader_rows.push(json!({"algorithm": name, "shading": mode_name, "mean_frame_ms": mean(&rows[0])}));
        }
        series.push(Series { label: name.into(), points });
    }
    charts::save(
        out,
        "shaders",
        &Chart::Line {
            title: "Mean frame time by shading: 0 = depth only, 1 = fixed, 2 = material shaders (fig. 4.10)".into(),
            x_label: "shading".into(),
            y_label: "mean frame time (ms)".into(),
            series,
        },
    )?;
    table.insert("shaders".into(), json!(shader_rows));
    // Fig. 4.13: swift turns, old and new handling of previously frustum-culled nodes.
    if let Ok(turns) = setup.scene.path("city/turns").or_else(|_| setup.scene.path("auto/orbit")) {
        let s = Setup { path: turns, profile: short.profile.clone(), shader_mode: short.shader_mode, ..short };
        let old = Components { frustum_handling: false, ..Components::ALL };
        let (rows, _) = run(&s, &[chcpp(old, 50, 0), chcpp(Components::ALL, 50, 0)], None, &bar)?;
        let names = vec!["OLD VFC".to_string(), "NEW VFC".to_string()];
        per_frame_chart(
            out,
            "frustum_handling",
            &format!("Swift turns ({}): previously frustum-culled nodes (fig. 4.13)", s.path.name),
            "simulated frame time (ms)",
            &names,
            &rows,
            |r| r.stats.frame_ms,
        )?;
        table.insert("frustum_handling".into(), json!({"path": s.path.name, "old_mean_ms": mean(&rows[0]), "new_mean_ms": mean(&rows[1]), "old_max_ms": rows[0].iter().map(|r| r.stats.frame_ms).fold(0.0, f64::max), "new_max_ms": rows[1].iter().map(|r| r.stats.frame_ms).fold(0.0, f64::max)}));
    }
    bar.finish_and_clear();
    out.write_json("studies.json", &Value::Object(table))?;
    Ok(())
}
