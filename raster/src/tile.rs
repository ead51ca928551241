//! One tile of the screen: its slice of every buffer, its hierarchical-z bounds, and the
//! run of its bin. A tile executes its draws and queries in the order they were recorded
//! (small triangles as blocks of eight-pixel groups, large ones as row spans, G-buffer
//! draws pixel by pixel), so each query counts what a sequential z-buffer gives at its
//! point of the stream.

use crate::arena::Slab;
use crate::block::{Block, Kernels, GROUP};
use crate::draw_call::Shading;
use crate::hiz::{depth_range, farthest};
use crate::rasterizer::{Channels, Counts, Query, QueryMode, RasterStats, CLEAR_DEPTH, NO_OBJECT, QUERY_BIT};
use crate::setup::ScreenTri;
use crate::span::{count_span, depth_span, Span};
use glam::Vec3;

/// Triangles drawn into a tile between refreshes of its depth bound (when any wrote).
const HIZ_REFRESH: u32 = 32;

/// One entry of a tile's bin: an index into the draw triangles, or a query with
/// [`QUERY_BIT`], with its nearest depth, so hierarchical z rejects it without reading
/// the triangle (scattered over the frame's arena, a likely cache miss).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Item {
    pub item: u32,
    pub z_min: f32,
}

impl Item {
    pub fn draw(index: u32, t: &ScreenTri) -> Item {
        Item { item: index, z_min: t.z_min }
    }
}

/// One tile's buffers.
#[derive(Clone, Debug)]
pub(crate) struct Tile {
    pub x0: i32,
    y0: i32,
    pub w: i32,
    pub h: i32,
    pub depth: Vec<f32>,
    /// The farthest depth in the tile (an upper bound while draws are pending).
    pub z_max: f32,
    /// A lower bound of every depth in the tile: the nearest depth right after a full
    /// refresh (which queries take first), lowered by each triangle that writes. A
    /// triangle or box whose farthest depth is nearer passes everywhere it covers.
    z_low: f32,
    writes_since_refresh: u32,
    /// Triangles that wrote since the farthest depth alone was refreshed.
    writes_since_max: u32,
    /// Triangles drawn since the bound was refreshed: counting these rather than the
    /// writes keeps the bound fresh once the tile is covered and writes become rare.
    draws_since_refresh: u32,
    pub ids: Vec<u32>,
    pub linear_depth: Vec<f32>,
    pub normal: Vec<Vec3>,
    pub material: Vec<u32>,
    pub motion: Vec<Vec3>,
    pub query_counts: Vec<(u32, Counts)>,
    /// (draw, counts) for runs of triangles of one draw, in bin order.
    pub draw_counts: Vec<(u32, Counts)>,
    pub stats: RasterStats,
    /// The buffers still hold an earlier frame: cleared when the tile first runs (while
    /// the work that follows finds them in cache) or when the frame is read.
    stale: bool,
}

/// What the tiles of one flush read.
pub(crate) struct Work<'a> {
    pub query_tris: &'a [ScreenTri],
    /// The draw triangles the bins index, and their shading for G-buffer draws.
    pub draw: &'a [Slab],
    pub queries: &'a [Query],
    pub ids: bool,
    pub gbuffer: bool,
    pub kernels: Kernels,
}

/// How many bin entries ahead a tile prefetches its draw triangles: the bins scatter
/// them over the frame's arena, beyond what the hardware prefetcher predicts.
const PREFETCH_AHEAD: usize = 8;

/// Asks the cache for the triangle at `t` (a hint that changes no result; nothing off x86-64).
#[inline(always)]
#[cfg_attr(not(target_arch = "x86_64"), allow(unused_variables))]
fn prefetch(t: &ScreenTri) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let p = (t as *const ScreenTri).cast::<i8>();
        // SAFETY: SSE is part of x86-64; a prefetch of a valid address has no effect but
        // on the cache. The second line: a triangle spans two 64-byte lines.
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(p);
            _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64));
        }
    }
}

impl Tile {
    /// The tile of `w` × `h` pixels at (`x0`, `y0`), cleared, with the buffers of `channels`.
    pub fn new(x0: i32, y0: i32, w: i32, h: i32, channels: Channels) -> Tile {
        let n = (w * h) as usize;
        let full = channels.gbuffer;
        let sized = |on: bool| if on { n } else { 0 };
        Tile {
            x0,
            y0,
            w,
            h,
            depth: vec![CLEAR_DEPTH; n],
            z_max: CLEAR_DEPTH,
            z_low: CLEAR_DEPTH,
            writes_since_refresh: 0,
            writes_since_max: 0,
            draws_since_refresh: 0,
            ids: vec![NO_OBJECT; sized(channels.ids || full)],
            linear_depth: vec![f32::INFINITY; sized(full)],
            normal: vec![Vec3::ZERO; sized(full)],
            material: vec![0; sized(full)],
            motion: vec![Vec3::ZERO; sized(full)],
            query_counts: Vec::new(),
            draw_counts: Vec::new(),
            stats: RasterStats::default(),
            stale: false,
        }
    }

    /// Starts a new frame: the bounds and counters are reset now, the buffers by
    /// [`Tile::clear_buffers`] before they are next read or written.
    pub fn begin_frame(&mut self) {
        self.z_max = CLEAR_DEPTH;
        self.z_low = CLEAR_DEPTH;
        self.writes_since_refresh = 0;
        self.writes_since_max = 0;
        self.draws_since_refresh = 0;
        self.query_counts.clear();
        self.draw_counts.clear();
        self.stats = RasterStats::default();
        self.stale = true;
    }

    /// Clears the buffers left from an earlier frame, keeping the allocations.
    pub fn clear_buffers(&mut self) {
        if !self.stale {
            return;
        }
        self.stale = false;
        self.depth.fill(CLEAR_DEPTH);
        self.ids.fill(NO_OBJECT);
        self.linear_depth.fill(f32::INFINITY);
        self.normal.fill(Vec3::ZERO);
        self.material.fill(0);
        self.motion.fill(Vec3::ZERO);
    }

    /// Executes `bin` in order.
    pub fn run(&mut self, bin: &[Item], work: &Work<'_>) {
        self.clear_buffers();
        // With one slab (a single draw's, on one thread), an index is its place in it:
        // the loop then looks triangles up as in one array.
        match work.draw {
            [slab] => self.run_bin(bin, work, |i| &slab.tris[i as usize]),
            slabs => self.run_bin(bin, work, |i| Slab::tri(slabs, i)),
        }
        // The bound is part of drawing (as a GPU keeps its hierarchical z), done here
        // while the tile is in cache and in parallel, not by the next query.
        self.refresh_bounds();
    }

    /// [`Tile::run`]'s loop, with `tri` looking up a draw triangle by its index.
    #[inline(always)]
    fn run_bin<'w>(&mut self, bin: &[Item], work: &Work<'w>, tri: impl Fn(u32) -> &'w ScreenTri) {
        for (j, &Item { item, z_min }) in bin.iter().enumerate() {
            if let Some(ahead) = bin.get(j + PREFETCH_AHEAD) {
                // One hidden by the bound as it is now will be hidden when it comes.
                if ahead.item & QUERY_BIT == 0 && ahead.z_min < self.z_max {
                    prefetch(tri(ahead.item));
                }
            }
            if item & QUERY_BIT != 0 {
                self.run_query(item & !QUERY_BIT, work);
            } else {
                if self.draws_since_refresh >= HIZ_REFRESH {
                    self.refresh_farthest();
                }
                if z_min >= self.z_max {
                    self.stats.hiz_rejects += 1;
                    continue;
                }
                self.draws_since_refresh += 1;
                self.draw(tri(item), work, item);
            }
        }
    }

    /// Query `index` of the flush over this tile (out of line: the draw loop around it
    /// keeps its registers for triangles).
    #[inline(never)]
    fn run_query(&mut self, index: u32, work: &Work<'_>) {
        let q = &work.queries[index as usize];
        if q.result.is_some() {
            return;
        }
        self.refresh_bounds();
        if q.z_min >= self.z_max {
            self.stats.hiz_rejects += 1;
            self.query_counts.push((index, Counts::default()));
            return;
        }
        let mut n = Counts::default();
        for i in q.tris.clone() {
            let c = self.count(&work.query_tris[i as usize], q.mode == QueryMode::Any, work.kernels);
            n.covered += c.covered;
            n.passed += c.passed;
            if q.mode == QueryMode::Any && n.passed > 0 {
                break;
            }
        }
        self.stats.query_fragments += n.covered;
        self.query_counts.push((index, n));
    }

    fn refresh_bounds(&mut self) {
        if self.writes_since_refresh > 0 {
            (self.z_low, self.z_max) = depth_range(&self.depth);
            self.writes_since_refresh = 0;
            self.writes_since_max = 0;
        }
        self.draws_since_refresh = 0;
    }

    /// The refresh while drawing: only the farthest depth rejects triangles (the nearest
    /// serves queries, which refresh both), and its scan ends at the first sample still
    /// at [`CLEAR_DEPTH`].
    fn refresh_farthest(&mut self) {
        if self.writes_since_max > 0 {
            self.z_max = farthest(&self.depth, CLEAR_DEPTH);
            self.writes_since_max = 0;
        }
        self.draws_since_refresh = 0;
    }

    /// The pixel span of `t` inside this tile: `[x0, y0, x1, y1)` in screen pixels.
    fn span(&self, t: &ScreenTri) -> Option<[i32; 4]> {
        let x0 = t.bbox[0].max(self.x0);
        let y0 = t.bbox[1].max(self.y0);
        let x1 = t.bbox[2].min(self.x0 + self.w);
        let y1 = t.bbox[3].min(self.y0 + self.h);
        (x0 < x1 && y0 < y1).then_some([x0, y0, x1, y1])
    }

    /// A small triangle's part of this tile as groups starting at its left edge (shifted
    /// left to stay inside the tile), and the buffer index of its first pixel; `None` for
    /// large triangles and for tiles whose width is no multiple of a group (at the right
    /// screen edge), which take the spans.
    fn block(&self, t: &ScreenTri, [x0, y0, x1, y1]: [i32; 4]) -> Option<(Block, usize)> {
        let g = GROUP as i32;
        if !t.small || self.w % g != 0 {
            return None;
        }
        let groups = (x1 - x0 + g - 1) / g;
        let gx0 = (x0 - self.x0).min(self.w - groups * g);
        let px = self.x0 + gx0;
        let b = Block {
            // In range of i32 for small triangles (see `block`).
            edges: t.edges.map(|e| e.at(px, y0) as i32),
            dx: t.edges.map(|e| e.step_x() as i32),
            dy: t.edges.map(|e| e.step_y() as i32),
            z: t.z,
            px,
            py: y0,
            groups: groups as usize,
            rows: (y1 - y0) as usize,
        };
        Some((b, ((y0 - self.y0) * self.w + gx0) as usize))
    }

    /// Inlined into both of [`Tile::run`]'s loops, as it was into the one loop before:
    /// called, it cost them more instructions than its body.
    #[inline(always)]
    fn draw(&mut self, t: &ScreenTri, work: &Work<'_>, item: u32) {
        let Some([x0, y0, x1, y1]) = self.span(t) else {
            return;
        };
        if work.gbuffer {
            return self.draw_gbuffer(t, Slab::shading(work.draw, item), [x0, y0, x1, y1]);
        }
        let ids = work.ids;
        if let Some((b, start)) = self.block(t, [x0, y0, x1, y1]) {
            let stride = self.w as usize;
            let depth = &mut self.depth[start..];
            let ids = ids.then(|| (&mut self.ids[start..], t.object));
            let (near, far) = t.z.range_over([x0, y0, x1, y1]);
            let k = work.kernels;
            let c = if (far as f32) < self.z_low {
                k.fill_block(&b, depth, stride, ids)
            } else {
                k.depth_block(&b, depth, stride, ids)
            };
            return self.record(t, near as f32, c.covered as u64, c.passed as u64);
        }
        self.draw_spans(t, ids, [x0, y0, x1, y1]);
    }

    /// A large triangle (or one at the right screen edge), row span by row span.
    #[inline(never)]
    fn draw_spans(&mut self, t: &ScreenTri, ids: bool, [x0, y0, x1, y1]: [i32; 4]) {
        let (mut covered, mut passed) = (0, 0);
        for (py, xa, span, len) in Rows::new(t, [x0, y0, x1, y1]) {
            let row = ((py - self.y0) * self.w + (xa - self.x0)) as usize;
            let depth = &mut self.depth[row..row + len];
            let c = if ids {
                depth_span(&span, depth, Some((&mut self.ids[row..row + len], t.object)))
            } else {
                depth_span(&span, depth, None)
            };
            covered += c.covered as u64;
            passed += c.passed as u64;
        }
        self.record(t, t.z.range_over([x0, y0, x1, y1]).0 as f32, covered, passed);
    }

    /// Adds a triangle's counts to the frame and its draw call; `near` bounds the depths
    /// it wrote from below.
    fn record(&mut self, t: &ScreenTri, near: f32, covered: u64, passed: u64) {
        let draw = t.draw;
        self.stats.fragments += covered;
        self.stats.written += passed;
        if passed > 0 {
            self.writes_since_refresh += 1;
            self.writes_since_max += 1;
            if near < self.z_low {
                self.z_low = near;
            }
        }
        match self.draw_counts.last_mut() {
            Some((d, c)) if *d == draw => {
                c.covered += covered;
                c.passed += passed;
            }
            _ => self.draw_counts.push((draw, Counts { covered, passed })),
        }
    }

    /// The G-buffer path, pixel by pixel: only taken for AO-sized frames.
    #[inline(never)]
    fn draw_gbuffer(&mut self, t: &ScreenTri, s: &Shading, [x0, y0, x1, y1]: [i32; 4]) {
        let [e0, e1, e2] = t.edges;
        let (s0, s1, s2) = (e0.step_x(), e1.step_x(), e2.step_x());
        let (mut covered, mut passed) = (0, 0);
        for py in y0..y1 {
            let (mut w0, mut w1, mut w2) = (e0.at(x0, py), e1.at(x0, py), e2.at(x0, py));
            let row = ((py - self.y0) * self.w) as usize;
            for px in x0..x1 {
                if (w0 | w1 | w2) >= 0 {
                    covered += 1;
                    let z = t.z.at(px, py) as f32;
                    let i = row + (px - self.x0) as usize;
                    if z < self.depth[i] {
                        self.depth[i] = z;
                        passed += 1;
                        self.ids[i] = s.object;
                        let inv_w = s.planes.inv_w.at(px, py);
                        self.linear_depth[i] = (1.0 / inv_w) as f32;
                        self.normal[i] = s.normal;
                        self.material[i] = s.material;
                        self.motion[i] = if s.dynamic {
                            Vec3::from_array(s.planes.motion_w.map(|p| (p.at(px, py) / inv_w) as f32))
                        } else {
                            Vec3::ZERO
                        };
                    }
                }
                w0 += s0;
                w1 += s1;
                w2 += s2;
            }
        }
        self.record(t, t.z.range_over([x0, y0, x1, y1]).0 as f32, covered, passed);
    }

    /// Samples of `t` in this tile covered and passing the depth test; with `any`,
    /// stops after the first row that has a passing one.
    fn count(&self, t: &ScreenTri, any: bool, k: Kernels) -> Counts {
        let Some([x0, y0, x1, y1]) = self.span(t) else { return Counts::default() };
        if let Some((b, start)) = self.block(t, [x0, y0, x1, y1]) {
            // In front of the tile's nearest depth (exact: queries refresh first), every
            // covered sample passes.
            let c = if (t.z.range_over([x0, y0, x1, y1]).1 as f32) < self.z_low {
                k.cover_block(&b, any)
            } else {
                k.count_block(&b, &self.depth[start..], self.w as usize, any)
            };
            return Counts { covered: c.covered as u64, passed: c.passed as u64 };
        }
        let mut n = Counts::default();
        for (py, xa, span, len) in Rows::new(t, [x0, y0, x1, y1]) {
            let row = ((py - self.y0) * self.w + (xa - self.x0)) as usize;
            let c = count_span(&span, &self.depth[row..row + len]);
            n.covered += c.covered as u64;
            n.passed += c.passed as u64;
            if any && n.passed > 0 {
                return n;
            }
        }
        n
    }
}

/// Walks the rows of a triangle inside a tile, yielding for each the part where the
/// triangle may cover samples. Each edge's crossing is estimated in floating point and
/// widened by two pixels, so spans are conservative; the kernels then test every sample
/// in them exactly. Edge values step from row to row in exact integers.
struct Rows<'a> {
    t: &'a ScreenTri,
    e: [i64; 3],
    e_dy: [i64; 3],
    steps: [i64; 3],
    inv: [f64; 3],
    py: i32,
    x0: i32,
    x1: i32,
    y1: i32,
}

impl<'a> Rows<'a> {
    fn new(t: &'a ScreenTri, [x0, y0, x1, y1]: [i32; 4]) -> Self {
        let steps = t.edges.map(|e| e.step_x());
        Rows {
            t,
            e: t.edges.map(|e| e.at(x0, y0)),
            e_dy: t.edges.map(|e| e.at(x0, y0 + 1) - e.at(x0, y0)),
            steps,
            inv: steps.map(|d| if d != 0 { 1.0 / d as f64 } else { 0.0 }),
            py: y0,
            x0,
            x1,
            y1,
        }
    }
}

impl Iterator for Rows<'_> {
    /// (row, first pixel of the span, the span, its length)
    type Item = (i32, i32, Span, usize);

    #[inline]
    fn next(&mut self) -> Option<Self::Item> {
        while self.py < self.y1 {
            let (py, e) = (self.py, self.e);
            self.py += 1;
            for (e, dy) in self.e.iter_mut().zip(self.e_dy) {
                *e += dy;
            }
            let (mut lo, mut hi) = (self.x0 as i64, self.x1 as i64);
            let mut empty = false;
            for ((&v, &d), &inv) in e.iter().zip(&self.steps).zip(&self.inv) {
                // t: the (fractional) pixel offset where this edge changes sign.
                let t = (-v as f64 * inv) as i64;
                if d > 0 {
                    lo = lo.max(self.x0 as i64 + t - 1);
                } else if d < 0 {
                    hi = hi.min(self.x0 as i64 + t + 2);
                } else {
                    empty |= v < 0;
                }
            }
            if empty || lo >= hi {
                continue;
            }
            let skip = lo - self.x0 as i64;
            let span = Span {
                edges: std::array::from_fn(|k| e[k] + skip * self.steps[k]),
                steps: self.steps,
                x: lo as f64 + 0.5,
                z_slope: self.t.z.a,
                z_row: self.t.z.row(py),
            };
            return Some((py, lo as i32, span, (hi - lo) as usize));
        }
        None
    }
}
