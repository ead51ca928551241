//! Golden images: canonical views of every scene at tiny scale, 320×240, kept in
//! `golden/<scene>/` (depth.exr, color.png, ids.png). Tests compare fresh renders with
//! them under explicit tolerances; `vislab golden --bless` rewrites them — never done
//! automatically.

use crate::error::{Error, Result};
use crate::scenes::{self, Scale};
use std::path::Path;
use vislab_raster::{images, Channels, Frame, Rasterizer};

pub const WIDTH: u32 = 320;
pub const HEIGHT: u32 = 240;

/// Depth may differ by this much (NDC units) ...
pub const DEPTH_TOLERANCE: f32 = 1e-6;
/// ... colour by this much per channel ...
pub const COLOUR_TOLERANCE: u8 = 2;
/// ... on at most this share of pixels (edge pixels on another CPU's float rounding).
pub const MAX_DIFFERING: f64 = 0.001;

/// The canonical views: scene, walkthrough and frame.
pub const VIEWS: [(&str, &str, u32); 5] = [
    ("city", "city/street", 10),
    ("city", "city/rooftop", 24),
    ("powerplant", "powerplant/walk", 12),
    ("office", "office/walk", 6),
    ("cathedral", "cathedral/orbit", 20),
];

/// The folder name of a view.
pub fn view_name(path: &str, frame: u32) -> String {
    format!("{}_{frame}", path.replace('/', "_"))
}

/// Renders one view with the G-buffer, returning the frame and its colour image.
pub fn render_view(scene: &str, path: &str, frame: u32) -> Result<(Frame, Vec<[u8; 3]>)> {
    let s = scenes::load(scene, Scale::Tiny, 1)?;
    let cam = crate::render::camera_at(&s.path(path)?, frame)?;
    let mut r = Rasterizer::new(WIDTH, HEIGHT, Channels { ids: true, gbuffer: true });
    let f = crate::render::render_all(&mut r, &s, &cam, frame);
    let colour = images::shade(&f, &s.scene.materials, &[]);
    Ok((f, colour))
}

/// Writes one view's golden files into `dir`.
pub fn bless(dir: &Path, scene: &str, path: &str, frame: u32) -> Result<()> {
    let (f, colour) = render_view(scene, path, frame)?;
    let out = dir.join(view_name(path, frame));
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
    let fail = |e: String| Error::new(out.display().to_string(), e);
    images::write_exr(&out.join("depth.exr"), WIDTH, HEIGHT, "depth", vec![("Z", f.depth.clone())]).map_err(fail)?;
    images::write_png(&out.join("color.png"), WIDTH, HEIGHT, &colour).map_err(fail)?;
    images::write_png(&out.join("ids.png"), WIDTH, HEIGHT, &images::id_colours(&f.ids)).map_err(fail)
}

/// How a fresh render differs from its golden files.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    pub depth_differing: f64,
    pub colour_differing: f64,
    pub ids_differing: f64,
}

impl Comparison {
    pub fn passes(&self) -> bool {
        self.depth_differing <= MAX_DIFFERING
            && self.colour_differing <= MAX_DIFFERING
            && self.ids_differing <= MAX_DIFFERING
    }
}

/// Compares one view with its golden files in `dir`; writes `diff_*.png` (differing
/// pixels in red) into `diff_dir` when it fails.
pub fn compare(dir: &Path, diff_dir: &Path, scene: &str, path: &str, frame: u32) -> Result<Comparison> {
    let name = view_name(path, frame);
    let gold = dir.join(&name);
    let (f, colour) = render_view(scene, path, frame)?;
    let n = (WIDTH * HEIGHT) as usize;
    let sized = |file: &str, (w, h): (u32, u32)| {
        if (w, h) == (WIDTH, HEIGHT) {
            Ok(())
        } else {
            Err(Error::new(gold.join(file).display().to_string(), format!("{w}x{h}, expected {WIDTH}x{HEIGHT}")))
        }
    };
    let (w, h, channels) = images::read_exr(&gold.join("depth.exr"))
        .map_err(|e| Error::new(gold.join("depth.exr").display().to_string(), e))?;
    sized("depth.exr", (w, h))?;
    let z = channels
        .into_iter()
        .find(|c| c.0 == "Z" && c.1.len() == n)
        .map(|c| c.1)
        .ok_or_else(|| Error::new(gold.join("depth.exr").display().to_string(), "no full Z channel"))?;
    let read_png = |file: &str| -> Result<Vec<[u8; 3]>> {
        let p = gold.join(file);
        let img = image::open(&p).map_err(|e| Error::new(p.display().to_string(), e.to_string()))?.to_rgb8();
        sized(file, img.dimensions())?;
        Ok(img.pixels().map(|p| p.0).collect())
    };
    let (gold_colour, gold_ids) = (read_png("color.png")?, read_png("ids.png")?);
    let ids = images::id_colours(&f.ids);
    let depth_bad: Vec<bool> = (0..n).map(|i| (f.depth[i] - z[i]).abs() > DEPTH_TOLERANCE).collect();
    let colour_bad: Vec<bool> =
        (0..n).map(|i| (0..3).any(|c| colour[i][c].abs_diff(gold_colour[i][c]) > COLOUR_TOLERANCE)).collect();
    let ids_bad: Vec<bool> = (0..n).map(|i| ids[i] != gold_ids[i]).collect();
    let share = |v: &[bool]| v.iter().filter(|&&b| b).count() as f64 / n as f64;
    let c = Comparison {
        depth_differing: share(&depth_bad),
        colour_differing: share(&colour_bad),
        ids_differing: share(&ids_bad),
    };
    if !c.passes() {
        std::fs::create_dir_all(diff_dir).map_err(|e| Error::io(diff_dir, e))?;
        for (kind, bad) in [("depth", &depth_bad), ("color", &colour_bad), ("ids", &ids_bad)] {
            let px: Vec<[u8; 3]> = (0..n)
                .map(|i| if bad[i] { [255, 0, 0] } else { [colour[i][0] / 3, colour[i][1] / 3, colour[i][2] / 3] })
                .collect();
            let p = diff_dir.join(format!("diff_{name}_{kind}.png"));
            images::write_png(&p, WIDTH, HEIGHT, &px).map_err(|e| Error::new(p.display().to_string(), e))?;
        }
    }
    Ok(c)
}
