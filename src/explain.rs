//! Teaching images of a culling frame: the node classification of thesis fig. 2.16 and
//! 4.2 — the boxes of nodes whose query said hidden (green: the query paid off), said
//! visible (red: wasted), multi-query groups in their own colours, and leaves drawn
//! without a query (blue) — over a dimmed render of the frame.

use crate::error::{Error, Result};
use crate::experiment::OutDir;
use glam::Mat4;
use vislab_culling::{FrameReport, ObjectHierarchy};
use vislab_raster::aabb::BOX_TRIANGLES;
use vislab_raster::{images, Camera, Channels, Mesh, Rasterizer, NO_OBJECT};

/// The colour of each kind of node.
const HIDDEN: [u8; 3] = [40, 200, 60];
const WASTED: [u8; 3] = [220, 40, 40];
const UNQUERIED: [u8; 3] = [60, 90, 230];

fn box_mesh(b: &vislab_raster::Aabb) -> Mesh {
    let c = b.corners();
    Mesh { positions: c.to_vec(), triangles: BOX_TRIANGLES.iter().map(|t| t.map(|i| i as u32)).collect() }
}

/// Writes `name.png`: the classification of `report`'s frame. With `groups`, each
/// multi-query gets its own colour instead (thesis fig. 4.2 right).
#[allow(clippy::too_many_arguments)]
pub fn classification(
    out: &OutDir,
    name: &str,
    h: &ObjectHierarchy,
    report: &FrameReport,
    background: &[[u8; 3]],
    camera: &Camera,
    width: u32,
    height: u32,
    groups: bool,
) -> Result<()> {
    // Queried boxes are drawn in their own pass and composited over the unqueried
    // leaves, so large near leaves do not hide the queries behind them.
    let pass = |boxes: &[(vislab_raster::Aabb, [u8; 3])]| {
        let mut r = Rasterizer::new(width, height, Channels { ids: true, gbuffer: false });
        r.begin_frame(camera.view(), camera.projection(width as f32 / height as f32));
        for (k, (b, _)) in boxes.iter().enumerate() {
            r.draw(&box_mesh(b), &Mat4::IDENTITY, None, k as u32, 0, true);
        }
        r.frame().ids
    };
    let queried: std::collections::HashSet<u32> = report.queries.iter().flat_map(|q| q.nodes.iter().copied()).collect();
    let mut query_boxes = vec![];
    for (k, q) in report.queries.iter().enumerate() {
        if groups && q.nodes.len() < 2 {
            continue;
        }
        let colour = if groups {
            let c = images::id_colours(&[k as u32 + 7])[0];
            [c[0].max(60), c[1].max(60), c[2].max(60)]
        } else if q.visible {
            WASTED
        } else {
            HIDDEN
        };
        query_boxes.extend(q.nodes.iter().map(|&n| (h.node(n).bounds, colour)));
    }
    let plain: Vec<_> = if groups {
        vec![]
    } else {
        report.rendered_leaves.iter().filter(|l| !queried.contains(l)).map(|&l| (h.node(l).bounds, UNQUERIED)).collect()
    };
    let (top, bottom) = (pass(&query_boxes), pass(&plain));
    let pixels: Vec<[u8; 3]> = (0..background.len())
        .map(|i| {
            let dim = background[i].map(|v| v / 3);
            let c = if top[i] != NO_OBJECT {
                query_boxes[top[i] as usize].1
            } else if bottom[i] != NO_OBJECT {
                plain[bottom[i] as usize].1
            } else {
                return dim;
            };
            std::array::from_fn(|k| ((c[k] as u16 * 2 + dim[k] as u16) / 3) as u8)
        })
        .collect();
    let p = out.path(&format!("{name}.png"))?;
    images::write_png(&p, width, height, &pixels).map_err(|e| Error::new(p.display().to_string(), e))
}

/// `vislab explain VIEW`: writes the view's images and `captions.txt`, and prints the
/// captions.
pub fn write_view(out: &OutDir, setup: &crate::cull::Setup<'_>, view: &str, frame: u32) -> Result<()> {
    use crate::cull::{trace_algorithm, Algorithm};
    let mut captions = String::new();
    if view == "classification" {
        let mut reports = vec![];
        let names: Vec<String> = ["chc", "chcpp"].iter().map(|s| s.to_string()).collect();
        for n in &names {
            reports.push(trace_algorithm(setup, &Algorithm::named(n)?, frame)?.2);
        }
        crate::cull_studies::classification_images(out, setup, &names, &reports, frame)?;
        captions += "classification_chc.png, classification_chcpp.png: boxes whose query said hidden are green, said visible (wasted) red, leaves drawn unqueried blue.\n\
Compare how many queries each algorithm spends, and where: CHC queries every hidden node, CHC++ covers hidden regions with few multi-queries.\n\
multiqueries_chcpp.png: one colour per CHC++ multi-query.\nEach colour is one occlusion query over many previously invisible nodes (thesis fig. 4.2 right).\n";
    } else {
        for n in Algorithm::NAMES {
            let (stats, timeline, _) = trace_algorithm(setup, &Algorithm::named(n)?, frame)?;
            crate::gantt::save(
                out,
                &format!("timeline_{n}"),
                &format!("{} frame {frame}, {n}: {:.2} ms", setup.path.name, stats.frame_ms),
                &timeline,
            )?;
            out.write(&format!("trace_{n}.json"), timeline.to_chrome_trace())?;
        }
        captions += "timeline_<algorithm>.png: the frame's CPU (top) and GPU (bottom) work in simulated time; red is the CPU stalled on a query, grey the GPU starved.\n\
Compare stop-and-wait's stalls, CHC's state changes (violet) between queries and draws, and CHC++'s few batches; trace_<algorithm>.json opens in Perfetto.\n";
    }
    out.write("captions.txt", &captions)?;
    crate::say!("{captions}wrote {} to {}", view, out.root().display());
    Ok(())
}
