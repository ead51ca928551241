//! The optional guard band (thesis 5.2.6): render a slightly larger image so the kernel
//! and the reprojection find depth beyond the displayed screen edges, then crop.

use crate::gbuffer::GBuffer;
use glam::Mat4;

/// A margin of pixels on each side of a `width` × `height` screen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GuardBand {
    pub width: u32,
    pub height: u32,
    pub margin_x: u32,
    pub margin_y: u32,
}

impl GuardBand {
    /// A band of `fraction` of the screen size on each side (0.05–0.1 in the thesis).
    pub fn new(width: u32, height: u32, fraction: f32) -> GuardBand {
        let m = |s: u32| (s as f32 * fraction.max(0.0)).round() as u32;
        GuardBand { width, height, margin_x: m(width), margin_y: m(height) }
    }

    /// The size of the enlarged render.
    pub fn outer(&self) -> (u32, u32) {
        (self.width + 2 * self.margin_x, self.height + 2 * self.margin_y)
    }

    /// The projection of the enlarged render: the same pixel centres in the inner part.
    pub fn projection(&self, projection: Mat4) -> Mat4 {
        let (ow, oh) = self.outer();
        let mut p = projection;
        p.x_axis.x *= self.width as f32 / ow as f32;
        p.y_axis.y *= self.height as f32 / oh as f32;
        p
    }

    /// The inner `width` × `height` part of an enlarged image.
    pub fn crop<T: Copy>(&self, outer: &[T]) -> Vec<T> {
        let ow = self.outer().0 as usize;
        (0..self.height as usize)
            .flat_map(|y| {
                let start = (y + self.margin_y as usize) * ow + self.margin_x as usize;
                outer[start..start + self.width as usize].iter().copied()
            })
            .collect()
    }
}

impl GuardBand {
    /// The inner part of an enlarged G-buffer, as if rendered with `projection` (the
    /// unenlarged one).
    pub fn crop_gbuffer(&self, g: &GBuffer, projection: Mat4) -> GBuffer {
        GBuffer {
            width: self.width,
            height: self.height,
            view: g.view,
            inv_view: g.inv_view,
            projection,
            position: self.crop(&g.position),
            normal: self.crop(&g.normal),
            motion: self.crop(&g.motion),
            valid: self.crop(&g.valid),
            depth: self.crop(&g.depth),
            moving: self.crop(&g.moving),
            inv_depth: self.crop(&g.inv_depth),
            focal: projection.y_axis.y * self.height as f32 * 0.5,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Vec3, Vec4};

    #[test]
    fn inner_pixel_centres_keep_their_view_rays() {
        let proj = glam::camera::rh::proj::directx::perspective(1.0, 4.0 / 3.0, 0.1, 100.0);
        let band = GuardBand::new(40, 30, 0.1);
        assert_eq!(band.outer(), (48, 36));
        let big = band.projection(proj);
        // A view-space point on the ray through inner pixel (10, 7) lands on outer (14, 10).
        let ndc = |m: &Mat4, v: Vec3| {
            let c = *m * Vec4::new(v.x, v.y, v.z, 1.0);
            (c.x / c.w, c.y / c.w)
        };
        let (sx, sy) = (proj.x_axis.x, proj.y_axis.y);
        let (nx, ny) = (2.0 * 10.5 / 40.0 - 1.0, 1.0 - 2.0 * 7.5 / 30.0);
        let v = Vec3::new(nx * 5.0 / sx, ny * 5.0 / sy, -5.0);
        let (bx, by) = ndc(&big, v);
        assert!(((bx * 0.5 + 0.5) * 48.0 - 14.5).abs() < 1e-4);
        assert!(((0.5 - by * 0.5) * 36.0 - 10.5).abs() < 1e-4);
        let img: Vec<u32> = (0..48 * 36).collect();
        let inner = band.crop(&img);
        assert_eq!(inner.len(), 40 * 30);
        assert_eq!(inner[0], 3 * 48 + 4);
    }
}
