//! The adaptive convergence-aware spatial filter (thesis 5.2.5.1, eq. 5.10–5.11): a
//! separable filter over world-space distances whose taps are weighted by their
//! convergence, and whose support shrinks as the centre pixel converges, switched off
//! above `c_adaptive`.

use crate::gbuffer::GBuffer;
use rayon::prelude::*;

/// The filter's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergenceFilter {
    /// Full support in pixels (9 for the 9×9 of table 5.1).
    pub width: u32,
    pub c_adaptive: f32,
    /// Standard deviation of the Gaussian g over world-space distance.
    pub sigma: f32,
}

impl ConvergenceFilter {
    /// Filters `ao` given per-pixel convergence; returns the image (`ao` itself where
    /// nothing needs filtering) and the taps read.
    pub fn apply(&self, g: &GBuffer, ao: Vec<f32>, conv: &[f32]) -> (Vec<f32>, u64) {
        if self.width < 3
            || self.c_adaptive <= 0.0
            || conv.par_chunks(1 << 14).all(|c| c.iter().all(|&c| c >= self.c_adaptive))
        {
            return (ao, 0);
        }
        let (h, th) = self.pass(g, &ao, conv, 1, 0);
        let (v, tv) = self.pass(g, &h, conv, 0, 1);
        (v, th + tv)
    }

    fn pass(&self, g: &GBuffer, src: &[f32], conv: &[f32], dx: i32, dy: i32) -> (Vec<f32>, u64) {
        let (w, h) = (g.width as i32, g.height as i32);
        let half = (self.width / 2) as f32;
        let inv = 1.0 / (2.0 * self.sigma * self.sigma);
        let mut out = src.to_vec();
        let taps: u64 = out
            .par_chunks_mut(w as usize)
            .enumerate()
            .map(|(y, row)| {
                let mut taps = 0u64;
                for x in 0..w {
                    let i = (y as i32 * w + x) as usize;
                    if conv[i] >= self.c_adaptive {
                        continue;
                    }
                    // eq. 5.11: the support shrinks to nothing at c_adaptive.
                    let s = (self.c_adaptive - conv[i]).max(0.0) / self.c_adaptive;
                    let r = (s * half).round() as i32;
                    if r == 0 || !g.valid[i] {
                        continue;
                    }
                    let p = g.position[i];
                    let (mut sum, mut norm) = (0.0, 0.0);
                    for t in -r..=r {
                        let qx = (x + t * dx).clamp(0, w - 1);
                        let qy = (y as i32 + t * dy).clamp(0, h - 1);
                        let q = (qy * w + qx) as usize;
                        if !g.valid[q] {
                            continue;
                        }
                        // eq. 5.10: g(|p − x|) · conv(x) · AO(x), normalised by k(x, p).
                        let wt = libm::expf(-(g.position[q] - p).length_squared() * inv) * conv[q];
                        sum += wt * src[q];
                        norm += wt;
                    }
                    taps += (2 * r + 1) as u64;
                    if norm > 0.0 {
                        row[x as usize] = sum / norm;
                    }
                }
                taps
            })
            .sum();
        (out, taps)
    }
}
