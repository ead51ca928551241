//! Half-resolution AO (thesis 5.3): the AO pass runs on every second pixel of the G-buffer
//! and is upsampled with the same world-space weighting as the spatial filter.

use crate::gbuffer::GBuffer;
use rayon::prelude::*;

/// The G-buffer of every second pixel in x and y (the top-left pixel of each 2×2 block).
pub fn half(g: &GBuffer) -> GBuffer {
    let (w, h) = (g.width.div_ceil(2), g.height.div_ceil(2));
    let pick = |x: u32, y: u32| (2 * y * g.width + 2 * x) as usize;
    let index: Vec<usize> = (0..h).flat_map(|y| (0..w).map(move |x| pick(x, y))).collect();
    GBuffer {
        width: w,
        height: h,
        view: g.view,
        inv_view: g.inv_view,
        projection: g.projection,
        position: index.iter().map(|&i| g.position[i]).collect(),
        normal: index.iter().map(|&i| g.normal[i]).collect(),
        motion: index.iter().map(|&i| g.motion[i]).collect(),
        valid: index.iter().map(|&i| g.valid[i]).collect(),
        depth: index.iter().map(|&i| g.depth[i]).collect(),
        moving: index.iter().map(|&i| g.moving[i]).collect(),
        inv_depth: index.iter().map(|&i| g.inv_depth[i]).collect(),
        focal: g.focal * 0.5,
    }
}

/// Upsamples half-resolution `ao` (of `low = half(full)`) to `full`: the 2×2 nearest low
/// pixels, weighted bilinearly and by a Gaussian of world-space distance with σ `sigma`.
pub fn upsample(ao: &[f32], low: &GBuffer, full: &GBuffer, sigma: f32) -> Vec<f32> {
    let inv = 1.0 / (2.0 * sigma * sigma);
    let (lw, lh) = (low.width as i32, low.height as i32);
    let mut out = vec![1.0f32; full.len()];
    out.par_chunks_mut(full.width as usize).enumerate().for_each(|(y, row)| {
        for (x, o) in row.iter_mut().enumerate() {
            let i = y * full.width as usize + x;
            if !full.valid[i] {
                continue;
            }
            // Low pixel j covers full pixels 2j and 2j+1; its sample sits at 2j.
            let (fx, fy) = (x as f32 * 0.5, y as f32 * 0.5);
            let (x0, y0) = (fx.floor() as i32, fy.floor() as i32);
            let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
            let (mut sum, mut norm, mut nearest) = (0.0, 0.0, (f32::INFINITY, 1.0));
            for (dx, dy, bw) in
                [(0, 0, (1.0 - tx) * (1.0 - ty)), (1, 0, tx * (1.0 - ty)), (0, 1, (1.0 - tx) * ty), (1, 1, tx * ty)]
            {
                let (qx, qy) = ((x0 + dx).min(lw - 1), (y0 + dy).min(lh - 1));
                let q = (qy * lw + qx) as usize;
                if !low.valid[q] {
                    continue;
                }
                let d2 = (low.position[q] - full.position[i]).length_squared();
                if d2 < nearest.0 {
                    nearest = (d2, ao[q]);
                }
                let wt = bw * libm::expf(-d2 * inv);
                sum += wt * ao[q];
                norm += wt;
            }
            *o = if norm > 1e-6 { sum / norm } else { nearest.1 };
        }
    });
    out
}

/// Per-pixel data of `low = half(full)` at full resolution, each pixel taking its 2×2
/// block's (for maps that do not interpolate, such as TSSAO's ages and invalidations).
pub fn nearest<T: Copy>(v: &[T], low: &GBuffer, full: &GBuffer) -> Vec<T> {
    let lw = low.width as usize;
    (0..full.len()).map(|i| v[(i / full.width as usize / 2) * lw + i % full.width as usize / 2]).collect()
}
