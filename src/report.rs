//! `vislab report`: runs the default experiments and writes one self-contained HTML
//! page. At this stage it holds the scene table and the distribution of object sizes;
//! the experiment sections join it as they land.

use crate::charts::{self, Chart};
use crate::error::Result;
use crate::experiment::{progress, OutDir};
use crate::scenes::{self, Scale};
use std::fmt::Write as _;
use vislab_culling::HierarchyParams;

pub fn run(out: &OutDir, quick: bool) -> Result<()> {
    let scale = if quick { Scale::Tiny } else { Scale::Default };
    let bar = progress(scenes::SCENES.len() as u64, "generating scenes");
    let mut rows = String::new();
    let mut csv_rows = Vec::new();
    let mut figures = String::new();
    for (name, about) in scenes::SCENES {
        let s = scenes::load(name, scale, 1)?;
        let h = crate::build_hierarchy(&s.scene, 0, HierarchyParams::default());
        let (tris, objects) = (s.scene.triangle_count(), s.scene.objects.len());
        let leaves = h.leaves().count();
        let _ = writeln!(rows, "<tr><td>{name}</td><td>{tris}</td><td>{objects}</td><td>{}</td><td>{leaves}</td><td>{}</td><td>{about}</td></tr>",
            h.nodes.len(), s.paths.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", "));
        csv_rows.push(vec![
            name.to_string(),
            tris.to_string(),
            objects.to_string(),
            h.nodes.len().to_string(),
            leaves.to_string(),
        ]);
        let sizes: Vec<f64> = s.scene.objects.iter().map(|o| (o.mesh.triangle_count() as f64).log10()).collect();
        let chart = format!("{name}_object_sizes");
        charts::save(
            out,
            &chart,
            &Chart::Histogram {
                title: format!("{name}: triangles per object"),
                x_label: "log10(triangles per object)".into(),
                values: sizes,
                bins: 30,
            },
        )?;
        let _ = writeln!(figures, "<figure><img src=\"{chart}.svg\" alt=\"{name} object sizes\" width=\"640\"><figcaption>{name}: how the triangles are spread over objects (the unit of culling). <code>vislab report{}</code></figcaption></figure>", if quick { " --quick" } else { "" });
        bar.inc(1);
    }
    bar.finish_and_clear();
    out.write_csv("scenes.csv", &["scene", "triangles", "objects", "bvh_nodes", "leaves"], &csv_rows)?;
    let html = format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>vislab report</title>\n<style>body{{font-family:sans-serif;max-width:1000px;margin:2em auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:4px 8px;text-align:right}}td:last-child,td:first-child{{text-align:left}}</style></head><body>\n\
<h1>vislab report</h1>\n<p>Scale: <b>{}</b>. Command: <code>vislab report{}</code>. Raw table: <a href=\"scenes.csv\">scenes.csv</a>.</p>\n\
<h2>Scenes</h2>\n<table><tr><th>scene</th><th>triangles</th><th>objects</th><th>BVH nodes</th><th>leaves</th><th>walkthroughs</th><th>about</th></tr>\n{rows}</table>\n{figures}</body></html>\n",
        scale.name(),
        if quick { " --quick" } else { "" }
    );
    let index = out.write("index.html", html)?;
    println!("report written to {}", index.display());
    Ok(())
}
