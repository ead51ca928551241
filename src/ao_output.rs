//! Outputs of the AO experiment: `summary.json` with the documented keys, `frames.csv`,
//! `sweep.csv`, the pictures (side by side, invalidation ages, convergence) and charts.

use crate::ao_experiment::{median, AoResults, AoRow, AoSetup, SweepPoint};
use crate::charts::{self, Chart, Group, Series};
use crate::error::{Error, Result};
use crate::experiment::OutDir;
use serde_json::{json, Map, Value};
use vislab_ao::{Blur, Invalidation, TssaoFrame};
use vislab_raster::images::write_png;

/// The speed-accuracy sweep as chart groups, one per swept parameter (SSAO's samples at
/// each blur, TSSAO's n_max), each point named by its value; `pick` 0 takes the error
/// against the ray-traced reference, 1 against the converged estimator.
fn sweep_groups(sweep: &[SweepPoint], estimator: &str, pick: usize) -> Vec<Group> {
    let mut groups: Vec<Group> = vec![];
    for p in sweep {
        let (group, member) = match p.n_max {
            Some(n) => ("tssao: n_max".to_string(), n),
            None if p.blur == Blur::None => (format!("ssao-{estimator}, no blur: samples"), p.samples),
            None => (format!("ssao-{estimator}, {} blur: samples", p.blur.name()), p.samples),
        };
        let point = (member.to_string(), p.ms, [p.rmse_vs_raytraced, p.rmse_vs_converged][pick]);
        match groups.iter_mut().find(|g| g.label == group) {
            Some(g) => g.points.push(point),
            None => groups.push(Group { label: group, points: vec![point], joined: true }),
        }
    }
    groups
}

/// Error above the steady state that still counts as a ghost (ghost_frames).
pub const GHOST_MARGIN: f64 = 0.02;

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

/// The summary object with exactly the keys of issue 6.
pub fn summary(setup: &AoSetup<'_>, res: &AoResults) -> Value {
    let mut methods = Map::new();
    for (i, m) in setup.methods.iter().enumerate() {
        let rows = &res.rows[i];
        let of = |f: fn(&AoRow) -> Option<f64>| mean(rows.iter().filter_map(f));
        methods.insert(
            m.name().to_string(),
            json!({
                "ms_per_frame": median(rows.iter().map(|r| r.ms).collect()),
                "rmse_vs_raytraced": of(|r| r.rmse_vs_raytraced),
                "rmse_vs_converged": of(|r| r.rmse_vs_converged),
                "ssim_vs_raytraced": of(|r| r.ssim_vs_raytraced),
                "flicker": of(|r| r.flicker),
                "ghost_frames": res.ghosting[i].ghost_frames(GHOST_MARGIN),
            }),
        );
    }
    json!({
        "scene": setup.scene.scene.name,
        "path": setup.path.name,
        "width": setup.width,
        "height": setup.height,
        "frames": setup.frames,
        "methods": methods,
    })
}

/// Writes every output file of a run.
pub fn write_all(out: &OutDir, setup: &AoSetup<'_>, res: &AoResults) -> Result<()> {
    out.write_json("summary.json", &summary(setup, res))?;
    let opt = |v: Option<f64>| v.map(|x| format!("{x:.6}")).unwrap_or_default();
    let mut rows = vec![];
    for (i, m) in setup.methods.iter().enumerate() {
        for r in &res.rows[i] {
            rows.push(vec![
                r.frame.to_string(),
                m.name().to_string(),
                format!("{:.4}", r.ms),
                r.taps.to_string(),
                opt(r.flicker),
                opt(r.rmse_vs_raytraced),
                opt(r.rmse_vs_converged),
                opt(r.ssim_vs_raytraced),
                opt(r.ssim_vs_converged),
            ]);
        }
    }
    out.write_csv(
        "frames.csv",
        &[
            "frame",
            "method",
            "ms",
            "taps",
            "flicker",
            "rmse_vs_raytraced",
            "rmse_vs_converged",
            "ssim_vs_raytraced",
            "ssim_vs_converged",
        ],
        &rows,
    )?;
    let sweep: Vec<Vec<String>> = res
        .sweep
        .iter()
        .map(|p| {
            vec![
                p.label.clone(),
                p.samples.to_string(),
                p.blur.name().to_string(),
                p.n_max.map(|n| n.to_string()).unwrap_or_default(),
                format!("{:.4}", p.ms),
                format!("{:.6}", p.rmse_vs_raytraced),
                format!("{:.6}", p.rmse_vs_converged),
            ]
        })
        .collect();
    out.write_csv(
        "sweep.csv",
        &["config", "samples", "blur", "n_max", "ms_per_frame", "rmse_vs_raytraced", "rmse_vs_converged"],
        &sweep,
    )?;
    let change: Vec<Vec<String>> =
        res.view_change.iter().map(|(f, e)| vec![f.to_string(), format!("{e:.6}")]).collect();
    out.write_csv("view_change.csv", &["frame", "rmse_vs_previous_reference"], &change)?;
    write_pictures(out, setup, res)?;
    write_charts(out, setup, res)
}

/// Greyscale pixels of an AO image.
fn grey(ao: &[f32]) -> Vec<[u8; 3]> {
    ao.iter().map(|&v| [(v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8; 3]).collect()
}

/// Fig. 5.7's colouring: white once sampling has dropped to k₂ (conv ≥ c_spatial), else
/// red for just invalidated, fading to black over 30 frames.
pub fn age_colours(t: &TssaoFrame, c_spatial: f32) -> Vec<[u8; 3]> {
    (0..t.ao.len())
        .map(|i| {
            if t.invalidation[i] == Invalidation::Offscreen && t.age[i] == 0 && t.convergence[i] == 0.0 {
                return [0, 0, 64];
            }
            if t.convergence[i] >= c_spatial {
                return [255, 255, 255];
            }
            let fade = 1.0 - (t.age[i] as f32 / 30.0).min(1.0);
            [(fade * 255.0) as u8, 0, 0]
        })
        .collect()
}

/// Images side by side with a white 4-pixel gap.
pub fn side_by_side(images: &[Vec<[u8; 3]>], width: u32, height: u32) -> (u32, Vec<[u8; 3]>) {
    let gap = 4;
    let total = images.len() as u32 * (width + gap) - gap;
    let mut out = vec![[255u8; 3]; (total * height) as usize];
    for (k, img) in images.iter().enumerate() {
        let x0 = k as u32 * (width + gap);
        for y in 0..height {
            for x in 0..width {
                out[(y * total + x0 + x) as usize] = img[(y * width + x) as usize];
            }
        }
    }
    (total, out)
}

fn write_pictures(out: &OutDir, setup: &AoSetup<'_>, res: &AoResults) -> Result<()> {
    let (w, h) = (setup.width, setup.height);
    let png = |name: &str, width: u32, px: &[[u8; 3]]| -> Result<()> {
        write_png(&out.path(name)?, width, h, px).map_err(|e| Error::new(name, e))
    };
    let mut frames: Vec<u32> = res.pictures.ao.iter().map(|(f, _, _)| *f).collect();
    frames.dedup();
    for f in frames {
        let of_frame: Vec<_> = res.pictures.ao.iter().filter(|(x, _, _)| *x == f).collect();
        // Order of fig. 5.11: references first, then the methods as given.
        let order = |n: &str| {
            if n == "raytraced" {
                0
            } else if n.starts_with("converged-") {
                1
            } else {
                2
            }
        };
        let mut sorted = of_frame.clone();
        sorted.sort_by_key(|(_, n, _)| order(n));
        for (_, name, ao) in &sorted {
            png(&format!("ao_{f:04}_{name}.png"), w, &grey(ao))?;
        }
        let (tw, strip) = side_by_side(&sorted.iter().map(|(_, _, ao)| grey(ao)).collect::<Vec<_>>(), w, h);
        png(&format!("side_by_side_{f:04}.png"), tw, &strip)?;
        let names: Vec<&str> = sorted.iter().map(|(_, n, _)| n.as_str()).collect();
        out.write(&format!("side_by_side_{f:04}.txt"), names.join(" | ") + "\n")?;
    }
    for (f, t) in &res.pictures.tssao {
        png(&format!("tssao_age_{f:04}.png"), w, &age_colours(t, setup.tssao.c_spatial))?;
        png(&format!("tssao_convergence_{f:04}.png"), w, &grey(&t.convergence))?;
    }
    for (f, px) in &res.pictures.shaded {
        png(&format!("shaded_tssao_{f:04}.png"), w, px)?;
    }
    Ok(())
}

fn write_charts(out: &OutDir, setup: &AoSetup<'_>, res: &AoResults) -> Result<()> {
    let label = format!("{} {}, {}×{}", setup.scene.scene.name, setup.path.name, setup.width, setup.height);
    let series = |f: fn(&AoRow) -> Option<f64>| -> Vec<Series> {
        setup
            .methods
            .iter()
            .enumerate()
            .map(|(i, m)| Series {
                label: m.name().to_string(),
                points: res.rows[i].iter().filter_map(|r| f(r).map(|v| (r.frame as f64, v))).collect(),
            })
            .collect()
    };
    charts::save(
        out,
        "convergence",
        &Chart::Line {
            title: format!("Error against the converged estimator per frame — {label}"),
            x_label: "frame".into(),
            y_label: "RMSE vs converged (same estimator)".into(),
            series: series(|r| r.rmse_vs_converged),
        },
    )?;
    charts::save(
        out,
        "flicker",
        &Chart::Line {
            title: format!("Temporal flicker on static pixels — {label}"),
            x_label: "frame".into(),
            y_label: "mean |AO_t − AO_t−1|".into(),
            series: series(|r| r.flicker),
        },
    )?;
    let ghost: Vec<Series> = setup
        .methods
        .iter()
        .enumerate()
        .map(|(i, m)| Series {
            label: m.name().to_string(),
            points: (0..vislab_ao::metrics::GHOST_AGES)
                .filter_map(|a| res.ghosting[i].error_at(a).map(|e| (a as f64, e)))
                .collect(),
        })
        .collect();
    charts::save(
        out,
        "ghosting",
        &Chart::Line {
            title: format!("Error by frames since disocclusion — {label}"),
            x_label: "frames since disocclusion".into(),
            y_label: "mean |AO − converged|".into(),
            series: ghost,
        },
    )?;
    let estimator = setup.tssao.estimator.name();
    for (name, pick, what) in
        [("speed_accuracy_raytraced", 0, "RMSE vs ray-traced"), ("speed_accuracy_converged", 1, "RMSE vs converged")]
    {
        let mut groups = sweep_groups(&res.sweep, estimator, pick);
        let methods = setup.methods.iter().enumerate().map(|(i, m)| {
            let rows = &res.rows[i];
            let err = mean(rows.iter().filter_map(|r| [r.rmse_vs_raytraced, r.rmse_vs_converged][pick]));
            (m.name().to_string(), median(rows.iter().map(|r| r.ms).collect()), err)
        });
        groups.push(Group { label: "methods at their settings".into(), points: methods.collect(), joined: false });
        charts::save(
            out,
            name,
            &Chart::Scatter {
                title: format!("Speed against accuracy — {label}"),
                x_label: "ms per frame".into(),
                y_label: what.into(),
                groups,
            },
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ao_experiment::{SWEEP_N_MAX, SWEEP_SAMPLES};

    fn point(samples: u32, blur: Blur, n_max: Option<u32>) -> SweepPoint {
        let ms = (samples + n_max.unwrap_or(0)) as f64;
        SweepPoint { label: String::new(), samples, blur, n_max, ms, rmse_vs_raytraced: 0.5, rmse_vs_converged: 0.25 }
    }

    #[test]
    fn the_sweep_groups_by_parameter_and_names_each_point_by_its_value() {
        let mut sweep: Vec<SweepPoint> =
            [Blur::Weak, Blur::Strong].into_iter().flat_map(|b| SWEEP_SAMPLES.map(|s| point(s, b, None))).collect();
        sweep.push(point(256, Blur::None, None));
        sweep.extend(SWEEP_N_MAX.map(|n| point(0, Blur::None, Some(n))));
        let groups = sweep_groups(&sweep, "ritschel", 1);
        let labels: Vec<&str> = groups.iter().map(|g| g.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "ssao-ritschel, weak blur: samples",
                "ssao-ritschel, strong blur: samples",
                "ssao-ritschel, no blur: samples",
                "tssao: n_max"
            ]
        );
        let names = |g: &Group| g.points.iter().map(|p| p.0.clone()).collect::<Vec<_>>();
        assert_eq!(names(&groups[0]), ["8", "16", "32", "64", "128"]);
        assert_eq!(names(&groups[3]), ["50", "150", "500", "1000", "1500"]);
        assert!(groups.iter().flat_map(|g| &g.points).all(|p| p.2 == 0.25));
        assert_eq!(groups[3].points[2].1, 500.0);
    }
}
