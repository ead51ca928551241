//! Full renders of a scene frame (no culling): the ground truth of every experiment and
//! what `vislab render` writes.

use crate::error::{Error, Result};
use crate::scenes::LoadedScene;
use crate::walkthrough::CameraPath;
use rayon::prelude::*;
use vislab_raster::{Camera, Channels, DrawCall, Frame, Rasterizer};

/// Checks a resolution before any buffer is allocated, for `copies` frame buffers.
pub fn check_resolution(width: u32, height: u32, channels: Channels, copies: u64, limit: u64) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::new(format!("--width {width} --height {height}"), "width and height must be at least 1"));
    }
    if width > 16384 || height > 16384 {
        return Err(Error::new(format!("--width {width} --height {height}"), "width and height must be at most 16384"));
    }
    let bytes = Rasterizer::buffer_bytes(width, height, channels) * copies.max(1);
    check_memory(format!("--width {width} --height {height}"), &format!("{copies} frame buffer(s)"), bytes, limit)
}

/// Refuses an input (named by `input`) whose buffers (`what`) would take `bytes`, more
/// than `limit` (`--max-memory-mb`).
pub fn check_memory(input: String, what: &str, bytes: u64, limit: u64) -> Result<()> {
    if bytes > limit {
        let (mib, limit) = (bytes >> 20, limit >> 20);
        let problem =
            format!("{what} would take {mib} MiB, over the limit of {limit} MiB (raise it with --max-memory-mb)");
        return Err(Error::new(input, problem));
    }
    Ok(())
}

/// The camera of `path` at `frame`, checked against the path's length.
pub fn camera_at(path: &CameraPath, frame: u32) -> Result<Camera> {
    if frame >= path.frames {
        return Err(Error::new(
            format!("--frame {frame}"),
            format!("path {} has frames 0..{}", path.name, path.frames),
        ));
    }
    Ok(path.camera(frame))
}

/// The full render used as ground truth: every object at `frame` except those wholly
/// outside the frustum (which cannot cover a pixel), so it equals drawing all.
pub fn render_visible_set(
    r: &mut Rasterizer,
    s: &LoadedScene,
    camera: &Camera,
    frame: u32,
    frustum: &vislab_raster::Frustum,
) -> Frame {
    let aspect = r.width() as f32 / r.height() as f32;
    r.begin_frame(camera.view(), camera.projection(aspect));
    let calls: Vec<_> = s
        .scene
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| frustum.classify(&o.bounds(frame)) != vislab_raster::Containment::Outside)
        .map(|(id, o)| draw_call(o, id, frame))
        .collect();
    r.draw_many(&calls, true);
    r.frame()
}

/// Draws every object of the scene at `frame` seen by `camera`.
pub fn render_all(r: &mut Rasterizer, s: &LoadedScene, camera: &Camera, frame: u32) -> Frame {
    let aspect = r.width() as f32 / r.height() as f32;
    r.begin_frame(camera.view(), camera.projection(aspect));
    // In parallel, as the draws' setup: built on one thread, the calls of a city of
    // 12,000 objects were a serial part of the frame.
    let calls: Vec<_> = s.scene.objects.par_iter().enumerate().map(|(id, o)| draw_call(o, id, frame)).collect();
    r.draw_many(&calls, true);
    r.frame()
}

/// The draw call of object `id` at `frame`.
fn draw_call(o: &vislab_raster::Object, id: usize, frame: u32) -> DrawCall<'_> {
    DrawCall {
        mesh: &o.mesh,
        model: o.transform(frame),
        previous: o.is_dynamic().then(|| o.previous_transform(frame)),
        object: id as u32,
        material: o.material,
    }
}

/// Renders every object on a wgpu adapter and writes what it reads back: ids.png and
/// depth.exr (channel `depth`).
pub fn render_wgpu(
    dir: &crate::experiment::OutDir,
    s: &LoadedScene,
    camera: &Camera,
    frame: u32,
    width: u32,
    height: u32,
    adapter: Option<&str>,
) -> Result<()> {
    use vislab_raster::device::Device;
    let mut d = vislab_raster::device::gpu::GpuDevice::new(&s.scene, width, height, adapter)
        .map_err(|e| Error::new("--backend wgpu", e))?;
    d.begin_frame(camera, frame);
    (0..s.scene.objects.len() as u32).for_each(|o| d.draw(o));
    let f = d.read_frame();
    d.end_frame();
    let fail = |e: String| Error::new(dir.root().display().to_string(), e);
    vislab_raster::images::write_png(&dir.path("ids.png")?, width, height, &vislab_raster::images::id_colours(&f.ids))
        .map_err(fail)?;
    vislab_raster::images::write_exr(&dir.path("depth.exr")?, width, height, "wgpu", vec![("depth", f.depth)])
        .map_err(fail)?;
    crate::say!("wrote ids.png and depth.exr from {} to {}", d.adapter, dir.root().display());
    Ok(())
}
