//! The report's interleaved subdivision section: `vislab subdivide` on the city and the
//! office, with table 3.2, the claims of thesis 3.5.6, the render cost against memory
//! curves (fig. 3.17), fig. 3.18 and the pictures of fig. 3.19.

use crate::error::Result;
use crate::experiment::{progress, OutDir};
use crate::scenes::{self, Scale};
use crate::subdivide::{run, Method, SubdivideSetup};
use crate::subdivide_output::{table, write_outputs};
use std::fmt::Write as _;

/// Sizes of the subdivision runs in a report: (scene, construction samples, evaluation
/// samples, budget in MiB) per scene.
pub struct SubdividePlan {
    pub scale: Scale,
    pub runs: Vec<(&'static str, u32, u32, f64)>,
    pub checkpoints: usize,
}

impl SubdividePlan {
    pub fn new(quick: bool) -> SubdividePlan {
        if quick {
            SubdividePlan {
                scale: Scale::Tiny,
                runs: vec![("city", 20_000, 40_000, 0.25), ("office", 20_000, 40_000, 0.25)],
                checkpoints: 6,
            }
        } else {
            SubdividePlan {
                scale: Scale::Default,
                runs: vec![("city", 300_000, 600_000, 4.0), ("office", 300_000, 600_000, 2.0)],
                checkpoints: 12,
            }
        }
    }
}

/// Runs the experiment on each scene of the plan; returns the section.
pub fn subdivide_section(out: &OutDir, plan: &SubdividePlan) -> Result<String> {
    let profile = crate::profiles::load("gf8800")?;
    let model = crate::viewcells::cost_model(&profile);
    let mut html = String::from(
        "<h2>Interleaved view space and object space subdivision (thesis 3.5)</h2>\n<p>INT refines a kD-tree over view space and a BVH over the triangles together, always \
taking the split with the best render cost reduction per byte (p = dR/dM, eq. 3.5), in batches of at least 100 and at most 900 splits per domain with 2,000 affected candidates \
repaired, and with the undersampling correction of 3.5.4.1. SEQ-k builds k objects by SAH first and then AV-S view cells (3.4) until the same memory budget. Memory is \
eq. 3.3: 40 bytes per view cell and per object, 4 per PVS entry. Every state is judged with separate evaluation samples; the table reports each method's last state within \
the budget.</p>\n",
    );
    for &(scene, samples, eval_samples, memory_mb) in &plan.runs {
        let s = scenes::load(scene, plan.scale, 1)?;
        let budget = (memory_mb * (1u64 << 20) as f64) as u64;
        let setup = SubdivideSetup {
            checkpoints: plan.checkpoints,
            ..SubdivideSetup::new(&s, samples, eval_samples, budget, model)
        };
        let sub = format!("subdivide_{scene}");
        let dir = OutDir::create(&out.root().join(&sub), true)?;
        let bar = progress(0, &format!("subdivide {scene}"));
        let r = run(&setup, &|step| bar.set_message(step.to_string()))?;
        bar.finish_and_clear();
        write_outputs(&dir, &setup, &r)?;
        let names: Vec<String> = setup.methods.iter().map(|m| m.name()).collect();
        let command = format!(
            "vislab subdivide --scene {scene} --scale {} --samples {samples} --eval-samples {eval_samples} --memory-mb {memory_mb} --methods {} --checkpoints {} --out DIR",
            plan.scale.name(),
            names.join(","),
            plan.checkpoints
        );
        let _ = writeln!(
            html,
            "<h3>{scene}</h3>\n<p><code>{command}</code> — raw data: <a href=\"{sub}/summary.json\">summary.json</a>, <a href=\"{sub}/curves.csv\">curves.csv</a>, \
<a href=\"{sub}/table.md\">table.md</a>, <a href=\"{sub}/viewcells_int.txt\">viewcells_int.txt</a> (INT's cells for <code>vislab cull --pvs</code>). Sampling {:.1} s.</p>",
            r.sampling_s
        );
        html += &markdown_table(&table(&setup, &r));
        let cost = |m: Method| r.methods.iter().find(|x| x.method == m).map(|x| x.result().eval.render_cost);
        let int = cost(Method::Int).unwrap_or(f64::NAN);
        let best_seq =
            setup.methods.iter().filter(|m| **m != Method::Int).filter_map(|&m| cost(m)).fold(f64::NAN, f64::min);
        let build = |m: Method| r.methods.iter().find(|x| x.method == m).map_or(f64::NAN, |x| x.build_s);
        let seq_build = setup.methods.iter().filter(|m| **m != Method::Int).map(|&m| build(m)).fold(f64::NAN, f64::max);
        let claims = [
            (
                "INT has a lower render cost than the best SEQ at the same memory (16–68% and 32–153% speedups)",
                format!("INT / best SEQ = {:.3}", int / best_seq),
                int < best_seq,
            ),
            (
                "vislab's own target (not the thesis's): INT ≤ 0.85 × the best SEQ",
                format!("{:.3}", int / best_seq),
                int <= 0.85 * best_seq,
            ),
            (
                "INT needs several times the construction time of SEQ",
                format!("{:.1} s vs {:.1} s", build(Method::Int), seq_build),
                build(Method::Int) > seq_build,
            ),
        ];
        html += &crate::report::claims_table(&claims);
        let figures = [
            ("render_cost_memory.svg", "Expected render cost against memory along each construction, measured with the evaluation samples (fig. 3.17 centre/bottom)."),
            ("cells_per_object.svg", "View cells per object as the subdivision proceeds (fig. 3.18 left). In the thesis SEQ's ratio grows monotonically while INT's adapts to the scene, falling and then rising again; compare the shapes here (the README's subdivision section discusses them)."),
            ("histogram.svg", "How the view space volume spreads over cell render costs at the budget (fig. 3.18 right): more volume at low cost is better."),
            ("cut_int.png", "A horizontal cut 1.7 m above the view space floor through INT's view cells, blue (cheap) to yellow (expensive), boundaries black (fig. 3.19)."),
            ("objects_int.png", "INT's objects in colour from the first walkthrough's first camera: look where the object partition is fine and where coarse (fig. 3.19)."),
        ];
        for (file, caption) in figures {
            let _ = writeln!(html, "<figure><img src=\"{sub}/{file}\" alt=\"{file}\" width=\"520\"><figcaption>{caption}<br><code>{command}</code></figcaption></figure>");
        }
    }
    Ok(html)
}

/// A pipe table as HTML (the caption line first).
fn markdown_table(md: &str) -> String {
    let mut lines = md.lines().filter(|l| !l.trim().is_empty());
    let mut html = lines.next().map(|c| format!("<p>{c}</p>\n<table>")).unwrap_or_else(|| "<table>".into());
    for (i, line) in lines.filter(|l| !l.starts_with("|---")).enumerate() {
        let tag = if i == 0 { "th" } else { "td" };
        let cells: String = line.trim_matches('|').split('|').map(|c| format!("<{tag}>{}</{tag}>", c.trim())).collect();
        let _ = write!(html, "<tr>{cells}</tr>");
    }
    html + "</table>\n"
}
