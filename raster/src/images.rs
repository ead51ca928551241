//! Images of a frame: PNG for colour, object ids and scalar maps; EXR (ZIP-compressed,
//! lossless) for depth, normals, motion and other f32 channels.

use crate::rasterizer::{Frame, NO_OBJECT};
use crate::scene::Material;
use exr::prelude::*;
use glam::Vec3;
use std::path::Path;

/// Direction toward the light of the simple shaded colour.
pub const LIGHT: Vec3 = Vec3::new(0.4, 0.8, 0.3);
/// Ambient share of the shaded colour (the part ambient occlusion modulates).
pub const AMBIENT: f32 = 0.35;
const SKY: [u8; 3] = [170, 195, 225];

/// Lambert plus ambient, `albedo · (ambient·ao + (1 − ambient)·max(0, n·l))`, per pixel;
/// `ao` (1 = unoccluded) may be empty.
pub fn shade(frame: &Frame, materials: &[Material], ao: &[f32]) -> Vec<[u8; 3]> {
    let l = LIGHT.normalize();
    (0..frame.depth.len())
        .map(|i| {
            if frame.ids.get(i).is_none_or(|&id| id == NO_OBJECT) || frame.normal.is_empty() {
                return SKY;
            }
            let albedo = materials.get(frame.material[i] as usize).map_or(Vec3::splat(0.8), |m| m.albedo);
            let occlusion = ao.get(i).copied().unwrap_or(1.0);
            let c = albedo * (AMBIENT * occlusion + (1.0 - AMBIENT) * frame.normal[i].dot(l).max(0.0));
            c.to_array().map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
        })
        .collect()
}

/// A distinct colour per object id (background black).
pub fn id_colours(ids: &[u32]) -> Vec<[u8; 3]> {
    ids.iter()
        .map(|&id| {
            if id == NO_OBJECT {
                return [0, 0, 0];
            }
            let h = id.wrapping_mul(0x9e37_79b1).rotate_left(13).wrapping_mul(0x85eb_ca6b);
            [(h >> 24) as u8 | 0x20, (h >> 16) as u8 | 0x20, (h >> 8) as u8 | 0x20]
        })
        .collect()
}

/// Writes an RGB8 PNG.
pub fn write_png(path: &Path, width: u32, height: u32, pixels: &[[u8; 3]]) -> std::result::Result<(), String> {
    let raw: Vec<u8> = pixels.iter().flatten().copied().collect();
    image::save_buffer(path, &raw, width, height, image::ExtendedColorType::Rgb8).map_err(|e| e.to_string())
}

/// Writes named f32 channels (row-major, `width · height` each) as one EXR layer.
pub fn write_exr(
    path: &Path,
    width: u32,
    height: u32,
    layer: &str,
    channels: Vec<(&str, Vec<f32>)>,
) -> std::result::Result<(), String> {
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> =
        channels.into_iter().map(|(n, v)| AnyChannel::new(n, FlatSamples::F32(v))).collect();
    let layer = Layer::new(
        (width as usize, height as usize),
        LayerAttributes::named(layer),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(list),
    );
    Image::from_layer(layer).write().to_file(path).map_err(|e| e.to_string())
}

/// An EXR layer read back: width, height and named f32 channels.
pub type ExrChannels = (u32, u32, Vec<(String, Vec<f32>)>);

/// Reads the f32 channels of the first layer of an EXR file, with its size.
pub fn read_exr(path: &Path) -> std::result::Result<ExrChannels, String> {
    let image = read_first_flat_layer_from_file(path).map_err(|e| e.to_string())?;
    let size = image.layer_data.size;
    let channels = image
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect();
    Ok((size.0 as u32, size.1 as u32, channels))
}

/// Writes the frame's depth as `depth.exr` (channel `Z`) and, with a G-buffer,
/// `gbuffer.exr` (linear depth, normal, motion, material and object id).
pub fn write_frame_exr(dir: &Path, frame: &Frame) -> std::result::Result<(), String> {
    let (w, h) = (frame.width, frame.height);
    write_exr(&dir.join("depth.exr"), w, h, "depth", vec![("Z", frame.depth.clone())])?;
    if frame.normal.is_empty() {
        return Ok(());
    }
    let comp = |v: &[Vec3], k: usize| v.iter().map(|x| x[k]).collect::<Vec<f32>>();
    let channels = vec![
        ("depth.linear", frame.linear_depth.iter().map(|&d| if d.is_finite() { d } else { f32::MAX }).collect()),
        ("normal.X", comp(&frame.normal, 0)),
        ("normal.Y", comp(&frame.normal, 1)),
        ("normal.Z", comp(&frame.normal, 2)),
        ("motion.X", comp(&frame.motion, 0)),
        ("motion.Y", comp(&frame.motion, 1)),
        ("motion.Z", comp(&frame.motion, 2)),
        ("material", frame.material.iter().map(|&m| m as f32).collect()),
        ("object", frame.ids.iter().map(|&i| if i == NO_OBJECT { -1.0 } else { i as f32 }).collect()),
    ];
    write_exr(&dir.join("gbuffer.exr"), w, h, "gbuffer", channels)
}
