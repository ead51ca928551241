//! The depth-aware separable blur of the non-temporal SSAO baselines (a cross-bilateral
//! filter applied in x then y, as SSAO implementations do although it is not separable).

use crate::gbuffer::GBuffer;
use rayon::prelude::*;

/// Blur strength: the weak and strong blurs of fig. 5.11.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Blur {
    None,
    /// 5 taps per pass.
    Weak,
    /// 13 taps per pass.
    Strong,
}

impl Blur {
    pub fn name(self) -> &'static str {
        match self {
            Blur::None => "none",
            Blur::Weak => "weak",
            Blur::Strong => "strong",
        }
    }

    pub fn parse(s: &str) -> Option<Blur> {
        [Blur::None, Blur::Weak, Blur::Strong].into_iter().find(|b| b.name() == s)
    }

    /// Half width of the kernel in pixels.
    pub fn radius(self) -> i32 {
        match self {
            Blur::None => 0,
            Blur::Weak => 2,
            Blur::Strong => 6,
        }
    }

    /// Blurs `ao` in place; returns the taps read.
    pub fn apply(self, g: &GBuffer, ao: &mut [f32]) -> u64 {
        let r = self.radius();
        if r == 0 {
            return 0;
        }
        let horizontal = pass(g, ao, r, 1, 0);
        let vertical = pass(g, &horizontal, r, 0, 1);
        ao.copy_from_slice(&vertical);
        g.valid.iter().filter(|&&v| v).count() as u64 * 2 * (2 * r as u64 + 1)
    }
}

/// Relative depth difference at which a neighbour's weight halves.
const DEPTH_SIGMA: f32 = 0.02;

/// One 1D pass along (dx, dy): Gaussian in pixels times a relative-depth similarity.
fn pass(g: &GBuffer, src: &[f32], r: i32, dx: i32, dy: i32) -> Vec<f32> {
    let (w, h) = (g.width as i32, g.height as i32);
    let sigma = r as f32 * 0.5 + 0.5;
    let spatial: Vec<f32> = (-r..=r).map(|t| libm::expf(-(t * t) as f32 / (2.0 * sigma * sigma))).collect();
    let mut out = vec![1.0; src.len()];
    out.par_chunks_mut(w as usize).enumerate().for_each(|(y, row)| {
        let y = y as i32;
        for x in 0..w {
            let i = (y * w + x) as usize;
            if !g.valid[i] {
                continue;
            }
            let (d, inv) = (g.depth[i], 1.0 / (g.depth[i] * DEPTH_SIGMA));
            let (mut sum, mut weight) = (0.0, 0.0);
            for (t, &ws) in (-r..=r).zip(&spatial) {
                let (qx, qy) = ((x + t * dx).clamp(0, w - 1), (y + t * dy).clamp(0, h - 1));
                let q = (qy * w + qx) as usize;
                if !g.valid[q] {
                    continue;
                }
                let rel = (g.depth[q] - d) * inv;
                // A rational falloff: as edge-stopping as a Gaussian here, without exp.
                let wt = ws / (1.0 + rel * rel);
                sum += wt * src[q];
                weight += wt;
            }
            row[x as usize] = sum / weight;
        }
    });
    out
}
