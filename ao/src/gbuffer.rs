//! The screen-space view of a frame that every AO method reads: per pixel the view-space
//! position and normal reconstructed from eye-linear depth (thesis 5.2.2), and the 3D
//! motion vector rotated into the current view.

use glam::{Mat4, Vec3};
use vislab_raster::Frame;

/// A frame's G-buffer in view space (camera at the origin looking down −z).
#[derive(Clone, Debug)]
pub struct GBuffer {
    pub width: u32,
    pub height: u32,
    pub view: Mat4,
    pub inv_view: Mat4,
    pub projection: Mat4,
    /// View-space position; `z` is −(eye-linear depth). Background pixels are not `valid`.
    pub position: Vec<Vec3>,
    pub normal: Vec<Vec3>,
    /// `p_old − p_new` of the surface point, rotated into this frame's view space.
    pub motion: Vec<Vec3>,
    pub valid: Vec<bool>,
    /// Eye-linear depth per pixel, infinite for background: the buffer samples read.
    pub depth: Vec<f32>,
    /// 1 / depth (0 for background): the depth tests of reprojection multiply by it.
    pub inv_depth: Vec<f32>,
    /// Nonzero motion (a compact mask, so static neighbourhoods skip eq. 5.9's reads).
    pub moving: Vec<bool>,
    /// Pixels per view-space unit at depth 1, vertically: `P₁₁ · h / 2`.
    pub focal: f32,
}

impl GBuffer {
    /// Builds the view-space G-buffer of `frame` rendered with `view` and `projection`;
    /// `frame` must carry the full G-buffer channels.
    pub fn new(frame: &Frame, view: Mat4, projection: Mat4) -> Result<GBuffer, String> {
        let n = (frame.width * frame.height) as usize;
        if frame.linear_depth.len() != n || frame.normal.len() != n || frame.motion.len() != n {
            return Err("the frame has no G-buffer channels (render with Channels { gbuffer: true, .. })".into());
        }
        let (w, h) = (frame.width as f32, frame.height as f32);
        let (sx, sy) = (projection.x_axis.x, projection.y_axis.y);
        let mut g = GBuffer::background(frame.width, frame.height, view, projection);
        for i in 0..n {
            let d = frame.linear_depth[i];
            if !d.is_finite() || d <= 0.0 {
                continue;
            }
            let (x, y) = ((i as u32 % frame.width) as f32 + 0.5, (i as u32 / frame.width) as f32 + 0.5);
            let ndc = (2.0 * x / w - 1.0, 1.0 - 2.0 * y / h);
            g.position[i] = Vec3::new(ndc.0 * d / sx, ndc.1 * d / sy, -d);
            // Face the camera: AO integrates over the visible side's hemisphere.
            let n = view.transform_vector3(frame.normal[i]).normalize_or_zero();
            g.normal[i] = if n.dot(g.position[i]) > 0.0 { -n } else { n };
            g.motion[i] = view.transform_vector3(frame.motion[i]);
            g.valid[i] = true;
            g.depth[i] = d;
            g.inv_depth[i] = 1.0 / d;
            g.moving[i] = g.motion[i] != Vec3::ZERO;
        }
        Ok(g)
    }

    /// A `width` × `height` G-buffer that shows only background.
    pub fn background(width: u32, height: u32, view: Mat4, projection: Mat4) -> GBuffer {
        let n = (width * height) as usize;
        GBuffer {
            width,
            height,
            view,
            inv_view: view.inverse(),
            projection,
            position: vec![Vec3::ZERO; n],
            normal: vec![Vec3::ZERO; n],
            motion: vec![Vec3::ZERO; n],
            valid: vec![false; n],
            depth: vec![f32::INFINITY; n],
            moving: vec![false; n],
            inv_depth: vec![0.0; n],
            focal: projection.y_axis.y * height as f32 * 0.5,
        }
    }

    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// The continuous pixel coordinates of a view-space point in front of the camera.
    #[inline]
    pub fn project(&self, v: Vec3) -> (f32, f32) {
        let inv = 1.0 / -v.z;
        let (sx, sy) = (self.projection.x_axis.x, self.projection.y_axis.y);
        let x = (v.x * sx * inv * 0.5 + 0.5) * self.width as f32;
        let y = (0.5 - v.y * sy * inv * 0.5) * self.height as f32;
        (x, y)
    }

    /// The pixel under continuous coordinates, clamped to the edge (thesis 5.2.6).
    #[inline]
    pub fn pixel_clamped(&self, x: f32, y: f32) -> usize {
        let px = (x.max(0.0) as u32).min(self.width - 1);
        let py = (y.max(0.0) as u32).min(self.height - 1);
        (py * self.width + px) as usize
    }

    /// Screen-space radius in pixels of a world (view) radius `r` at eye depth `d`.
    #[inline]
    pub fn pixels_for(&self, r: f32, d: f32) -> f32 {
        r * self.focal / d
    }

    /// World-space position of pixel `i`.
    pub fn world(&self, i: usize) -> Vec3 {
        self.inv_view.transform_point3(self.position[i])
    }
}
