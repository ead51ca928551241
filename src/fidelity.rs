//! `vislab cull --backend wgpu`: the algorithms on real hardware (or lavapipe), then the
//! same walkthrough on the simulated device with the chosen profile, and how faithful
//! the simulator is: per algorithm the Pearson correlation and mean ratio of per-frame
//! times, queries and state changes (issue 9).

use crate::charts::{self, Chart, Series};
use crate::cull::{run, run_on, Algorithm, Backend, FrameRow, Setup};
use crate::cull_output::{summary, write_frames_csv, write_main_charts};
use crate::error::Result;
use crate::experiment::{progress, OutDir};
use serde_json::{json, Map, Value};

/// Pearson's r of two series (NaN when either is constant).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()) as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// Correlation and mean ratio (simulated / measured) of one per-frame figure.
fn compare(sim: &[FrameRow], real: &[FrameRow], f: fn(&FrameRow) -> f64) -> Value {
    let (s, r): (Vec<f64>, Vec<f64>) = sim.iter().zip(real).map(|(a, b)| (f(a), f(b))).unzip();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    json!({"pearson_r": pearson(&s, &r), "mean_ratio": mean(&s) / mean(&r)})
}

/// Runs `specs` on wgpu and on the simulator; writes summary.json, frames.csv and charts
/// of the wgpu run, sim/ with the simulated run, and fidelity.json with the comparison,
/// which it returns with the mean frame times of both runs.
pub fn cull_wgpu(
    out: &OutDir,
    setup: &Setup<'_>,
    names: &[String],
    specs: &[Algorithm],
    adapter: Option<String>,
) -> Result<Value> {
    let bar = progress(0, "culling on wgpu");
    let (real, _) = run_on(setup, specs, None, &bar, &Backend::Wgpu { adapter: adapter.clone() })?;
    bar.finish_and_clear();
    // The adapter's name, as the run's devices opened it.
    let name = vislab_raster::device::gpu::GpuDevice::new(&setup.scene.scene, 1, 1, adapter.as_deref())
        .map(|d| d.adapter)
        .unwrap_or_default();
    let frames = real.first().map_or(0, |r| r.len());
    let scene = &setup.scene.scene.name;
    out.write_json(
        "summary.json",
        &summary(scene, &setup.path.name, &format!("wgpu: {name}"), frames, setup.width, setup.height, names, &real),
    )?;
    write_frames_csv(out, names, &real)?;
    write_main_charts(out, &format!("{scene} {} (wgpu: {name})", setup.path.name), names, &real)?;
    let bar = progress(0, "culling on the simulator");
    let (sim, _) = run(setup, specs, None, &bar)?;
    bar.finish_and_clear();
    let sim_dir = OutDir::create(&out.root().join("sim"), true)?;
    sim_dir.write_json(
        "summary.json",
        &summary(scene, &setup.path.name, &setup.profile.name, frames, setup.width, setup.height, names, &sim),
    )?;
    write_frames_csv(&sim_dir, names, &sim)?;
    let mut algorithms = Map::new();
    let mut series = vec![];
    for ((n, s), r) in names.iter().zip(&sim).zip(&real) {
        algorithms.insert(
            n.clone(),
            json!({
                "frame_ms": compare(s, r, |x| x.stats.frame_ms),
                "queries": compare(s, r, |x| x.stats.queries() as f64),
                "state_changes": compare(s, r, |x| x.stats.state_changes as f64),
                "draw_calls": compare(s, r, |x| x.stats.draw_calls as f64),
            }),
        );
        series.push(Series {
            label: format!("{n} measured"),
            points: r.iter().enumerate().map(|(i, x)| (i as f64, x.stats.frame_ms)).collect(),
        });
        series.push(Series {
            label: format!("{n} simulated"),
            points: s.iter().enumerate().map(|(i, x)| (i as f64, x.stats.frame_ms)).collect(),
        });
    }
    let fidelity = json!({
        "adapter": name,
        "profile": setup.profile.name,
        "scene": scene,
        "path": setup.path.name,
        "frames": frames,
        "algorithms": algorithms,
    });
    out.write_json("fidelity.json", &fidelity)?;
    charts::save(
        out,
        "fidelity",
        &Chart::Line {
            title: format!(
                "{scene} {}: measured on {name} against simulated ({})",
                setup.path.name, setup.profile.name
            ),
            x_label: "frame".into(),
            y_label: "frame time (ms)".into(),
            series,
        },
    )?;
    for (n, v) in &algorithms {
        crate::say!(
            "{n:<8} frame time r = {}, simulated/measured = {}; queries r = {}; state changes r = {}",
            figure(&v["frame_ms"]["pearson_r"]),
            figure(&v["frame_ms"]["mean_ratio"]),
            figure(&v["queries"]["pearson_r"]),
            figure(&v["state_changes"]["pearson_r"])
        );
    }
    crate::say!("wrote summary.json, frames.csv, charts, sim/ and fidelity.json to {}", out.root().display());
    Ok(json!({"fidelity": fidelity, "measured": mean_frame_ms(&real), "simulated": mean_frame_ms(&sim)}))
}

/// A figure of fidelity.json for the terminal. JSON writes one that is not finite as null:
/// the correlation of a series that stays constant (VFC issues no queries), or a ratio
/// over a measured mean of zero.
fn figure(v: &Value) -> String {
    v.as_f64().map_or_else(|| "undefined".into(), |x| format!("{x:.3}"))
}

fn mean_frame_ms(rows: &[Vec<FrameRow>]) -> Vec<f64> {
    rows.iter().map(|r| r.iter().map(|x| x.stats.frame_ms).sum::<f64>() / r.len().max(1) as f64).collect()
}

/// How one frame compares on wgpu and on the CPU rasterizer.
pub struct CrossCheck {
    pub adapter: String,
    /// Pixels whose depth differs (relative 1e-5), and whose object id differs.
    pub depth_differ: f64,
    pub ids_differ: f64,
    /// Hierarchy node queries (against half the objects drawn) classified alike.
    pub queries_agree: f64,
    pub queries: usize,
}

/// Renders a frame of `s` at `frame` of its first walkthrough on both backends.
pub fn cross_check(
    s: &crate::scenes::LoadedScene,
    width: u32,
    height: u32,
    adapter: Option<&str>,
) -> Result<CrossCheck> {
    use vislab_raster::device::{CostProfile, Device, SimDevice};
    let mut g = vislab_raster::device::gpu::GpuDevice::new(&s.scene, width, height, adapter)
        .map_err(|e| crate::Error::new("--backend wgpu", e))?;
    let channels = vislab_raster::Channels { ids: true, gbuffer: false };
    let mut c = SimDevice::new(&s.scene, CostProfile::zero("cross-check"), width, height, channels);
    let path = &s.paths[0];
    let frame = path.frames / 4;
    let camera = path.camera(frame);
    for d in [&mut c as &mut dyn Device, &mut g] {
        d.begin_frame(&camera, frame);
        (0..s.scene.objects.len() as u32).for_each(|o| d.draw(o));
    }
    let (gf, cf) = (g.read_frame(), c.frame_buffers());
    g.end_frame();
    c.end_frame();
    let n = (width * height) as f64;
    let depth_differ =
        cf.depth.iter().zip(&gf.depth).filter(|(a, b)| (**a - **b).abs() > 1e-5 * a.abs().max(1e-3)).count() as f64 / n;
    let ids_differ = cf.ids.iter().zip(&gf.ids).filter(|(a, b)| a != b).count() as f64 / n;
    let h = crate::build_hierarchy(&s.scene, frame, vislab_culling::HierarchyParams::default());
    let mut answers = vec![];
    for d in [&mut c as &mut dyn Device, &mut g] {
        d.begin_frame(&camera, frame);
        (0..s.scene.objects.len() as u32).step_by(2).for_each(|o| d.draw(o));
        let handles: Vec<_> = h.nodes.iter().map(|node| d.issue_query(&[node.bounds])).collect();
        answers.push(handles.into_iter().map(|q| d.wait(q) > 0).collect::<Vec<bool>>());
        d.end_frame();
    }
    let agree = answers[0].iter().zip(&answers[1]).filter(|(a, b)| a == b).count();
    Ok(CrossCheck {
        adapter: g.adapter.clone(),
        depth_differ,
        ids_differ,
        queries_agree: agree as f64 / h.nodes.len().max(1) as f64,
        queries: h.nodes.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::{figure, pearson};

    #[test]
    fn pearson_is_one_for_a_line_and_minus_one_for_its_mirror() {
        let a = [1.0, 2.0, 3.0, 5.0];
        let b: Vec<f64> = a.iter().map(|x| 3.0 * x + 1.0).collect();
        let c: Vec<f64> = a.iter().map(|x| -x).collect();
        assert!((pearson(&a, &b) - 1.0).abs() < 1e-12);
        assert!((pearson(&a, &c) + 1.0).abs() < 1e-12);
        assert!(pearson(&a, &[2.0; 4]).is_nan());
    }

    #[test]
    fn an_undefined_figure_reads_as_undefined_not_nan() {
        // What fidelity.json holds for VFC's queries (none in either run) and for a figure.
        let undefined = serde_json::to_value(pearson(&[0.0; 3], &[0.0; 3])).unwrap();
        assert_eq!(figure(&undefined), "undefined");
        // A ratio over a zero mean: infinite, which JSON also writes as null.
        assert_eq!(figure(&serde_json::to_value(1.0 / 0.0f64).unwrap()), "undefined");
        assert_eq!(figure(&serde_json::json!(0.46210)), "0.462");
    }
}
