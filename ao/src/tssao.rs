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
use crate::history::{lookup8, lookup_scalar, Cell, Lookup, Reprojected, NONE};
use crate::kernel::{Kernel, Request, Samples, TABLE};
use crate::motion_tiles::MotionTiles;
use crate::reproject::view_to_previous;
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
        // Sample indices wrap around the table: a pixel's samples beyond it repeat points.
        if self.k1.max(self.k2).max(self.n_max) as usize > TABLE {
            let (k1, k2, n) = (self.k1, self.k2, self.n_max);
            return Err(format!(
                "k1 ({k1}), k2 ({k2}) and n_max ({n}) must be at most {TABLE}, the sample table's size"
            ));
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

/// A pixel's new samples: their sum of contributions, how many, and whether the
/// neighbourhood moved (eq. 5.9).
#[derive(Clone, Copy, Debug)]
struct Sampled {
    sum: f32,
    count: u32,
    moved: bool,
}

/// What refining one pixel gives: its cell, why its history was (not) used, and the
/// buffer reads it took.
struct Refined {
    cell: Cell,
    why: Invalidation,
    reads: u32,
}

/// The histories of the pixels `run` (at most eight of a row) into `out`: eight at a
/// time by the vector lookup, fewer one by one.
fn history(lookup: Option<&Lookup<'_>>, g: &GBuffer, run: std::ops::Range<usize>, out: &mut [Reprojected; 8]) {
    let Some(l) = lookup else {
        *out = [NONE; 8];
        return;
    };
    if run.len() < 8 {
        for (o, p) in out.iter_mut().zip(run) {
            *o = lookup_scalar(l, (g.position[p] + g.motion[p]).to_array());
        }
        return;
    }
    let mut q = [[0.0; 8]; 3];
    for (k, p) in run.enumerate() {
        let v = g.position[p] + g.motion[p];
        (q[0][k], q[1][k], q[2][k]) = (v.x, v.y, v.z);
    }
    lookup8(l, &q, out);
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
        let (w, n) = (g.width as usize, g.len());
        let blank = Refined {
            cell: Cell { ao: 1.0, n: 0.0, inv_depth: 0.0, index: 0, age: 0 },
            why: Invalidation::Offscreen,
            reads: 0,
        };
        let mut cells = std::mem::take(&mut self.spare);
        cells.resize(n, blank.cell);
        let (mut raw, mut convergence, mut age) = (vec![0.0; n], vec![0.0; n], vec![0; n]);
        let mut invalidation = vec![Invalidation::Offscreen; n];
        let to_previous = self.history.as_ref().map(|h| view_to_previous(&h.g, &g));
        let lookup = self
            .history
            .as_ref()
            .zip(to_previous.as_ref())
            .map(|(h, m)| Lookup::new(&h.g, &h.cells, m, self.params.depth_epsilon));
        let tiles = MotionTiles::new(&g);
        let n_max = self.params.n_max as f32;
        let counts = [self.params.k1, self.params.k2].map(|k| self.params.estimator.contributions_for(k));
        // One pass writes the AO buffer and every per-pixel output.
        let reads: u64 = cells
            .par_chunks_mut(w)
            .zip(raw.par_chunks_mut(w))
            .zip(convergence.par_chunks_mut(w))
            .zip(age.par_chunks_mut(w))
            .zip(invalidation.par_chunks_mut(w))
            .enumerate()
            .map(|(y, ((((cells, raw), conv), age), why))| {
                let mut reads = 0u64;
                let mut old = [NONE; 8];
                let mut new = [Sampled { sum: 0.0, count: 0, moved: false }; 8];
                for x0 in (0..w).step_by(8) {
                    let run = y * w + x0..(y * w + x0 + 8).min((y + 1) * w);
                    history(lookup.as_ref(), &g, run.clone(), &mut old);
                    // The run's samples back to back: their memory latencies overlap.
                    for (k, p) in run.clone().enumerate().filter(|&(_, p)| g.valid[p]) {
                        new[k] = self.sample(&g, &tiles, counts, &old[k], p, (x0 + k) as u32, y as u32);
                    }
                    for (k, p) in run.enumerate() {
                        let r = if g.valid[p] { self.refine(&g, &old[k], p, &new[k]) } else { Refined { ..blank } };
                        let x = x0 + k;
                        (cells[x], raw[x], why[x]) = (r.cell, r.cell.ao, r.why);
                        conv[x] = r.cell.n.min(n_max) / n_max;
                        age[x] = r.cell.age as u32;
                        reads += r.reads as u64;
                    }
                }
                reads
            })
            .sum();
        let filter = ConvergenceFilter {
            width: self.params.filter_width,
            c_adaptive: self.params.c_adaptive,
            sigma: self.params.filter_sigma * self.params.kernel.radius,
        };
        let (ao, filter_taps) = filter.apply(&g, raw, &convergence);
        let frame = TssaoFrame { ao, convergence, age, invalidation, taps: reads + filter_taps };
        if let Some(old) = self.history.replace(History { g, cells }) {
            self.spare = old.cells;
        }
        frame
    }

    /// This frame's samples of one pixel given its history (eq. 5.5), with the
    /// neighbourhood test of eq. 5.9 on the samples in front of the tangent plane.
    /// `counts`: the contributions k₁ and k₂ buy.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn sample(
        &self,
        g: &GBuffer,
        tiles: &MotionTiles,
        counts: [u32; 2],
        old: &Reprojected,
        p: usize,
        x: u32,
        y: u32,
    ) -> Sampled {
        let prm = &self.params;
        let (old_n, index, why) = (old.n, old.index, old.why);
        let conv = old_n.min(prm.n_max as f32) / prm.n_max as f32;
        let count = if conv < prm.c_spatial { counts[0] } else { counts[1] };
        let rotation = if conv > prm.c_rot { 0.0 } else { pixel_rotation(x, y) };
        // eq. 5.9 over the samples in front of the tangent plane.
        let (pos, motion, moving) = (g.position[p], g.motion[p], g.moving[p]);
        let epsilon = prm.neighbourhood_epsilon * prm.kernel.radius;
        // Only a kernel footprint holding moving pixels can fail the test (asked first
        // whether anything moves: the reach costs a division).
        let test = prm.neighbourhood_test
            && why == Invalidation::Valid
            && (moving || (tiles.any() && tiles.any_near(x, y, kernel_reach(g, &prm.kernel, g.depth[p]))));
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
        Sampled { sum, count, moved }
    }

    /// Refines (eq. 5.6–5.7) and validates one pixel given its history and samples.
    #[inline]
    fn refine(&self, g: &GBuffer, old: &Reprojected, p: usize, new: &Sampled) -> Refined {
        let prm = &self.params;
        let (old_ao, old_n, index, mut old_age, mut why) = (old.ao, old.n, old.index, old.age, old.why);
        let Sampled { sum, count, moved } = *new;
        let reads = old.reads + count * prm.estimator.fetches_per_contribution();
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
        let cell = Cell {
            ao,
            n: kept + count as f32,
            inv_depth: g.inv_depth[p],
            index: ((index as usize + count as usize) % TABLE) as u16,
            age: if why == Invalidation::Valid { old_age } else { 0 },
        };
        Refined { cell, why, reads }
    }
}
