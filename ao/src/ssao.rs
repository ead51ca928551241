//! Plain (non-temporal) SSAO: n samples per pixel per frame with a per-pixel kernel
//! rotation, then an optional depth-aware blur — the baselines of thesis 5.3 and, with
//! many samples and no blur, the converged same-estimator reference.

use crate::blur::Blur;
use crate::estimator::Estimator;
use crate::gbuffer::GBuffer;
use crate::halton::pixel_rotation;
use crate::kernel::{Kernel, Request, Samples};
use rayon::prelude::*;

/// The first sample of converged references: half way through the table, so a reference
/// shares no samples with the methods it judges (they start at 0).
pub const REFERENCE_FIRST: u32 = crate::kernel::TABLE as u32 / 2;

/// An SSAO configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ssao {
    pub estimator: Estimator,
    pub kernel: Kernel,
    /// Depth fetches per pixel.
    pub samples: u32,
    pub blur: Blur,
    /// Index of the first sample in the table (references use their own samples).
    pub first: u32,
}

/// An AO image (1 = unoccluded, background 1) and the work it took.
#[derive(Clone, Debug, PartialEq)]
pub struct AoImage {
    pub ao: Vec<f32>,
    /// Buffer reads: estimator fetches plus filter taps (the per-frame work measure).
    pub taps: u64,
}

impl Ssao {
    pub fn run(&self, g: &GBuffer, samples: &Samples) -> AoImage {
        let count = self.estimator.contributions_for(self.samples);
        let w = g.width as usize;
        let mut ao = vec![1.0f32; g.len()];
        ao.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                let pixel = y * w + x;
                if !g.valid[pixel] {
                    continue;
                }
                let r = Request { pixel, first: self.first, count, rotation: pixel_rotation(x as u32, y as u32) };
                let sum = self.estimator.contribution_sum(g, &self.kernel, samples, r, &mut |_| {});
                *out = (sum / count as f32).clamp(0.0, 1.0);
            }
        });
        let covered = g.valid.iter().filter(|&&v| v).count() as u64;
        let mut taps = covered * (count * self.estimator.fetches_per_contribution()) as u64;
        taps += self.blur.apply(g, &mut ao);
        AoImage { ao, taps }
    }
}
