//! The tile-based z-buffer rasterizer.
//!
//! The screen is cut into square tiles of [`TILE`] pixels, each owning its slice of every
//! buffer. Draws and occlusion queries are recorded in order: each triangle is
//! transformed, clipped and set up at once, and its index appended to the bin of every
//! tile its bounding box touches. [`Rasterizer::flush`] then runs all tiles in parallel
//! (rayon), each executing its bin in recorded order, so every query counts exactly what
//! a strictly sequential z-buffer gives at its point of the stream, and the result does
//! not depend on the thread count.
//!
//! Hierarchical z: each tile keeps an upper bound of its depths. A triangle or a query
//! box whose nearest depth is not in front of it cannot pass the LESS test anywhere in
//! the tile and is skipped. The bound is refreshed lazily (depths only decrease, so a
//! stale bound is still conservative). A lower bound, kept up to date as triangles write,
//! lets a triangle in front of every depth in the tile be written without depth reads.

use crate::aabb::Aabb;
use crate::block::{Block, Kernels, GROUP};
use crate::clip::{clip_triangle, guard, outcode, ClipVertex, FRUSTUM};
use crate::hiz::{depth_range, farthest};
use crate::setup::{attr_planes, project, setup_projected, AttrPlanes, Projected, Rejected, ScreenTri};
use crate::setup_batch::{setup_appending, setup_projected4, transform_classify_project};
use crate::span::{count_span, depth_span, Span};
use crate::Mesh;
use glam::{Mat4, Vec3};
use rayon::prelude::*;

/// Tile side in pixels. Larger tiles split fewer triangles into several blocks (each
/// with its own setup and partly empty groups at the cut); at 128 a tile's depth buffer
/// (64 KiB) stays in a core's second-level cache while the tile runs.
pub const TILE: u32 = 128;
/// The depth of pixels no draw has covered (the far plane); no drawn depth exceeds it,
/// since the LESS test writes only depths nearer than what a pixel holds.
const CLEAR_DEPTH: f32 = 1.0;
/// Object id of pixels no draw has covered.
pub const NO_OBJECT: u32 = u32::MAX;
const QUERY_BIT: u32 = 1 << 31;
/// Triangles drawn into a tile between refreshes of its depth bound (when any wrote).
const HIZ_REFRESH: u32 = 32;

/// Which buffers a frame keeps besides depth.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Channels {
    /// Object ids per pixel (ground truth for culling).
    pub ids: bool,
    /// The full G-buffer: ids, eye-linear depth, normal, material, 3D motion.
    pub gbuffer: bool,
}

/// How a query reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QueryMode {
    /// The exact number of passing samples.
    Count,
    /// 1 if any sample passes, else 0; tiles stop at the first passing sample.
    Any,
}

/// A query issued in the current frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct QueryId(pub u32);

/// A draw call recorded in the current frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DrawId(pub u32);

/// What one draw call or query did, known after it has run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Samples covered (rasterized).
    pub covered: u64,
    /// Samples that passed the depth test (written, for a draw).
    pub passed: u64,
}

/// Counters of one frame (or one flush).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RasterStats {
    pub triangles: u64,
    /// Triangles with a NaN or infinite vertex, skipped.
    pub nan_triangles: u64,
    pub culled_triangles: u64,
    /// Samples covered by drawn triangles (depth tested).
    pub fragments: u64,
    /// Samples that passed the depth test and were written.
    pub written: u64,
    /// Samples covered by query boxes.
    pub query_fragments: u64,
    /// (tile, triangle or box) pairs skipped by hierarchical z.
    pub hiz_rejects: u64,
}

impl std::ops::AddAssign for RasterStats {
    fn add_assign(&mut self, o: Self) {
        self.triangles += o.triangles;
        self.nan_triangles += o.nan_triangles;
        self.culled_triangles += o.culled_triangles;
        self.fragments += o.fragments;
        self.written += o.written;
        self.query_fragments += o.query_fragments;
        self.hiz_rejects += o.hiz_rejects;
    }
}

/// Per-triangle data a G-buffer write needs.
#[derive(Clone, Copy, Debug)]
struct Shading {
    object: u32,
    material: u32,
    normal: Vec3,
    planes: AttrPlanes,
    dynamic: bool,
}

#[derive(Clone, Debug)]
struct Query {
    tris: std::ops::Range<u32>,
    z_min: f32,
    mode: QueryMode,
    result: Option<u64>,
    counts: Counts,
}

/// One entry of a tile's bin: an index into the draw triangles, or a query with
/// [`QUERY_BIT`], with its nearest depth, so hierarchical z rejects it without reading
/// the triangle (scattered over the frame's arena, a likely cache miss).
#[derive(Clone, Copy, Debug)]
struct Item {
    item: u32,
    z_min: f32,
}

impl Item {
    fn draw(index: u32, t: &ScreenTri) -> Item {
        Item { item: index, z_min: t.z_min }
    }
}

/// One tile's buffers.
#[derive(Clone, Debug)]
struct Tile {
    x0: i32,
    y0: i32,
    w: i32,
    h: i32,
    depth: Vec<f32>,
    /// The farthest depth in the tile (an upper bound while draws are pending).
    z_max: f32,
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
    ids: Vec<u32>,
    linear_depth: Vec<f32>,
    normal: Vec<Vec3>,
    material: Vec<u32>,
    motion: Vec<Vec3>,
    query_counts: Vec<(u32, Counts)>,
    /// (draw, counts) for runs of triangles of one draw, in bin order.
    draw_counts: Vec<(u32, Counts)>,
    stats: RasterStats,
}

/// The rasterizer; see the module documentation.
pub struct Rasterizer {
    width: u32,
    height: u32,
    channels: Channels,
    tiles: Vec<Tile>,
    /// Each tile's work for the next flush, in order; apart from the tiles, so binning
    /// touches a small array rather than a line of each tile.
    bins: Vec<Vec<Item>>,
    tiles_x: u32,
    view_proj: Mat4,
    view: Mat4,
    /// Triangles of query boxes.
    query_tris: Vec<ScreenTri>,
    /// Triangles drawn since the last flush, which the bins index; binning an index
    /// rather than a copy keeps the scattered writes to the bins small.
    draw_tris: Vec<ScreenTri>,
    /// One per draw triangle for G-buffer frames, else empty.
    shading: Vec<Shading>,
    queries: Vec<Query>,
    /// Queries before this index have results.
    resolved: usize,
    /// Tiles with work for the next flush.
    dirty: Vec<u32>,
    draws: Vec<Counts>,
    stats: RasterStats,
    scratch: SetupScratch,
    /// [`Rasterizer::draw_many`]'s set-up triangles and scratch, one per chunk of calls.
    setups: Vec<(SetUp, SetupScratch, ChunkBins)>,
    kernels: Kernels,
}

/// A finished frame's buffers, row-major from the top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// NDC depth in [0, 1]; 1 where nothing was drawn.
    pub depth: Vec<f32>,
    /// Object ids, [`NO_OBJECT`] for background (empty without ids or G-buffer).
    pub ids: Vec<u32>,
    /// Eye-linear depth (distance along the view axis); infinite for background.
    pub linear_depth: Vec<f32>,
    pub normal: Vec<Vec3>,
    pub material: Vec<u32>,
    /// World-space 3D motion `p_old − p_new` (thesis 5.2.2).
    pub motion: Vec<Vec3>,
}

impl Rasterizer {
    /// A rasterizer for `width` × `height` pixels (both ≥ 1).
    pub fn new(width: u32, height: u32, channels: Channels) -> Rasterizer {
        let (tx, ty) = (width.div_ceil(TILE), height.div_ceil(TILE));
        let full = channels.gbuffer;
        let tiles: Vec<Tile> = (0..tx * ty)
            .map(|i| {
                let (x0, y0) = ((i % tx) * TILE, (i / tx) * TILE);
                let (w, h) = (TILE.min(width - x0), TILE.min(height - y0));
                let n = (w * h) as usize;
                let sized = |on: bool| if on { n } else { 0 };
                Tile {
                    x0: x0 as i32,
                    y0: y0 as i32,
                    w: w as i32,
                    h: h as i32,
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
                }
            })
            .collect();
        Rasterizer {
            width,
            height,
            channels,
            bins: vec![Vec::new(); tiles.len()],
            tiles,
            tiles_x: tx,
            view_proj: Mat4::IDENTITY,
            view: Mat4::IDENTITY,
            query_tris: Vec::new(),
            draw_tris: Vec::new(),
            shading: Vec::new(),
            queries: Vec::new(),
            resolved: 0,
            dirty: Vec::new(),
            draws: Vec::new(),
            stats: RasterStats::default(),
            scratch: SetupScratch::default(),
            setups: Vec::new(),
            kernels: Kernels::detect(),
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// Draws with another set of block kernels than the fastest this CPU runs (results
    /// are the same with every set; for comparing their speed).
    pub fn set_block_kernels(&mut self, k: Kernels) {
        self.kernels = k;
    }

    /// Bytes the buffers of a `width` × `height` frame with `channels` take, so callers
    /// can refuse sizes before allocating.
    pub fn buffer_bytes(width: u32, height: u32, channels: Channels) -> u64 {
        let per_pixel = 4 + if channels.gbuffer {
            4 + 4 + 12 + 4 + 12
        } else if channels.ids {
            4
        } else {
            0
        };
        width as u64 * height as u64 * per_pixel
    }

    /// Starts a frame: clears every buffer and forgets queries.
    pub fn begin_frame(&mut self, view: Mat4, projection: Mat4) {
        self.view = view;
        self.view_proj = projection * view;
        self.query_tris.clear();
        self.draw_tris.clear();
        self.shading.clear();
        self.queries.clear();
        self.resolved = 0;
        self.dirty.clear();
        self.bins.iter_mut().for_each(Vec::clear);
        self.draws.clear();
        self.stats = RasterStats::default();
        self.tiles.par_iter_mut().for_each(|t| {
            t.depth.fill(CLEAR_DEPTH);
            t.z_max = CLEAR_DEPTH;
            t.z_low = CLEAR_DEPTH;
            t.writes_since_refresh = 0;
            t.writes_since_max = 0;
            t.draws_since_refresh = 0;
            t.ids.fill(NO_OBJECT);
            t.linear_depth.fill(f32::INFINITY);
            t.normal.fill(Vec3::ZERO);
            t.material.fill(0);
            t.motion.fill(Vec3::ZERO);
            t.query_counts.clear();
            t.draw_counts.clear();
            t.stats = RasterStats::default();
        });
    }

    /// Records a draw of `mesh` with object-to-world `model`; `previous_model` (for
    /// dynamic objects) gives the motion vectors. Back faces are culled when asked.
    pub fn draw(
        &mut self,
        mesh: &Mesh,
        model: &Mat4,
        previous_model: Option<&Mat4>,
        object: u32,
        material: u32,
        cull_back: bool,
    ) -> DrawId {
        let draw = DrawId(self.draws.len() as u32);
        self.draws.push(Counts::default());
        let call = DrawCall { mesh, model: *model, previous: previous_model.copied(), object, material };
        let ctx = self.context(cull_back);
        // Set up straight into the frame's arena and bin each chunk while it is in cache.
        let mut out = SetUp {
            tris: std::mem::take(&mut self.draw_tris),
            shading: std::mem::take(&mut self.shading),
            stats: RasterStats::default(),
        };
        let mut bins = Bins { bins: &mut self.bins, dirty: &mut self.dirty, tiles_x: self.tiles_x };
        setup_draw(&ctx, &call, draw.0, &mut self.scratch, &mut out, |tris, first| bins.add(tris, first));
        self.draw_tris = out.tris;
        self.shading = out.shading;
        self.stats += out.stats;
        draw
    }

    /// Records many draws at once, in order; their triangles are set up in parallel
    /// (the result is the same as drawing them one by one, on any thread count).
    pub fn draw_many(&mut self, calls: &[DrawCall<'_>], cull_back: bool) -> Vec<DrawId> {
        let base = self.draws.len() as u32;
        self.draws.extend(calls.iter().map(|_| Counts::default()));
        let ctx = self.context(cull_back);
        // The chunks' buffers are kept from frame to frame: allocated anew, they cost page
        // faults, reallocation copies and frees in every frame.
        let mut pool = std::mem::take(&mut self.setups);
        let n = calls.len().div_ceil(32);
        if pool.len() < n {
            pool.resize_with(n, Default::default);
        }
        let (tiles, tiles_x) = (self.tiles.len(), self.tiles_x);
        calls.par_chunks(32).zip(pool[..n].par_iter_mut()).enumerate().for_each(
            |(c, (chunk, (out, scratch, local)))| {
                out.clear();
                local.clear(tiles);
                // Binned as set up, while the triangles are in this thread's cache (the
                // G-buffer path bins in `distribute`).
                let mut bins = Bins { bins: &mut local.bins, dirty: &mut local.touched, tiles_x };
                for (i, call) in chunk.iter().enumerate() {
                    setup_draw(&ctx, call, base + (c * 32 + i) as u32, scratch, out, |tris, first| {
                        if !ctx.gbuffer {
                            bins.add(tris, first)
                        }
                    });
                }
            },
        );
        if self.channels.gbuffer {
            for (out, _, _) in &mut pool[..n] {
                self.distribute(out);
            }
        } else {
            self.distribute_bands(&pool[..n]);
        }
        self.setups = pool;
        (base..base + calls.len() as u32).map(DrawId).collect()
    }

    /// Appends the chunks' triangles to the frame's arena and their bins to the tiles',
    /// in parallel over horizontal bands of tiles: each band takes, chunk after chunk,
    /// the entries of its tiles, so every tile's bin is the same as binning one triangle
    /// after the other (depth and id draws; the G-buffer keeps `distribute`).
    fn distribute_bands(&mut self, chunks: &[(SetUp, SetupScratch, ChunkBins)]) {
        let mut first = Vec::with_capacity(chunks.len());
        let mut n = self.draw_tris.len();
        for (out, _, _) in chunks {
            first.push(n);
            n += out.tris.len();
            self.stats += out.stats;
        }
        let tiles_x = self.tiles_x as usize;
        let rows = self.tiles.len() / tiles_x;
        let band_rows = rows.div_ceil(rayon::current_num_threads().max(1)).max(1);
        let (arena, bins) = (&mut self.draw_tris, &mut self.bins);
        // The copy into the frame's arena runs beside the bins' merge, which needs only
        // where each chunk starts in it: done first and alone, it was a serial part of
        // the frame.
        rayon::join(
            || {
                for (out, _, _) in chunks {
                    arena.extend_from_slice(&out.tris);
                }
            },
            || {
                bins.par_chunks_mut(band_rows * tiles_x).enumerate().for_each(|(b, band)| {
                    let tiles = b * band_rows * tiles_x..b * band_rows * tiles_x + band.len();
                    for ((_, _, local), &first) in chunks.iter().zip(&first) {
                        for t in local.touched.iter().map(|&t| t as usize).filter(|t| tiles.contains(t)) {
                            let items = local.bins[t].iter().map(|i| Item { item: first as u32 + i.item, ..*i });
                            band[t - tiles.start].extend(items);
                        }
                    }
                })
            },
        );
        // Every tile with work, whether it had some before or not (the order of the
        // dirty tiles changes no result).
        self.dirty.clear();
        self.dirty.extend((0..self.bins.len() as u32).filter(|&i| !self.bins[i as usize].is_empty()));
    }

    fn context(&self, cull_back: bool) -> SetupContext {
        SetupContext {
            view_proj: self.view_proj,
            width: self.width,
            height: self.height,
            gbuffer: self.channels.gbuffer,
            cull_back,
        }
    }

    /// Appends set-up triangles to the frame's arena and bins them into the tiles, in order.
    fn distribute(&mut self, out: &mut SetUp) {
        // Only the G-buffer path has (and reads) per-triangle shading data.
        self.shading.append(&mut out.shading);
        let first = self.draw_tris.len();
        self.draw_tris.append(&mut out.tris);
        let mut bins = Bins { bins: &mut self.bins, dirty: &mut self.dirty, tiles_x: self.tiles_x };
        bins.add(&self.draw_tris, first);
        self.stats += std::mem::take(&mut out.stats);
    }

    /// What a draw call did (flushes if needed).
    pub fn draw_counts(&mut self, d: DrawId) -> Counts {
        self.flush();
        self.draws[d.0 as usize]
    }

    /// Records an occlusion query over `boxes` (world space): their front faces are
    /// rasterized against the depth buffer at this point of the stream, without writes;
    /// a multi-query counts the samples of all its boxes together.
    pub fn query(&mut self, boxes: &[Aabb], mode: QueryMode) -> QueryId {
        let id = self.queries.len() as u32;
        if self.hidden_by_tile_bounds(boxes) {
            self.stats.hiz_rejects += 1;
            let empty = self.query_tris.len() as u32;
            self.queries.push(Query {
                tris: empty..empty,
                z_min: 1.0,
                mode,
                result: Some(0),
                counts: Counts::default(),
            });
            return QueryId(id);
        }
        let start = self.query_tris.len() as u32;
        for b in boxes {
            self.push_query_box(b);
        }
        let tris = start..self.query_tris.len() as u32;
        let z_min = self.query_tris[tris.start as usize..tris.end as usize]
            .iter()
            .map(|t| t.z_min)
            .fold(f32::INFINITY, f32::min);
        for i in tris.clone() {
            for tile in tiles_of(&self.query_tris[i as usize], self.tiles_x) {
                // A tile gets the query once, however many of its triangles touch it.
                if self.bins[tile].last().map(|b| b.item) != Some(QUERY_BIT | id) {
                    self.bin(tile, Item { item: QUERY_BIT | id, z_min });
                }
            }
        }
        self.queries.push(Query { tris, z_min, mode, result: None, counts: Counts::default() });
        QueryId(id)
    }

    /// The rectangle test of hierarchical z: whether the boxes' screen rectangle lies in
    /// tiles whose farthest depth is nearer than the boxes' nearest point. Depths only
    /// decrease, so a tile's bound is valid even with draws still pending (and a tile
    /// without pending work is fresh: each run ends with a refresh). Boxes reaching
    /// behind the near plane are never rejected here.
    fn hidden_by_tile_bounds(&self, boxes: &[Aabb]) -> bool {
        let (mut lo, mut hi, mut z_min) =
            (glam::Vec2::splat(f32::INFINITY), glam::Vec2::splat(f32::NEG_INFINITY), f32::INFINITY);
        for b in boxes {
            for c in b.corners() {
                let p = self.view_proj * c.extend(1.0);
                if !(p.w > 0.0 && p.z >= 0.0 && p.is_finite()) {
                    return false;
                }
                let ndc = glam::Vec2::new(p.x, p.y) / p.w;
                lo = lo.min(ndc);
                hi = hi.max(ndc);
                z_min = z_min.min(p.z / p.w);
            }
        }
        let (w, h) = (self.width as f32, self.height as f32);
        // Pixel rectangle, widened by a pixel against rounding; y flips to screen rows.
        let x0 = (((lo.x * 0.5 + 0.5) * w).floor() - 1.0).clamp(0.0, w - 1.0) as u32;
        let x1 = (((hi.x * 0.5 + 0.5) * w).ceil() + 1.0).clamp(0.0, w - 1.0) as u32;
        let y0 = (((0.5 - hi.y * 0.5) * h).floor() - 1.0).clamp(0.0, h - 1.0) as u32;
        let y1 = (((0.5 - lo.y * 0.5) * h).ceil() + 1.0).clamp(0.0, h - 1.0) as u32;
        (y0 / TILE..=y1 / TILE).all(|ty| {
            let row = (ty * self.tiles_x + x0 / TILE) as usize..=(ty * self.tiles_x + x1 / TILE) as usize;
            self.tiles[row].iter().all(|t| z_min >= t.z_max)
        })
    }

    /// Runs all recorded work.
    pub fn flush(&mut self) {
        if self.dirty.is_empty() && self.resolved == self.queries.len() {
            return;
        }
        let work = Work {
            query_tris: &self.query_tris,
            draw_tris: &self.draw_tris,
            shading: &self.shading,
            queries: &self.queries,
            gbuffer: self.channels.gbuffer,
            ids: self.channels.ids || self.channels.gbuffer,
            kernels: self.kernels,
        };
        // Tiles run independently, so running a few on this thread gives the same result
        // as spreading many over the pool, without its dispatch cost.
        if self.dirty.len() <= 4 {
            for &i in &self.dirty {
                self.tiles[i as usize].run(&self.bins[i as usize], &work);
            }
        } else {
            // One task a tile: a frame's work can sit in a few neighbouring tiles (a city
            // street: 51% of the tile time in 12 of 48), and rayon's default split ran
            // such a range on one thread whenever that thread came back to it first.
            let runs: Vec<_> = self.tiles.iter_mut().zip(&self.bins).filter(|(_, b)| !b.is_empty()).collect();
            runs.into_par_iter().with_max_len(1).for_each(|(t, b)| t.run(b, &work));
        }
        let first = self.resolved;
        let mut counts = vec![Counts::default(); self.queries.len() - first];
        for &i in &self.dirty {
            let t = &mut self.tiles[i as usize];
            for &(q, n) in &t.query_counts {
                counts[q as usize - first].covered += n.covered;
                counts[q as usize - first].passed += n.passed;
            }
            for &(d, n) in &t.draw_counts {
                let c = &mut self.draws[d as usize];
                c.covered += n.covered;
                c.passed += n.passed;
            }
            t.query_counts.clear();
            t.draw_counts.clear();
            self.bins[i as usize].clear();
            self.stats += std::mem::take(&mut t.stats);
        }
        self.dirty.clear();
        self.draw_tris.clear();
        self.shading.clear();
        for (q, n) in self.queries[first..].iter_mut().zip(counts) {
            q.counts = n;
            q.result = Some(match q.mode {
                QueryMode::Count => n.passed,
                QueryMode::Any => (n.passed > 0) as u64,
            });
        }
        self.resolved = self.queries.len();
    }

    /// The result of a query, flushing first if it has not run yet.
    pub fn result(&mut self, q: QueryId) -> u64 {
        if self.queries[q.0 as usize].result.is_none() {
            self.flush();
        }
        self.queries[q.0 as usize].result.unwrap_or(0)
    }

    /// What a query rasterized and counted (flushes if needed).
    pub fn query_counts(&mut self, q: QueryId) -> Counts {
        self.result(q);
        self.queries[q.0 as usize].counts
    }

    /// Counters so far this frame (flushes).
    pub fn stats(&mut self) -> RasterStats {
        self.flush();
        self.stats
    }

    /// The frame's buffers, row-major (flushes).
    pub fn frame(&mut self) -> Frame {
        self.flush();
        let n = (self.width * self.height) as usize;
        let full = self.channels.gbuffer;
        let ids = self.channels.ids || full;
        let sized = |on: bool| if on { n } else { 0 };
        Frame {
            width: self.width,
            height: self.height,
            depth: self.gather(n, |t| &t.depth),
            ids: self.gather(sized(ids), |t| &t.ids),
            linear_depth: self.gather(sized(full), |t| &t.linear_depth),
            normal: self.gather(sized(full), |t| &t.normal),
            material: self.gather(sized(full), |t| &t.material),
            motion: self.gather(sized(full), |t| &t.motion),
        }
    }

    /// One buffer of the frame in row-major order (`n` = 0 for a buffer not kept),
    /// copied from the tiles a row of tiles at a time, in parallel.
    fn gather<T: Copy + Default + Send + Sync>(&self, n: usize, buffer: impl Fn(&Tile) -> &[T] + Sync) -> Vec<T> {
        if n == 0 {
            return Vec::new();
        }
        // Initialised in parallel too: `vec!` alone was a serial part of the frame.
        let mut out = Vec::with_capacity(n);
        out.par_extend(rayon::iter::repeat_n(T::default(), n));
        let (w, tiles_x) = (self.width as usize, self.tiles_x as usize);
        out.par_chunks_mut(w * TILE as usize).zip(self.tiles.par_chunks(tiles_x)).for_each(|(rows, tiles)| {
            for t in tiles {
                let src = buffer(t);
                for y in 0..t.h as usize {
                    let (dst, len) = (y * w + t.x0 as usize, t.w as usize);
                    rows[dst..dst + len].copy_from_slice(&src[y * len..(y + 1) * len]);
                }
            }
        });
        out
    }

    /// Appends work to a tile's bin, remembering the tile for the next flush.
    fn bin(&mut self, tile: usize, item: Item) {
        Bins { bins: &mut self.bins, dirty: &mut self.dirty, tiles_x: self.tiles_x }.push(tile, item);
    }

    /// Sets up the front faces of a box's triangles into the query arena. A box inside
    /// the frustum skips the clipper, its corners projected once (as a draw's vertices).
    fn push_query_box(&mut self, b: &Aabb) {
        let c = b.corners().map(|p| ClipVertex { pos: self.view_proj * p.extend(1.0), attr: [0.0; 3] });
        let inside = c.iter().all(|v| outcode(v.pos) == 0);
        let projected = inside.then(|| c.map(|v| project(&v, self.width, self.height)));
        // Query boxes do not count as drawn triangles.
        let mut uncounted = RasterStats::default();
        let ctx = SetupContext { gbuffer: false, ..self.context(true) };
        let (mut poly, mut poly_projected) =
            (std::mem::take(&mut self.scratch.poly), std::mem::take(&mut self.scratch.poly_projected));
        for q in BOX_QUADS {
            for [i, j, k] in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
                let p = projected.as_ref().map(|p| [&p[i], &p[j], &p[k]]);
                let (tri, tris) = ([&c[i], &c[j], &c[k]], &mut self.query_tris);
                let clip = (&mut poly, &mut poly_projected);
                setup_triangle(&ctx, tri, p, clip, &mut uncounted, |st, _, _| tris.push(st));
            }
        }
        (self.scratch.poly, self.scratch.poly_projected) = (poly, poly_projected);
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

/// Triangles of a mesh set up between two binnings: small enough that the new part of
/// the arena is still in cache when it is binned.
const SETUP_CHUNK: usize = 256;

/// Vertices transformed at a time (see `setup_draw`).
const VERTEX_CHUNK: usize = 1024;

/// The tiles' bins, as binning writes them.
struct Bins<'a> {
    bins: &'a mut [Vec<Item>],
    dirty: &'a mut Vec<u32>,
    tiles_x: u32,
}

impl Bins<'_> {
    /// Appends work to a tile's bin, remembering the tile for the next flush.
    #[inline]
    fn push(&mut self, tile: usize, item: Item) {
        let bin = &mut self.bins[tile];
        if bin.is_empty() {
            self.dirty.push(tile as u32);
        }
        bin.push(item);
    }

    /// Bins `tris[first..]` (indices into the frame's arena) into every tile their
    /// bounding boxes touch.
    fn add(&mut self, tris: &[ScreenTri], first: usize) {
        for (i, st) in tris.iter().enumerate().skip(first) {
            for tile in tiles_of(st, self.tiles_x) {
                self.push(tile, Item::draw(i as u32, st));
            }
        }
    }
}

/// One draw call for [`Rasterizer::draw_many`].
#[derive(Clone, Copy, Debug)]
pub struct DrawCall<'a> {
    pub mesh: &'a Mesh,
    pub model: Mat4,
    /// The previous frame's transform of a dynamic object (motion vectors).
    pub previous: Option<Mat4>,
    pub object: u32,
    pub material: u32,
}

/// What triangle setup needs of the rasterizer, shared by setup threads.
#[derive(Clone, Copy, Debug)]
struct SetupContext {
    view_proj: Mat4,
    width: u32,
    height: u32,
    gbuffer: bool,
    cull_back: bool,
}

/// Reused buffers of one setup thread.
#[derive(Default)]
struct SetupScratch {
    verts: Vec<ClipVertex>,
    outcodes: Vec<u8>,
    /// The vertices projected, for triangles that need no clipping.
    projected: Vec<Projected>,
    poly: Vec<ClipVertex>,
    poly_projected: Vec<Projected>,
}

/// A chunk of draw calls' triangles binned as they were set up (by index into the
/// chunk's triangles), and the tiles they touched.
#[derive(Default)]
struct ChunkBins {
    bins: Vec<Vec<Item>>,
    touched: Vec<u32>,
}

impl ChunkBins {
    /// Empties it for a frame of `tiles` tiles, keeping its buffers.
    fn clear(&mut self, tiles: usize) {
        for &t in &self.touched {
            self.bins[t as usize].clear();
        }
        self.touched.clear();
        self.bins.resize_with(tiles, Vec::new);
    }
}

/// Triangles set up from draw calls, waiting to be binned.
#[derive(Default)]
struct SetUp {
    tris: Vec<ScreenTri>,
    /// One per triangle for G-buffer draws, else empty.
    shading: Vec<Shading>,
    stats: RasterStats,
}

impl SetUp {
    /// Empties it for reuse, keeping its buffers.
    fn clear(&mut self) {
        self.tris.clear();
        self.shading.clear();
        self.stats = RasterStats::default();
    }
}

/// Transforms a draw call's vertices and sets up its triangles into `out`.
/// `on_chunk(tris, first)` is called whenever triangles from `first` on are new (every
/// [`SETUP_CHUNK`] of the mesh's triangles and at the end).
fn setup_draw(
    ctx: &SetupContext,
    call: &DrawCall<'_>,
    draw: u32,
    scratch: &mut SetupScratch,
    out: &mut SetUp,
    mut on_chunk: impl FnMut(&[ScreenTri], usize),
) {
    let (mesh, model) = (call.mesh, call.model);
    let mvp = ctx.view_proj * model;
    scratch.verts.clear();
    scratch.outcodes.clear();
    scratch.projected.clear();
    let mut first = out.tris.len();
    // Triangles inside the frustum wait to be set up four at a time (depth and id draws;
    // G-buffer draws, which need each triangle's attributes, take them one by one).
    let mut pending = Pending::default();
    for (n, t) in mesh.triangles.iter().enumerate() {
        if n % SETUP_CHUNK == 0 {
            pending.flush(ctx, &scratch.projected, call.object, draw, out);
            if out.tris.len() > first {
                on_chunk(&out.tris, first);
                first = out.tris.len();
            }
        }
        let top = t[0].max(t[1]).max(t[2]) as usize;
        if top >= mesh.positions.len() {
            out.stats.nan_triangles += 1;
            continue;
        }
        // Vertices are transformed as the triangles first reach them, a chunk at a time,
        // so that with the usual ascending indices they are still in cache when used.
        if top >= scratch.verts.len() {
            let end = (top + 1).next_multiple_of(VERTEX_CHUNK).min(mesh.positions.len());
            let start = scratch.verts.len();
            transform_classify_project(
                &mesh.positions[start..end],
                &mvp,
                (ctx.width, ctx.height),
                &mut scratch.verts,
                &mut scratch.outcodes,
                &mut scratch.projected,
            );
            if let (Some(prev), true) = (call.previous, ctx.gbuffer) {
                for (v, &p) in scratch.verts[start..].iter_mut().zip(&mesh.positions[start..end]) {
                    v.attr = (prev.transform_point3(p) - model.transform_point3(p)).to_array();
                }
            }
        }
        let codes = t.map(|i| scratch.outcodes[i as usize]);
        // All three corners beyond one frustum plane: no sample can be covered.
        if codes[0] & codes[1] & codes[2] & FRUSTUM != 0 {
            out.stats.triangles += 1;
            continue;
        }
        let any = codes[0] | codes[1] | codes[2];
        // Inside and finite: set up with the vertices' projections, in fours.
        if any == 0 && !ctx.gbuffer {
            if pending.push(*t) {
                pending.flush(ctx, &scratch.projected, call.object, draw, out);
            }
            continue;
        }
        pending.flush(ctx, &scratch.projected, call.object, draw, out);
        // References, not copies: copying the small structs through the stack cost
        // store-forwarding stalls (written in 8-byte parts, read in 16).
        let tri = t.map(|i| &scratch.verts[i as usize]);
        let inside = any & FRUSTUM == 0;
        // Inside the viewport's frustum is inside the clipper's guard band: no clipping,
        // and the vertices' projections are those computed with their transforms.
        let projected = inside.then(|| t.map(|i| &scratch.projected[i as usize]));
        let normal = if ctx.gbuffer {
            let [a, b, c] = t.map(|i| model.transform_point3(mesh.positions[i as usize]));
            (b - a).cross(c - a).normalize_or_zero()
        } else {
            Vec3::ZERO
        };
        let (tris, shading) = (&mut out.tris, &mut out.shading);
        let clip = (&mut scratch.poly, &mut scratch.poly_projected);
        setup_triangle(ctx, tri, projected, clip, &mut out.stats, |mut st, p, v| {
            st.object = call.object;
            st.draw = draw;
            tris.push(st);
            if ctx.gbuffer {
                shading.push(Shading {
                    object: call.object,
                    material: call.material,
                    normal,
                    planes: attr_planes(p, v),
                    dynamic: call.previous.is_some(),
                });
            }
        });
    }
    pending.flush(ctx, &scratch.projected, call.object, draw, out);
    if out.tris.len() > first {
        on_chunk(&out.tris, first);
    }
}

/// Triangles inside the frustum (finite, needing no clipping), by their vertex indices,
/// waiting to be set up together.
#[derive(Default)]
struct Pending {
    tris: [[u32; 3]; 4],
    n: usize,
}

impl Pending {
    /// Adds a triangle; true when four are waiting.
    #[inline]
    fn push(&mut self, t: [u32; 3]) -> bool {
        self.tris[self.n] = t;
        self.n += 1;
        self.n == 4
    }

    /// Sets up the waiting triangles in order (four at a time, fewer one by one) from the
    /// draw's vertex `projected`ions, into `out`.
    fn flush(&mut self, ctx: &SetupContext, projected: &[Projected], object: u32, draw: u32, out: &mut SetUp) {
        let p = |t: &[u32; 3]| t.map(|i| &projected[i as usize]);
        out.stats.triangles += self.n as u64;
        if self.n == 4 {
            let t = &self.tris;
            // Written out: `array::map` here was a call of its own.
            let four = [p(&t[0]), p(&t[1]), p(&t[2]), p(&t[3])];
            let culled = setup_projected4(four, ctx.width, ctx.height, ctx.cull_back, (object, draw), &mut out.tris);
            out.stats.culled_triangles += culled as u64;
        } else {
            for t in &self.tris[..self.n] {
                let culled = setup_appending(p(t), ctx.width, ctx.height, ctx.cull_back, (object, draw), &mut out.tris);
                out.stats.culled_triangles += culled as u64;
            }
        }
        self.n = 0;
    }
}

/// Clips and sets up one triangle, handing each resulting screen triangle to `emit` with
/// the projections and vertices it came from.
/// `projected`: the vertices' projections when the triangle needs no clipping; `clip`
/// holds the clipped polygon and its projections otherwise.
fn setup_triangle(
    ctx: &SetupContext,
    tri: [&ClipVertex; 3],
    projected: Option<[&Projected; 3]>,
    clip: (&mut Vec<ClipVertex>, &mut Vec<Projected>),
    stats: &mut RasterStats,
    mut emit: impl FnMut(ScreenTri, [&Projected; 3], [&ClipVertex; 3]),
) {
    stats.triangles += 1;
    if tri.iter().any(|v| !v.pos.is_finite()) {
        stats.nan_triangles += 1;
        return;
    }
    let (poly, proj) = clip;
    let corners = match projected {
        Some(_) => 3,
        None => {
            clip_triangle(tri.map(|v| *v), guard(ctx.width, ctx.height), poly);
            proj.clear();
            proj.extend(poly.iter().map(|v| project(v, ctx.width, ctx.height)));
            poly.len()
        }
    };
    for k in 1..corners.saturating_sub(1) {
        let (p, v) = match projected {
            Some(p) => (p, tri),
            None => ([&proj[0], &proj[k], &proj[k + 1]], [&poly[0], &poly[k], &poly[k + 1]]),
        };
        match setup_projected(p, ctx.width, ctx.height, ctx.cull_back) {
            Ok(st) => emit(st, p, v),
            Err(Rejected::BackFacing) => stats.culled_triangles += 1,
            Err(Rejected::Degenerate | Rejected::Offscreen) => {}
        }
    }
}

/// The tiles a triangle's bounding box touches.
fn tiles_of(t: &ScreenTri, tiles_x: u32) -> impl Iterator<Item = usize> {
    let [x0, y0, x1, y1] = t.bbox;
    let (tx0, ty0) = (x0 as u32 / TILE, y0 as u32 / TILE);
    let (tx1, ty1) = ((x1 as u32 - 1) / TILE, (y1 as u32 - 1) / TILE);
    (ty0..=ty1).flat_map(move |ty| (tx0..=tx1).map(move |tx| (ty * tiles_x + tx) as usize))
}

/// Box faces as corner quads (bit 0 = x, bit 1 = y, bit 2 = z), counter-clockwise from
/// outside, so back-face culling leaves the faces toward the eye.
const BOX_QUADS: [[usize; 4]; 6] = [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]];

/// What the tiles of one flush read.
struct Work<'a> {
    query_tris: &'a [ScreenTri],
    draw_tris: &'a [ScreenTri],
    shading: &'a [Shading],
    queries: &'a [Query],
    ids: bool,
    gbuffer: bool,
    kernels: Kernels,
}

/// How many bin entries ahead a tile prefetches its draw triangles: the bins scatter
/// them over the frame's arena, beyond what the hardware prefetcher predicts.
const PREFETCH_AHEAD: usize = 8;

/// Asks the cache for the triangle at `t` (a hint; it changes no result).
#[inline(always)]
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
    fn run(&mut self, bin: &[Item], work: &Work<'_>) {
        for (j, &Item { item, z_min }) in bin.iter().enumerate() {
            if let Some(ahead) = bin.get(j + PREFETCH_AHEAD) {
                // One hidden by the bound as it is now will be hidden when it comes.
                if ahead.item & QUERY_BIT == 0 && ahead.z_min < self.z_max {
                    prefetch(&work.draw_tris[ahead.item as usize]);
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
                self.draw(&work.draw_tris[item as usize], work, item);
            }
        }
        // The bound is part of drawing (as a GPU keeps its hierarchical z), done here
        // while the tile is in cache and in parallel, not by the next query.
        self.refresh_bounds();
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

    fn draw(&mut self, t: &ScreenTri, work: &Work<'_>, item: u32) {
        let Some([x0, y0, x1, y1]) = self.span(t) else {
            return;
        };
        if work.gbuffer {
            return self.draw_gbuffer(t, &work.shading[item as usize], [x0, y0, x1, y1]);
        }
        let ids = work.ids;
        if let Some((b, start)) = self.block(t, [x0, y0, x1, y1]) {
            let stride = self.w as usize;
            let depth = &mut self.depth[start..];
            let ids = ids.then(|| (&mut self.ids[start..], t.object));
            let (near, far) = t.z.range_over([x0, y0, x1, y1]);
            let k = work.kernels;
            let c = if k.fills_faster() && (far as f32) < self.z_low {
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
