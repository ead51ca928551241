//! What `vislab subdivide` writes: summary.json, curves.csv, table.md (table 3.2), the
//! charts of fig. 3.17–3.18, the pictures of fig. 3.19 and INT's view cell file.

use crate::charts::{self, Chart, Series};
use crate::error::{Error, Result};
use crate::experiment::OutDir;
use crate::subdivide::{CutData, Method, SubdivideRun, SubdivideSetup};
use serde_json::{json, Map};
use vislab_culling::pvs::file::PvsCells;
use vislab_raster::{Camera, Channels, DrawCall, Mesh, Rasterizer};

/// Writes every output of one run.
pub fn write_outputs(out: &OutDir, setup: &SubdivideSetup<'_>, run: &SubdivideRun) -> Result<()> {
    let mut methods = Map::new();
    for m in &run.methods {
        let r = &m.result().eval;
        methods.insert(
            m.method.name(),
            json!({
                "view_cells": r.view_cells,
                "objects": r.objects,
                "memory_bytes": r.memory_bytes,
                "render_cost": r.render_cost,
                "build_s": m.build_s,
            }),
        );
    }
    out.write_json(
        "summary.json",
        &json!({
            "scene": setup.scene.scene.name,
            "samples": setup.samples,
            "memory_budget_bytes": setup.memory_budget,
            "methods": methods,
        }),
    )?;
    let rows: Vec<Vec<String>> = run
        .methods
        .iter()
        .flat_map(|m| {
            m.points.iter().map(|p| {
                vec![
                    m.method.name(),
                    p.eval.view_cells.to_string(),
                    p.eval.objects.to_string(),
                    p.eval.memory_bytes.to_string(),
                    format!("{:.4}", p.eval.render_cost),
                    p.construction.map_or(String::new(), |c| c.0.to_string()),
                    p.construction.map_or(String::new(), |c| format!("{:.4}", c.1)),
                ]
            })
        })
        .collect();
    out.write_csv(
        "curves.csv",
        &[
            "method",
            "view_cells",
            "objects",
            "memory_bytes",
            "render_cost_us",
            "construction_memory_bytes",
            "construction_render_cost_us",
        ],
        &rows,
    )?;
    out.write("table.md", table(setup, run))?;
    charts(out, setup, run)?;
    if let Some(cut) = run.methods.iter().find(|m| m.method == Method::Int).and_then(|m| m.cut.as_ref()) {
        pictures(out, setup, cut)?;
    }
    Ok(())
}

/// Table 3.2: time, memory, view cells, objects, render cost and INT's speedup over each.
pub fn table(setup: &SubdivideSetup<'_>, run: &SubdivideRun) -> String {
    let int = run.methods.iter().find(|m| m.method == Method::Int).map(|m| m.result().eval.render_cost);
    let mut s = format!(
        "{} ({} construction, {} evaluation samples, budget {:.2} MiB)\n\n| method | time (s) | memory (MiB) | view cells | objects | render cost (µs) | speedup of INT |\n|---|---|---|---|---|---|---|\n",
        setup.scene.scene.name,
        setup.samples,
        setup.eval_samples,
        setup.memory_budget as f64 / (1u64 << 20) as f64
    );
    for m in &run.methods {
        let r = &m.result().eval;
        let speedup = match (m.method, int) {
            (Method::Int, _) | (_, None) => "–".to_string(),
            (_, Some(i)) => format!("{:.2}", r.render_cost / i),
        };
        s += &format!(
            "| {} | {:.1} | {:.2} | {} | {} | {:.1} | {} |\n",
            m.method.name(),
            m.build_s,
            r.memory_bytes as f64 / (1u64 << 20) as f64,
            r.view_cells,
            r.objects,
            r.render_cost,
            speedup
        );
    }
    s
}

fn charts(out: &OutDir, setup: &SubdivideSetup<'_>, run: &SubdivideRun) -> Result<()> {
    let name = &setup.scene.scene.name;
    let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
    // The first states (one view cell, or SAH objects alone) cost so much more than the
    // rest that they would flatten the curves: charts start at an eighth of the budget.
    let from = setup.memory_budget / 8;
    let curve = |f: &dyn Fn(&crate::subdivide::Point) -> (f64, f64)| -> Vec<Series> {
        run.methods
            .iter()
            .map(|m| Series {
                label: m.method.name(),
                points: m.points.iter().filter(|p| p.eval.memory_bytes >= from).map(f).collect(),
            })
            .collect()
    };
    charts::save(
        out,
        "render_cost_memory",
        &Chart::Line {
            title: format!("{name}: render cost against memory from 1/8 of the budget, evaluation samples (fig. 3.17)"),
            x_label: "memory (MiB)".into(),
            y_label: "expected render cost (µs)".into(),
            series: curve(&|p| (mib(p.eval.memory_bytes), p.eval.render_cost)),
        },
    )?;
    charts::save(
        out,
        "cells_per_object",
        &Chart::Line {
            title: format!("{name}: view cells per object during the subdivision (fig. 3.18 left)"),
            x_label: "memory (MiB)".into(),
            y_label: "view cells / objects".into(),
            series: curve(&|p| (mib(p.eval.memory_bytes), p.eval.view_cells as f64 / p.eval.objects.max(1) as f64)),
        },
    )?;
    let series = run
        .methods
        .iter()
        .map(|m| (m.method.name(), m.result().eval.cells.iter().map(|&(p, r)| (r, p)).collect()))
        .collect();
    charts::save(
        out,
        "histogram",
        &Chart::WeightedHistogram {
            title: format!("{name}: view space volume by render cost at the budget (fig. 3.18 right)"),
            x_label: "render cost of the view cell (µs)".into(),
            y_label: "share of view space".into(),
            series,
            bins: 30,
        },
    )
}

/// fig. 3.19: a cut through INT's view cells coloured by render cost, and the first
/// walkthrough's first frame with INT's objects in colour; plus INT's view cell file.
fn pictures(out: &OutDir, setup: &SubdivideSetup<'_>, cut: &CutData) -> Result<()> {
    let s = setup.scene;
    let vs = setup.view_space;
    let locate = |p: glam::Vec3| cut.tree.locate(p).map(|n| cut.cell_of_node[n] as usize);
    let cost: Vec<f64> = cut.cells.iter().map(|&(_, r)| r).collect();
    let (w, h, px) = crate::viewcells::cost_cut(&vs, vs.min.y + 1.7, 800, locate, &cost);
    vislab_raster::images::write_png(&out.path("cut_int.png")?, w, h, &px).map_err(|e| Error::new("cut_int.png", e))?;
    let file = PvsCells {
        scene: s.scene.name.clone(),
        hash: s.scene.geometry_hash(),
        boxes: cut.cells.iter().enumerate().map(|(i, &(b, _))| (i as u32, b)).collect(),
        cuts: vec![],
        pvs: cut.pvs_scene_objects.clone(),
    };
    out.write("viewcells_int.txt", file.to_text())?;
    let Some(path) = s.paths.first() else { return Ok(()) };
    let (width, height) = (640, 480);
    let mut r = Rasterizer::new(width, height, Channels { ids: true, gbuffer: false });
    let frame = object_frame(&mut r, s, &path.camera(0), &cut.object_of_triangle);
    let colours = vislab_raster::images::id_colours(&frame);
    vislab_raster::images::write_png(&out.path("objects_int.png")?, width, height, &colours)
        .map_err(|e| Error::new("objects_int.png", e))
}

/// The ids of INT's objects seen by `camera`: the scene's triangles at frame 0 grouped
/// into one mesh per object (in the triangle order of the ray caster).
fn object_frame(r: &mut Rasterizer, s: &crate::scenes::LoadedScene, camera: &Camera, object_of: &[u32]) -> Vec<u32> {
    let objects = object_of.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut meshes = vec![Mesh { positions: vec![], triangles: vec![] }; objects];
    let mut t = 0usize;
    for o in &s.scene.objects {
        let m = o.transform(0);
        for tri in &o.mesh.triangles {
            let Some(corners) = tri.iter().map(|&i| o.mesh.positions.get(i as usize)).collect::<Option<Vec<_>>>()
            else {
                continue;
            };
            if let Some(mesh) = object_of.get(t).and_then(|&id| meshes.get_mut(id as usize)) {
                let base = mesh.positions.len() as u32;
                mesh.positions.extend(corners.iter().map(|&&p| m.transform_point3(p)));
                mesh.triangles.push([base, base + 1, base + 2]);
            }
            t += 1;
        }
    }
    let aspect = r.width() as f32 / r.height() as f32;
    r.begin_frame(camera.view(), camera.projection(aspect));
    let calls: Vec<DrawCall> = meshes
        .iter()
        .enumerate()
        .map(|(id, mesh)| DrawCall {
            mesh,
            model: glam::Mat4::IDENTITY,
            previous: None,
            object: id as u32,
            material: 0,
        })
        .collect();
    r.draw_many(&calls, true);
    r.frame().ids
}
