//! Temporal screen-space ambient occlusion (thesis chapter 5): the AO solution of the
//! previous frame is reprojected (5.2.2) and refined with a few new samples per frame
//! (eq. 5.5–5.7); pixels are invalidated when they were off screen or disoccluded
//! (eq. 5.8) or when their sample neighbourhood moved (eq. 5.9), smoothly if only the
//! neighbourhood changed (5.2.6); undersampled pixels get more samples (5.2.5.2) and the
//! convergence-aware spatial filter (5.2.5.1); kernel rotation stops above c_rot (5.2.6).

use crate::estimator::Estimator;
use crate::filter::ConvergenceFilter;
use crate::gbuffer::GBuffer;
use crate::halton::pixel_rotation;
use crate::kernel::{Kernel, Request, Samples, TABLE};
use crate::motion_tiles::MotionTiles;
use crate::reproject::{bilinear_taps, locate, same_surface_inv, view_to_previous};
use glam::Mat4;
use rayon::prelude::*;

/// TSSAO's parameters; the defaults are table 5.1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TssaoParams {
    pub estimator: Estimator,
    pub kernel: Kernel,
    /// Depth fetches per frame while conv < c_spatial (k₁).
    pub k1: u32,
    /// Depth fetches per frame once converged (k₂).
    pub k2: u32,
    pub n_max: u32,
    pub c_adaptive: f32,
    pub c_spatial: f32,
    pub c_rot: f32,
    /// Support of the spatial filter in pixels (9 → 9×9).
    pub filter_width: u32,
    /// Gaussian σ of the filter, as a fraction of the kernel radius.
    pub filter_sigma: f32,
    /// ε of the relative depth test, eq. 5.8.
    pub depth_epsilon: f32,
    /// ε of the neighbourhood test, eq. 5.9, as a fraction of the kernel radius.
    pub neighbourhood_epsilon: f32,
    /// Test for moved neighbourhoods at all (eq. 5.9; off reproduces fig. 5.5 left).
    pub neighbourhood_test: bool,
    /// n_max for one frame after a neighbourhood change (5.2.6); `None`: full invalidation.
    pub smooth_invalidation: Option<u32>,
}

impl Default for TssaoParams {
    fn default() -> Self {
        TssaoParams {
            estimator: Estimator::Ritschel,
            kernel: Kernel::default(),
            k1: 32,
            k2: 8,
            n_max: 1000,
            c_adaptive: 0.2,
            c_spatial: 0.3,
            c_rot: 0.5,
            filter_width: 9,
            filter_sigma: 0.25,
            depth_epsilon: 0.02,
            neighbourhood_epsilon: 0.02,
            neighbourhood_test: true,
            smooth_invalidation: Some(48),
        }
    }
}

impl TssaoParams {
    /// Checks ranges; the error names the parameter.
    pub fn validate(&self) -> Result<(), String> {
        let unit = |name: &str, v: f32| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("{name} must be in [0, 1], got {v}"))
            }
        };
        unit("c_adaptive", self.c_adaptive)?;
        unit("c_spatial", self.c_spatial)?;
        unit("c_rot", self.c_rot)?;
        if self.k1 == 0 || self.k2 == 0 {
            return Err("k1 and k2 must be at least 1".into());
        }
        if self.n_max == 0 {
            return Err("n_max must be at least 1".into());
        }
        if !(self.kernel.radius > 0.0 && self.kernel.radius.is_finite()) {
            return Err(format!("the AO radius must be positive, got {}", self.kernel.radius));
        }
        if !(self.depth_epsilon > 0.0 && self.neighbourhood_epsilon > 0.0) {
            return Err("the invalidation thresholds must be positive".into());
        }
        Ok(())
    }
}

/// Why a pixel's history was not used this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Invalidation {
    Valid,
    /// Outside the previous frame (or the first frame).
    Offscreen,
    /// Failed the relative depth test, eq. 5.8.
    Disoccluded,
    /// The sample neighbourhood moved, eq. 5.9.
    Neighbourhood,
}

/// One frame of TSSAO output.
#[derive(Clone, Debug)]
pub struct TssaoFrame {
    /// The displayed AO: the refined solution after the spatial filter.
    pub ao: Vec<f32>,
    /// conv(p) = min(n_t, n_max) / n_max.
    pub convergence: Vec<f32>,
    /// Frames since the pixel was last invalidated (fig. 5.7).
    pub age: Vec<u32>,
    pub invalidation: Vec<Invalidation>,
    /// Buffer reads (reprojection, samples, filter taps).
    pub taps: u64,
}

/// The AO buffer of one frame: per pixel AO, sample count n_t, next sample index and
/// 1/depth in one texel, so a reprojection tap reads one place (thesis 5.2.4.2: the values
/// of the test and of the AO computation in a single render target).
#[derive(Clone, Debug)]
struct History {
    g: GBuffer,
    cells: Vec<Cell>,
}

/// A pixel of the AO buffer, as the refinement pass leaves it.
#[derive(Clone, Copy, Debug)]
struct Cell {
    ao: f32,
    n: f32,
    /// 1/depth, 0 for background (no history).
    inv_depth: f32,
    index: u32,
    age: u32,
    why: Invalidation,
    taps: u32,
}

/// Largest relative depth difference of a tap that may belong to a continuous surface.
const CONTINUITY: f32 = 0.5;

/// Eq. 5.8 against the old depth interpolated at the reprojected point: 1/d is affine in
/// screen space on a plane, so its bilinear interpolation over four taps of one surface is
/// exact there. This keeps grazing surfaces (whose depth changes by more than ε within
/// half a pixel) valid; at a discontinuity the interpolation fails the test and each tap
/// is tested alone. Taps more than [`CONTINUITY`] apart from d_new in relative depth never
/// count as one surface, so a silhouette cannot pass by a coincidental average.
fn continuous_surface(old: &[Cell; 4], taps: &[(usize, f32); 4], d_new: f32, epsilon: f32) -> bool {
    if old.iter().any(|c| c.inv_depth <= 0.0) {
        return false;
    }
    let inv: f32 = old.iter().zip(taps).map(|(c, &(_, w))| w * c.inv_depth).sum();
    same_surface_inv(d_new, inv, epsilon) && old.iter().all(|c| same_surface_inv(d_new, c.inv_depth, CONTINUITY))
}

/// A bound in pixels on how far from a pixel at depth `d` its samples can land: a point
/// within the radius projects within R·f/(d − R); everything when the camera is inside.
fn kernel_reach(g: &GBuffer, k: &Kernel, d: f32) -> f32 {
    if d > k.radius * 1.001 {
        k.radius * g.focal / (d - k.radius) + 1.0
    } else {
        f32::INFINITY
    }
}

/// TSSAO state: the AO buffer ping-pong across frames.
#[derive(Clone, Debug)]
pub struct Tssao {
    pub params: TssaoParams,
    samples: Samples,
    history: Option<History>,
    /// The AO buffer of two frames ago, reused as the next frame's output (ping-pong),
    /// so a frame allocates no new buffer.
    spare: Vec<Cell>,
}

impl Tssao {
    pub fn new(params: TssaoParams) -> Tssao {
        Tssao { params, samples: Samples::default(), history: None, spare: Vec::new() }
    }

    /// Forgets the history (as after a camera cut the reprojection would).
    pub fn reset(&mut self) {
        self.history = None;
    }

    /// Computes the AO of frame `g` from the history and makes `g` the new history.
    pub fn step(&mut self, g: GBuffer) -> TssaoFrame {
        let w = g.width as usize;
        let blank = Cell { ao: 1.0, n: 0.0, inv_depth: 0.0, index: 0, age: 0, why: Invalidation::Offscreen, taps: 0 };
        let mut cells = std::mem::take(&mut self.spare);
        cells.resize(g.len(), blank);
        let to_previous = self.history.as_ref().map(|h| view_to_previous(&h.g, &g));
        let tiles = MotionTiles::new(&g);
        cells.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, cell) in row.iter_mut().enumerate() {
                let p = y * w + x;
                *cell = if g.valid[p] {
                    self.refine(&g, &tiles, to_previous.as_ref(), p, x as u32, y as u32)
                } else {
                    blank
                };
            }
        });
        let raw: Vec<f32> = cells.par_iter().map(|c| c.ao).collect();
        let n_max = self.params.n_max as f32;
        let convergence: Vec<f32> = cells.par_iter().map(|c| c.n.min(n_max) / n_max).collect();
        let filter = ConvergenceFilter {
            width: self.params.filter_width,
            c_adaptive: self.params.c_adaptive,
            sigma: self.params.filter_sigma * self.params.kernel.radius,
        };
        let (ao, filter_taps) = filter.apply(&g, &raw, &convergence);
        let taps = cells.par_iter().map(|c| c.taps as u64).sum::<u64>() + filter_taps;
        let frame = TssaoFrame {
            ao,
            convergence,
            age: cells.par_iter().map(|c| c.age).collect(),
            invalidation: cells.par_iter().map(|c| c.why).collect(),
            taps,
        };
        if let Some(old) = self.history.replace(History { g, cells }) {
            self.spare = old.cells;
        }
        frame
    }

    /// Reprojects, refines (eq. 5.5–5.7) and validates one pixel.
    fn refine(&self, g: &GBuffer, tiles: &MotionTiles, to_previous: Option<&Mat4>, p: usize, x: u32, y: u32) -> Cell {
        let prm = &self.params;
        let mut reads = 0u32;
        let (mut old_ao, mut old_n, mut index, mut old_age, mut why) = (1.0, 0.0, 0u32, 0u32, Invalidation::Offscreen);
        if let (Some(h), Some(m)) = (&self.history, to_previous) {
            if let Some((ox, oy, d_new)) = locate(&h.g, g, m, p) {
                reads += 4;
                let taps = bilinear_taps(&h.g, ox, oy);
                // Indexed one by one: `taps.map` copies through a slow generic path.
                let texels = [h.cells[taps[0].0], h.cells[taps[1].0], h.cells[taps[2].0], h.cells[taps[3].0]];
                let continuous = continuous_surface(&texels, &taps, d_new, prm.depth_epsilon);
                let (mut sum_ao, mut sum_n, mut sum_w, mut best) = (0.0, 0.0, 0.0, (0.0, 0usize));
                for (k, &(_, wt)) in taps.iter().enumerate() {
                    let c = &texels[k];
                    let same = continuous || same_surface_inv(d_new, c.inv_depth, prm.depth_epsilon);
                    if wt > 0.0 && c.inv_depth > 0.0 && same {
                        sum_ao += wt * c.ao;
                        sum_n += wt * c.n;
                        sum_w += wt;
                        if wt > best.0 {
                            best = (wt, k);
                        }
                    }
                }
                if sum_w > 0.0 {
                    (old_ao, old_n) = (sum_ao / sum_w, sum_n / sum_w);
                    let b = &texels[best.1];
                    (index, old_age, why) = (b.index, b.age + 1, Invalidation::Valid);
                } else {
                    why = Invalidation::Disoccluded;
                }
            }
        }
        let conv = old_n.min(prm.n_max as f32) / prm.n_max as f32;
        let budget = if conv < prm.c_spatial { prm.k1 } else { prm.k2 };
        let count = prm.estimator.contributions_for(budget);
        let rotation = if conv > prm.c_rot { 0.0 } else { pixel_rotation(x, y) };
        // eq. 5.9 over the samples in front of the tangent plane.
        let (pos, motion, moving) = (g.position[p], g.motion[p], g.moving[p]);
        let epsilon = prm.neighbourhood_epsilon * prm.kernel.radius;
        // Only a kernel footprint holding moving pixels can fail the test.
        let test = prm.neighbourhood_test
            && why == Invalidation::Valid
            && (moving || tiles.any_near(x, y, kernel_reach(g, &prm.kernel, g.depth[p])));
        let mut moved = false;
        let mut front = |q: usize| {
            // Two static points keep their distance: only moving ones need the reads.
            if (moving || g.moving[q]) && g.valid[q] && g.motion[q] != motion {
                let s = g.position[q];
                let now = (s - pos).length();
                let then = (s + g.motion[q] - (pos + motion)).length();
                moved |= (now - then).abs() >= epsilon;
            }
        };
        let r = Request { pixel: p, first: index, count, rotation };
        let sum = if test {
            prm.estimator.contribution_sum(g, &prm.kernel, &self.samples, r, &mut front)
        } else {
            prm.estimator.contribution_sum(g, &prm.kernel, &self.samples, r, &mut |_| {})
        };
        reads += count * prm.estimator.fetches_per_contribution();
        // eq. 5.6 with n_t clamped to n_max, lowered for one frame on a moved neighbourhood.
        let cap = match (moved, prm.smooth_invalidation) {
            (false, _) => prm.n_max,
            (true, Some(smooth)) => smooth.min(prm.n_max),
            (true, None) => 0,
        };
        if moved {
            why = Invalidation::Neighbourhood;
            old_age = 0;
        }
        let kept = if why == Invalidation::Valid || moved { old_n.min(cap as f32) } else { 0.0 };
        let ao = ((kept * old_ao + sum) / (kept + count as f32)).clamp(0.0, 1.0);
        Cell {
            ao,
            n: kept + count as f32,
            inv_depth: g.inv_depth[p],
            index: ((index as usize + count as usize) % TABLE) as u32,
            age: if why == Invalidation::Valid { old_age } else { 0 },
            why,
            taps: reads,
        }
    }
}
