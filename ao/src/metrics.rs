//! Per-frame quality measures of issue 6: RMSE and SSIM against a reference, temporal
//! flicker on pixels static in world space, and the ghosting left after disocclusions.

use crate::gbuffer::GBuffer;
use crate::reproject::{nearest_same_surface, view_to_previous};

/// Relative depth tolerance used to follow a pixel into the previous frame.
pub const FOLLOW_EPSILON: f32 = 0.02;

/// Root-mean-square difference over the covered pixels of `g`.
pub fn rmse(a: &[f32], b: &[f32], g: &GBuffer) -> f64 {
    let (mut sum, mut n) = (0.0f64, 0u64);
    for i in (0..a.len()).filter(|&i| g.valid[i]) {
        let d = (a[i] - b[i]) as f64;
        sum += d * d;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (sum / n as f64).sqrt()
    }
}

/// Window half-width of SSIM (7×7 windows, every pixel a centre).
const SSIM_RADIUS: i64 = 3;

/// Mean SSIM (Wang et al. 2004, C₁ = 0.01², C₂ = 0.03², unit dynamic range) over 7×7
/// windows around every pixel, clamped at the edges; computed with summed-area tables.
pub fn ssim(a: &[f32], b: &[f32], width: u32, height: u32) -> f64 {
    let (w, h) = (width as usize, height as usize);
    let table = |f: &dyn Fn(usize) -> f64| {
        let mut s = vec![0.0f64; (w + 1) * (h + 1)];
        for y in 0..h {
            let mut row = 0.0;
            for x in 0..w {
                row += f(y * w + x);
                s[(y + 1) * (w + 1) + x + 1] = s[y * (w + 1) + x + 1] + row;
            }
        }
        s
    };
    let sa = table(&|i| a[i] as f64);
    let sb = table(&|i| b[i] as f64);
    let saa = table(&|i| (a[i] as f64).powi(2));
    let sbb = table(&|i| (b[i] as f64).powi(2));
    let sab = table(&|i| a[i] as f64 * b[i] as f64);
    let (c1, c2) = (1e-4, 9e-4);
    let mut total = 0.0;
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let (x0, x1) = ((x - SSIM_RADIUS).max(0) as usize, (x + SSIM_RADIUS + 1).min(w as i64) as usize);
            let (y0, y1) = ((y - SSIM_RADIUS).max(0) as usize, (y + SSIM_RADIUS + 1).min(h as i64) as usize);
            let n = ((x1 - x0) * (y1 - y0)) as f64;
            let area =
                |s: &[f64]| s[y1 * (w + 1) + x1] - s[y0 * (w + 1) + x1] - s[y1 * (w + 1) + x0] + s[y0 * (w + 1) + x0];
            let (ma, mb) = (area(&sa) / n, area(&sb) / n);
            let va = (area(&saa) / n - ma * ma).max(0.0);
            let vb = (area(&sbb) / n - mb * mb).max(0.0);
            let cov = area(&sab) / n - ma * mb;
            total += ((2.0 * ma * mb + c1) * (2.0 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
        }
    }
    total / (w * h) as f64
}

/// Mean |AO_t(p) − AO_{t−1}(p_old)| over pixels that are static in world space (no
/// motion) and were visible in the previous frame: change there is flicker, not content.
pub fn flicker(previous: &GBuffer, previous_ao: &[f32], current: &GBuffer, ao: &[f32]) -> f64 {
    let m = view_to_previous(previous, current);
    let (mut sum, mut n) = (0.0f64, 0u64);
    for p in (0..current.len()).filter(|&p| current.valid[p] && current.motion[p] == glam::Vec3::ZERO) {
        if let Some(q) = nearest_same_surface(previous, current, &m, p, FOLLOW_EPSILON) {
            sum += (ao[p] - previous_ao[q]).abs() as f64;
            n += 1;
        }
    }
    if n == 0 {
        0.0
    } else {
        sum / n as f64
    }
}

/// RMS change of an AO image on static surface points between two frames: each pixel
/// of `current` without motion against the pixel of `previous` it reprojects to.
pub fn static_change(previous: &GBuffer, previous_ao: &[f32], current: &GBuffer, ao: &[f32]) -> f64 {
    let m = view_to_previous(previous, current);
    let (mut sum, mut n) = (0.0f64, 0u64);
    for p in (0..current.len()).filter(|&p| current.valid[p] && !current.moving[p]) {
        if let Some(q) = nearest_same_surface(previous, current, &m, p, FOLLOW_EPSILON) {
            sum += ((ao[p] - previous_ao[q]) as f64).powi(2);
            n += 1;
        }
    }
    if n == 0 {
        0.0
    } else {
        (sum / n as f64).sqrt()
    }
}

/// Frames since each pixel was disoccluded (method independent: the G-buffers alone say
/// which surface points are new on screen); 0 on the first frame and for background.
pub fn disocclusion_age(previous: Option<(&GBuffer, &[u32])>, current: &GBuffer) -> Vec<u32> {
    let Some((prev, age)) = previous else {
        return vec![0; current.len()];
    };
    let m = view_to_previous(prev, current);
    (0..current.len())
        .map(|p| {
            if !current.valid[p] {
                return 0;
            }
            nearest_same_surface(prev, current, &m, p, FOLLOW_EPSILON).map_or(0, |q| age[q].saturating_add(1))
        })
        .collect()
}

/// Ages tracked individually; older pixels are pooled as the steady state.
pub const GHOST_AGES: usize = 32;

/// Error against a reference by frames since disocclusion, accumulated over frames.
#[derive(Clone, Debug, Default)]
pub struct Ghosting {
    sum: Vec<f64>,
    count: Vec<u64>,
}

impl Ghosting {
    /// Adds frame `frame` of the walk: |ao − reference| of each covered pixel by its
    /// disocclusion age. A pixel whose age equals `frame` has been on screen since the
    /// first frame, not disoccluded: it counts only once it is as old as the steady state
    /// (below that, such pixels — all the static view, on every reference frame a multiple
    /// of the reference spacing — filled the bins of those ages with easy pixels).
    pub fn add(&mut self, ao: &[f32], reference: &[f32], age: &[u32], frame: u32, g: &GBuffer) {
        if self.sum.is_empty() {
            self.sum = vec![0.0; GHOST_AGES + 1];
            self.count = vec![0; GHOST_AGES + 1];
        }
        let since_start = |p: usize| age[p] == frame && (frame as usize) < GHOST_AGES;
        for p in (0..ao.len()).filter(|&p| g.valid[p] && !since_start(p)) {
            let a = (age[p] as usize).min(GHOST_AGES);
            self.sum[a] += (ao[p] - reference[p]).abs() as f64;
            self.count[a] += 1;
        }
    }

    /// Mean error of pixels disoccluded `age` frames ago (`GHOST_AGES`: all older ones).
    pub fn error_at(&self, age: usize) -> Option<f64> {
        let n = *self.count.get(age)?;
        (n > 0).then(|| self.sum[age] / n as f64)
    }

    /// Frames after a disocclusion until the error is within `margin` of the steady-state
    /// error (pixels older than `GHOST_AGES`) at that age and every later one.
    pub fn ghost_frames(&self, margin: f64) -> u32 {
        let Some(steady) = (0..=GHOST_AGES).rev().find_map(|a| self.error_at(a)) else {
            return 0;
        };
        let mut frames = 0;
        for a in 0..GHOST_AGES {
            if self.error_at(a).is_some_and(|e| e > steady + margin) {
                frames = a as u32 + 1;
            }
        }
        frames
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat4;

    #[test]
    fn pixels_on_screen_since_the_first_frame_are_no_disocclusions() {
        let mut g = GBuffer::background(3, 1, Mat4::IDENTITY, Mat4::IDENTITY);
        g.valid = vec![true; 3];
        let (ao, reference) = ([0.5, 0.5, 0.5], [0.5, 0.25, 0.0]);
        let mut ghosting = Ghosting::default();
        // Frame 10: the first pixel was disoccluded 10 frames ago only in appearance (it
        // has been seen since frame 0), the second 3 frames ago.
        ghosting.add(&ao, &reference, &[10, 3, 10], 10, &g);
        assert_eq!(ghosting.error_at(10), None);
        assert_eq!(ghosting.error_at(3), Some(0.25));
        // Frame 40: pixels seen since the start are the steady state now.
        ghosting.add(&ao, &reference, &[40, 12, 40], 40, &g);
        assert_eq!(ghosting.error_at(GHOST_AGES), Some(0.25));
        assert_eq!(ghosting.error_at(12), Some(0.25));
    }
}
