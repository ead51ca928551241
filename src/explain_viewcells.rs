//! `vislab explain viewcells`: a horizontal cut through AV-M's view cells at the camera's
//! height, coloured by render cost, with the camera's cell in white and the footprints of
//! the objects in its PVS outlined in green (thesis fig. 3.3, 3.6).

use crate::error::{Error, Result};
use crate::experiment::OutDir;
use crate::scenes::LoadedScene;
use crate::viewcells::{cut_image, objects, pvs_cells, run, ViewCellSetup};
use crate::walkthrough::CameraPath;

/// Cells and samples of the teaching view.
const CELLS: usize = 200;
const SAMPLES: u32 = 200_000;

pub fn write(out: &OutDir, s: &LoadedScene, path: &CameraPath, frame: u32) -> Result<()> {
    let profile = crate::profiles::load("gf8800")?;
    let model = crate::viewcells::cost_model(&profile);
    let setup =
        ViewCellSetup { methods: vec!["avm".into()], ..ViewCellSetup::new(s, SAMPLES, 1, CELLS, 4 * CELLS, model) };
    let r = run(&setup, &|_| {})?;
    let eye = path.camera(frame).position;
    let (w, h, px, seen) = picture(s, &setup, &r, CELLS, eye);
    let p = out.path("viewcells.png")?;
    vislab_raster::images::write_png(&p, w, h, &px).map_err(|e| Error::new(p.display().to_string(), e))?;
    let captions = format!(
        "viewcells.png: a cut at the camera's height ({:.1}) through AV-M's {CELLS} view cells from {SAMPLES} samples, blue cheap to yellow expensive; the camera (red cross) is in the white cell, whose PVS of {seen} objects is outlined in green.\n\
Look at how the cells follow streets and walls, and how far the PVS reaches along open lines of sight.\n",
        eye.y
    );
    out.write("captions.txt", &captions)?;
    crate::say!("{captions}wrote viewcells to {}", out.root().display());
    Ok(())
}

/// The cut through AV-M's `count` cells at the height of `eye`, with the cell holding
/// `eye` filled white and its PVS objects' footprints outlined green; returns the image
/// and the PVS size.
pub fn picture(
    s: &LoadedScene,
    setup: &ViewCellSetup<'_>,
    r: &crate::viewcells::ViewCellRun,
    count: usize,
    eye: glam::Vec3,
) -> (u32, u32, Vec<[u8; 3]>, usize) {
    let obj = objects(s);
    let (w, h, mut px) = cut_image(&r.elementary, &r.history, &obj, &setup.model, count, eye.y, 800);
    let cells = pvs_cells(s, &r.elementary, &r.history, count);
    let vs = setup.view_space;
    let e = vs.max - vs.min;
    let to_px = |x: f32, z: f32| (((x - vs.min.x) / e.x * w as f32) as i64, ((z - vs.min.z) / e.z * h as f32) as i64);
    let mut put = |x: i64, y: i64, c: [u8; 3]| {
        if (0..w as i64).contains(&x) && (0..h as i64).contains(&y) {
            px[(y as u32 * w + x as u32) as usize] = c;
        }
    };
    let mut seen = 0;
    if let Some(cell) = cells.cell_at(eye) {
        for (_, b) in cells.boxes.iter().filter(|(c, _)| *c as usize == cell) {
            let ((x0, y0), (x1, y1)) = (to_px(b.min.x, b.min.z), to_px(b.max.x, b.max.z));
            for y in y0..=y1 {
                for x in x0..=x1 {
                    put(x, y, [255, 255, 255]);
                }
            }
        }
        for &o in &cells.pvs[cell] {
            let b = s.scene.objects[o as usize].bounds(0);
            let ((x0, y0), (x1, y1)) = (to_px(b.min.x, b.min.z), to_px(b.max.x, b.max.z));
            for x in x0..=x1 {
                put(x, y0, [0, 230, 0]);
                put(x, y1, [0, 230, 0]);
            }
            for y in y0..=y1 {
                put(x0, y, [0, 230, 0]);
                put(x1, y, [0, 230, 0]);
            }
        }
        seen = cells.pvs[cell].len();
    }
    let (cx, cy) = to_px(eye.x, eye.z);
    for d in -4..=4 {
        put(cx + d, cy, [255, 0, 0]);
        put(cx, cy + d, [255, 0, 0]);
    }
    (w, h, px, seen)
}
