//! The report's ambient occlusion section: `vislab ao` on the cathedral walkthrough with
//! the table of methods, the claims of thesis chapter 5, the charts, side-by-side images
//! (fig. 5.11) and the TSSAO teaching maps (fig. 5.7).

use crate::ao_experiment::{run, AoSetup, Method, Timing};
use crate::ao_output::{summary, write_all};
use crate::error::Result;
use crate::experiment::{progress, OutDir};
use crate::scenes::{self, Scale};
use serde_json::Value;
use std::fmt::Write as _;
use vislab_ao::{Blur, TssaoParams};

/// Sizes of the AO experiment in a report run.
pub struct AoPlan {
    pub scale: Scale,
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    pub reference_every: u32,
    pub raytrace_spp: u32,
    pub converged_samples: u32,
}

impl AoPlan {
    pub fn new(quick: bool) -> AoPlan {
        if quick {
            AoPlan {
                scale: Scale::Tiny,
                width: 160,
                height: 120,
                frames: 24,
                reference_every: 8,
                raytrace_spp: 64,
                converged_samples: 512,
            }
        } else {
            AoPlan {
                scale: Scale::Default,
                width: 320,
                height: 240,
                frames: 120,
                reference_every: 10,
                raytrace_spp: 512,
                converged_samples: 1024,
            }
        }
    }
}

/// Runs the experiment into `out/ao_cathedral` and returns the section's HTML.
pub fn ao_section(out: &OutDir, plan: &AoPlan) -> Result<String> {
    let s = scenes::load("cathedral", plan.scale, 1)?;
    let walk = s.path("cathedral/orbit")?;
    let names = ["ssao-crytek", "ssao-fc", "ssao-ritschel", "hbao", "tssao"];
    let setup = AoSetup {
        scene: &s,
        frames: plan.frames.min(walk.frames),
        path: walk,
        width: plan.width,
        height: plan.height,
        methods: names.iter().map(|n| Method::parse(n)).collect::<Result<Vec<_>>>()?,
        samples: 32,
        blur: Blur::Weak,
        tssao: TssaoParams::default(),
        reference_every: plan.reference_every,
        raytrace_spp: plan.raytrace_spp,
        converged_samples: plan.converged_samples,
        half_resolution: false,
        guard_band: 0.0,
        timing: Timing::Measured,
    };
    let sub = "ao_cathedral";
    let dir = OutDir::create(&out.root().join(sub), true)?;
    let bar = progress(setup.frames as u64, "ao cathedral/orbit");
    let res = run(&setup, &|_| bar.inc(1))?;
    bar.finish_and_clear();
    write_all(&dir, &setup, &res)?;
    let sum = summary(&setup, &res);
    let command = format!(
        "vislab ao --scene cathedral --scale {} --path orbit --frames {} --width {} --height {} --reference-every {} --raytrace-spp {} --converged-samples {} --out DIR",
        plan.scale.name(),
        setup.frames,
        plan.width,
        plan.height,
        plan.reference_every,
        plan.raytrace_spp,
        plan.converged_samples
    );
    let mut html = format!(
        "<h2>Screen-space ambient occlusion (thesis chapter 5)</h2>\n<p>Every method on the same G-buffers of the cathedral walkthrough (three animated objects), \
against a ray-traced reference ({} cosine-weighted rays per pixel, same radius and falloff) and the same estimator converged ({} samples, no blur), which separates \
screen-space bias from noise. SSAO baselines use 32 samples and the weak blur; TSSAO refines Ritschel's estimator with table 5.1's parameters. Times are this CPU's \
wall clock (noisy); the table 5.2 figures come from <code>vislab bench ao</code> (README).</p>\n<p><code>{command}</code> — raw data: \
<a href=\"{sub}/summary.json\">summary.json</a>, <a href=\"{sub}/frames.csv\">frames.csv</a>, <a href=\"{sub}/sweep.csv\">sweep.csv</a></p>\n\
<table><tr><th>method</th><th>ms / frame</th><th>RMSE vs ray-traced</th><th>RMSE vs converged</th><th>SSIM vs ray-traced</th><th>flicker</th><th>ghost frames</th></tr>\n",
        plan.raytrace_spp, plan.converged_samples
    );
    for n in names {
        let m = &sum["methods"][n];
        let f = |k: &str| m[k].as_f64().unwrap_or(0.0);
        let _ = writeln!(
            html,
            "<tr><td>{n}</td><td>{:.2}</td><td>{:.4}</td><td>{:.4}</td><td>{:.3}</td><td>{:.4}</td><td>{}</td></tr>",
            f("ms_per_frame"),
            f("rmse_vs_raytraced"),
            f("rmse_vs_converged"),
            f("ssim_vs_raytraced"),
            f("flicker"),
            m["ghost_frames"]
        );
    }
    html += "</table>\n";
    let change = res.view_change.iter().map(|(_, e)| e).sum::<f64>() / res.view_change.len().max(1) as f64;
    let _ = writeln!(
        html,
        "<p>Finding: screen-space AO depends on the view. Between reference frames ({} frames apart) the converged estimate of the same static surface points changes by \
{change:.4} RMSE (<a href=\"{sub}/view_change.csv\">view_change.csv</a>); TSSAO's history averages estimates from earlier views, so under camera motion it drifts \
from the current view's converged estimate — more with a longer history (the n_max points of <a href=\"{sub}/sweep.csv\">sweep.csv</a>) — while against the \
ray-traced truth it stays level with blurred SSAO-32. On a still camera it converges below SSAO-256 (tests/ao.rs).</p>",
        plan.reference_every
    );
    html += &claims(&sum, &res.sweep);
    for (chart, caption) in [
        ("speed_accuracy_converged", "Speed against accuracy (noise): RMSE against the converged estimator over ms per frame. Lines are sweeps, each point named by its value: SSAO with TSSAO's estimator at 8–128 samples with weak and strong blur, 256 samples unblurred, TSSAO over n_max; the separate points are every method at its settings. Down and left is better."),
        ("speed_accuracy_raytraced", "Speed against accuracy (total error): against the ray-traced reference, screen-space bias dominates and samples stop helping. A method far above the rest (Crytek's grey flat surfaces) is drawn just above them, its label giving its value after ↑."),
        ("convergence", "Error against the converged estimator per reference frame. The thesis expects TSSAO to fall below the 32-sample baselines once its history fills; the claims above say whether it does on this walk, and the finding above why it may drift instead."),
        ("flicker", "Temporal flicker on world-static pixels per frame: TSSAO's accumulated samples are meant to keep still surfaces still (the last claim above)."),
        ("ghosting", "Error by frames since a disocclusion: how long a method needs to catch up on newly visible surfaces."),
    ] {
        let _ = writeln!(html, "<figure><img src=\"{sub}/{chart}.svg\" alt=\"{chart}\" width=\"520\"><figcaption>{caption}<br><code>{command}</code></figcaption></figure>");
    }
    let frames: Vec<u32> = res.pictures.tssao.iter().map(|(f, _)| *f).collect();
    for f in frames {
        let order = std::fs::read_to_string(dir.root().join(format!("side_by_side_{f:04}.txt"))).unwrap_or_default();
        let _ = writeln!(
            html,
            "<h4>Frame {f}</h4>\n<figure><img src=\"{sub}/side_by_side_{f:04}.png\" alt=\"side by side {f}\" width=\"1060\"><figcaption>AO side by side (fig. 5.11), left to right: {}.<br>Look at the contact shadows under pews and the crispness of TSSAO next to the blurred baselines.</figcaption></figure>\n\
<figure><img src=\"{sub}/tssao_age_{f:04}.png\" alt=\"TSSAO invalidation {f}\" width=\"320\"><figcaption>TSSAO invalidation by age (fig. 5.7): red just invalidated, fading to black; white converged (conv ≥ c_spatial); dark blue entered the screen this frame.<br>Disocclusions trail the moving figure, box and sculpture and the screen edges.</figcaption></figure>\n\
<figure><img src=\"{sub}/tssao_convergence_{f:04}.png\" alt=\"TSSAO convergence {f}\" width=\"320\"><figcaption>TSSAO convergence conv(p) = min(n_t, n_max)/n_max, black 0, white 1.<br>Where it is dark, TSSAO spends k₁ = 32 samples and the spatial filter.</figcaption></figure>\n\
<figure><img src=\"{sub}/shaded_tssao_{f:04}.png\" alt=\"shaded {f}\" width=\"320\"><figcaption>The frame shaded with TSSAO's AO modulating the ambient term.<br><code>{command}</code></figcaption></figure>",
            order.trim()
        );
    }
    Ok(html)
}

/// The claims of chapter 5 this run can check, each with what was measured.
fn claims(sum: &Value, sweep: &[crate::ao_experiment::SweepPoint]) -> String {
    let m = |n: &str, k: &str| sum["methods"][n][k].as_f64().unwrap_or(f64::NAN);
    let ssao256 =
        sweep.iter().find(|p| p.samples == 256 && p.n_max.is_none()).map_or(f64::NAN, |p| p.rmse_vs_converged);
    let rows = [
        (
            "TSSAO is faster than SSAO with 32 samples (table 5.2)",
            format!("{:.2} vs {:.2} ms per frame", m("tssao", "ms_per_frame"), m("ssao-ritschel", "ms_per_frame")),
            m("tssao", "ms_per_frame") < m("ssao-ritschel", "ms_per_frame"),
        ),
        (
            "TSSAO has less noise than SSAO-32 with blur (fig. 5.11)",
            format!(
                "RMSE vs converged {:.4} vs {:.4}",
                m("tssao", "rmse_vs_converged"),
                m("ssao-ritschel", "rmse_vs_converged")
            ),
            m("tssao", "rmse_vs_converged") < m("ssao-ritschel", "rmse_vs_converged"),
        ),
        (
            "TSSAO approaches the many-sample reference (5.3: 'converges to the reference')",
            format!("RMSE vs converged {:.4}; SSAO-256 without blur {:.4}", m("tssao", "rmse_vs_converged"), ssao256),
            m("tssao", "rmse_vs_converged") <= ssao256,
        ),
        (
            "TSSAO flickers less than SSAO (5.2.5)",
            format!("{:.4} vs {:.4}", m("tssao", "flicker"), m("ssao-ritschel", "flicker")),
            m("tssao", "flicker") < m("ssao-ritschel", "flicker"),
        ),
    ];
    crate::report::claims_table(&rows)
}
