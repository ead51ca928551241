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

use crate::aabb::{Aabb, BOX_TRIANGLES};
use crate::arena::{Arena, SLAB_LEN};
use crate::block::Kernels;
use crate::clip::{guard, outcode, ClipVertex, MAX_FAN};
use crate::corner_bounds::{corner_bounds, CornerBounds};
pub use crate::draw_call::DrawCall;
use crate::draw_call::{setup_draw, setup_triangle, tiles_of, Bins, ChunkBins, SetUp, SetupContext, SetupScratch};
use crate::setup::{depth_below_vertices, doubled_area, project, ScreenTri};
use crate::setup_batch::setup_projected4;
use crate::tile::{Item, Tile, Work};
use crate::Mesh;
use glam::{Mat4, Vec3, Vec4};
use rayon::prelude::*;

/// Tile side in pixels. Larger tiles split fewer triangles into several blocks (each
/// with its own setup and partly empty groups at the cut); at 128 a tile's depth buffer
/// (64 KiB) stays in a core's second-level cache while the tile runs.
pub const TILE: u32 = 128;
/// The depth of pixels no draw has covered (the far plane); no drawn depth exceeds it,
/// since the LESS test writes only depths nearer than what a pixel holds.
pub const CLEAR_DEPTH: f32 = 1.0;
/// Object id of pixels no draw has covered.
pub const NO_OBJECT: u32 = u32::MAX;
/// Marks a bin entry as a query (else it is a draw triangle).
pub(crate) const QUERY_BIT: u32 = 1 << 31;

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

/// A recorded query: its box triangles in the query arena, its nearest depth, and once
/// run, its result.
#[derive(Clone, Debug)]
pub(crate) struct Query {
    pub tris: std::ops::Range<u32>,
    pub z_min: f32,
    pub mode: QueryMode,
    pub result: Option<u64>,
    counts: Counts,
}

/// Triangles of one part of a draw call set up by one task: a mesh with more is cut into
/// parts, so that a single large draw is set up on every thread too.
const PART: usize = 4096;

/// Parts (calls, or parts of large ones) a task of [`Rasterizer::draw_many`] sets up at most.
const CHUNK_PARTS: usize = 32;

// A chunk (under two parts' triangles, see `parts_and_chunks`) fits a slab of the arena
// however its triangles are clipped.
const _: () = assert!(MAX_FAN * (2 * PART - 1) <= SLAB_LEN);

/// Triangles `tris` of call `call`, set up by one task.
struct Part {
    call: usize,
    tris: std::ops::Range<usize>,
}

/// `v.floor()` without a library call: x86-64's baseline has no rounding instruction,
/// and the calls cost the rectangle test a tenth of its instructions. Exact for
/// |v| < 2³¹ (the guard band keeps a tested box's rectangle far inside).
#[inline(always)]
fn floor(v: f32) -> f32 {
    let t = v as i32 as f32;
    if t > v {
        t - 1.0
    } else {
        t
    }
}

/// `v.ceil()` without a library call, as [`floor`].
#[inline(always)]
fn ceil(v: f32) -> f32 {
    let t = v as i32 as f32;
    if t < v {
        t + 1.0
    } else {
        t
    }
}

/// The parts of `calls` in order, and the chunks of parts each task sets up: up to
/// [`CHUNK_PARTS`] parts, fewer once they have [`PART`] triangles.
fn parts_and_chunks(calls: &[DrawCall<'_>]) -> (Vec<Part>, Vec<std::ops::Range<usize>>) {
    let mut parts = Vec::with_capacity(calls.len());
    for (call, c) in calls.iter().enumerate() {
        let n = c.mesh.triangles.len();
        parts.extend((0..n.div_ceil(PART).max(1)).map(|k| Part { call, tris: k * PART..((k + 1) * PART).min(n) }));
    }
    let mut chunks = Vec::new();
    let (mut start, mut tris) = (0, 0);
    for (j, part) in parts.iter().enumerate() {
        tris += part.tris.len();
        if j + 1 - start == CHUNK_PARTS || tris >= PART {
            chunks.push(start..j + 1);
            (start, tris) = (j + 1, 0);
        }
    }
    if start < parts.len() {
        chunks.push(start..parts.len());
    }
    (parts, chunks)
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
    arena: Arena,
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
    /// Where every corner of a query box lies within in NDC (x, y, z) for the clipper to
    /// leave its faces whole: the guard band and the far plane, less 2⁻²⁰ of them, more
    /// than the quotients' rounding (the rectangle test's condition).
    unclipped_ndc: Vec4,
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
        let tiles: Vec<Tile> = (0..tx * ty)
            .map(|i| {
                let (x0, y0) = ((i % tx) * TILE, (i / tx) * TILE);
                let (w, h) = (TILE.min(width - x0), TILE.min(height - y0));
                Tile::new(x0 as i32, y0 as i32, w as i32, h as i32, channels)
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
            arena: Arena::default(),
            queries: Vec::new(),
            resolved: 0,
            dirty: Vec::new(),
            draws: Vec::new(),
            stats: RasterStats::default(),
            scratch: SetupScratch::default(),
            setups: Vec::new(),
            kernels: Kernels::detect(),
            unclipped_ndc: {
                let ((gx, gy), margin) = (guard(width, height), 1.0 - 1.0 / (1 << 20) as f32);
                Vec4::new(gx * margin, gy * margin, margin, f32::INFINITY)
            },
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

    /// Starts a frame: clears every buffer and forgets queries. A tile's buffers are
    /// cleared when it first runs (the clear then leaves them in cache for the draws
    /// that follow) or when the frame is read, not here.
    pub fn begin_frame(&mut self, view: Mat4, projection: Mat4) {
        self.view = view;
        self.view_proj = projection * view;
        self.query_tris.clear();
        self.arena.clear();
        self.queries.clear();
        self.resolved = 0;
        self.dirty.clear();
        self.bins.iter_mut().for_each(Vec::clear);
        self.draws.clear();
        self.stats = RasterStats::default();
        self.tiles.iter_mut().for_each(Tile::begin_frame);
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
        let call = DrawCall { mesh, model: *model, previous: previous_model.copied(), object, material };
        // A large mesh is set up in parts on every thread, as `draw_many` sets up calls;
        // one thread keeps a single pass, without the parts' binning into chunks first.
        if mesh.triangles.len() > PART && rayon::current_num_threads() > 1 {
            return self.draw_many(&[call], cull_back)[0];
        }
        let draw = DrawId(self.draws.len() as u32);
        self.draws.push(Counts::default());
        let ctx = self.context(cull_back);
        let n = mesh.triangles.len();
        let mut start = 0;
        while start < n {
            // As many triangles as the slab has room for, each clipped into a whole fan.
            let (k, room) = self.arena.slab_with_room(MAX_FAN * PART.min(n - start));
            let part = start..(start + room / MAX_FAN).min(n);
            start = part.end;
            // Set up straight into the slab and bin each chunk while it is in cache.
            let slab = self.arena.slab_mut(k);
            let mut out = SetUp {
                tris: std::mem::take(&mut slab.tris),
                shading: std::mem::take(&mut slab.shading),
                stats: RasterStats::default(),
            };
            let mut bins = Bins { bins: &mut self.bins, dirty: &mut self.dirty, tiles_x: self.tiles_x };
            setup_draw(&ctx, &call, part, draw.0, &mut self.scratch, &mut out, |tris, first| bins.add(tris, first, k));
            assert!(out.tris.len() <= SLAB_LEN, "a part beyond its slab's room");
            (slab.tris, slab.shading) = (out.tris, out.shading);
            self.stats += out.stats;
        }
        draw
    }

    /// Records many draws at once, in order; their triangles are set up in parallel
    /// (the result is the same as drawing them one by one, on any thread count).
    pub fn draw_many(&mut self, calls: &[DrawCall<'_>], cull_back: bool) -> Vec<DrawId> {
        let base = self.draws.len() as u32;
        self.draws.extend(calls.iter().map(|_| Counts::default()));
        let ctx = self.context(cull_back);
        let (parts, chunks) = parts_and_chunks(calls);
        self.set_up_chunks(&ctx, calls, &parts, &chunks, base);
        (base..base + calls.len() as u32).map(DrawId).collect()
    }

    /// Sets up `chunks` of `parts` of `calls` (draw `base` the first call) in parallel,
    /// then hands each chunk's triangles to the arena and its bins to the tiles'.
    fn set_up_chunks(
        &mut self,
        ctx: &SetupContext,
        calls: &[DrawCall<'_>],
        parts: &[Part],
        chunks: &[std::ops::Range<usize>],
        base: u32,
    ) {
        // The chunks' buffers are kept from frame to frame: allocated anew, they cost page
        // faults, reallocation copies and frees in every frame.
        let mut pool = std::mem::take(&mut self.setups);
        let n = chunks.len();
        if pool.len() < n {
            pool.resize_with(n, Default::default);
        }
        let (tiles, tiles_x) = (self.tiles.len(), self.tiles_x);
        // One task a chunk, as for the tiles: rayon's default split hands each thread a
        // few long runs of chunks, and a thread done early cannot take chunks from a run
        // the other is in (the city: the setup's wall time 2.4 ms above half its work).
        let tasks = chunks.par_iter().zip(pool[..n].par_iter_mut()).with_max_len(1);
        tasks.for_each(|(chunk, (out, scratch, local))| {
            out.clear();
            local.clear(tiles);
            // Binned as set up, while the triangles are in this thread's cache (the
            // G-buffer path bins in `distribute`), by place in the chunk (slab 0).
            let mut bins = Bins { bins: &mut local.bins, dirty: &mut local.touched, tiles_x };
            for Part { call, tris } in &parts[chunk.clone()] {
                setup_draw(ctx, &calls[*call], tris.clone(), base + *call as u32, scratch, out, |tris, first| {
                    if !ctx.gbuffer {
                        bins.add(tris, first, 0)
                    }
                });
            }
        });
        if self.channels.gbuffer {
            for (out, _, _) in &mut pool[..n] {
                self.distribute(out);
            }
        } else {
            self.distribute_bands(&mut pool[..n]);
        }
        self.setups = pool;
    }

    /// Hands the chunks' triangles to the arena and appends their bins to the tiles',
    /// in parallel over horizontal bands of tiles: each band takes, chunk after chunk,
    /// the entries of its tiles, so every tile's bin is the same as binning one triangle
    /// after the other (depth and id draws; the G-buffer keeps `distribute`).
    fn distribute_bands(&mut self, chunks: &mut [(SetUp, SetupScratch, ChunkBins)]) {
        let mut places = Vec::with_capacity(chunks.len());
        for (out, _, _) in chunks.iter_mut() {
            places.push(self.arena.take(&mut out.tris, &mut out.shading));
            self.stats += std::mem::take(&mut out.stats);
        }
        let tiles_x = self.tiles_x as usize;
        let rows = self.tiles.len() / tiles_x;
        let band_rows = rows.div_ceil(rayon::current_num_threads().max(1)).max(1);
        self.bins.par_chunks_mut(band_rows * tiles_x).enumerate().for_each(|(b, band)| {
            let tiles = b * band_rows * tiles_x..b * band_rows * tiles_x + band.len();
            for ((_, _, local), &(slab, first)) in chunks.iter().zip(&places) {
                for t in local.touched.iter().map(|&t| t as usize).filter(|t| tiles.contains(t)) {
                    let items =
                        local.bins[t].iter().map(|i| Item { item: Arena::index(slab, first + i.item as usize), ..*i });
                    band[t - tiles.start].extend(items);
                }
            }
        });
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

    /// Hands set-up triangles to the arena and bins them into the tiles, in order.
    fn distribute(&mut self, out: &mut SetUp) {
        let (slab, first) = self.arena.take(&mut out.tris, &mut out.shading);
        let mut bins = Bins { bins: &mut self.bins, dirty: &mut self.dirty, tiles_x: self.tiles_x };
        bins.add(&self.arena.slabs()[slab].tris, first, slab);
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

    /// The rectangle test of hierarchical z: whether the boxes' faces lie in tiles whose
    /// farthest depth is nearer than any depth their samples can get, so no sample passes.
    /// Depths only decrease, so a tile's bound is valid even with draws still pending (and
    /// a tile without pending work is fresh: each run ends with a refresh). Only boxes
    /// whose faces the clipper leaves whole are tested, and without setting them up: the
    /// corners' f32 quotients bound the faces' pixels (widened by a pixel) and, within
    /// 2⁻²² of their value, the vertices' depths; [`depth_below_vertices`] bounds how far
    /// the faces' planes round their samples below those, taken for the thinnest triangle
    /// setup can draw (a doubled area of one fixed-point unit) and, where that is too
    /// wide, for the thinnest of these faces.
    fn hidden_by_tile_bounds(&self, boxes: &[Aabb]) -> bool {
        // Every corner must be finite with w > 0 and z ≥ 0.
        let CornerBounds { finite, clip_lo, lo, hi } = corner_bounds(boxes, &self.view_proj);
        if !(finite && clip_lo.w > 0.0 && clip_lo.z >= 0.0) {
            return false;
        }
        if hi.max(-lo).cmpgt(self.unclipped_ndc).any() {
            return false;
        }
        let (w, h) = (self.width as f32, self.height as f32);
        // Pixel rectangle, widened by a pixel against rounding; y flips to screen rows.
        let (left, right) = ((lo.x * 0.5 + 0.5) * w, (hi.x * 0.5 + 0.5) * w);
        let (top, bottom) = ((0.5 - hi.y * 0.5) * h, (0.5 - lo.y * 0.5) * h);
        let x0 = (floor(left) - 1.0).clamp(0.0, w - 1.0) as u32;
        let x1 = (ceil(right) + 1.0).clamp(0.0, w - 1.0) as u32;
        let y0 = (floor(top) - 1.0).clamp(0.0, h - 1.0) as u32;
        let y1 = (ceil(bottom) + 1.0).clamp(0.0, h - 1.0) as u32;
        let mut farthest = f32::NEG_INFINITY;
        for ty in y0 / TILE..=y1 / TILE {
            let row = (ty * self.tiles_x + x0 / TILE) as usize..=(ty * self.tiles_x + x1 / TILE) as usize;
            // Plain compares: a bound is never NaN (`f32::max` would handle it).
            farthest = self.tiles[row].iter().fold(farthest, |m, t| if t.z_max > m { t.z_max } else { m });
        }
        let extent = [(right - left) as f64 + 2.0, (bottom - top) as f64 + 2.0];
        let reach = [left.abs().max(right.abs()) as f64 + 1.0, top.abs().max(bottom.abs()) as f64 + 1.0];
        let z_near = lo.z.min(1.0) as f64 * (1.0 - 1.0 / (1u64 << 22) as f64);
        // Rounded to nearest, a difference above `farthest` (an f32) is above it exactly.
        let hidden = |thinnest| z_near - depth_below_vertices(thinnest, extent, reach) > farthest as f64;
        // The bound for the thinnest face there can be first (it needs no face); where
        // that is too wide, the bound for the thinnest these boxes have.
        hidden(1) || (z_near > farthest as f64 && hidden(self.thinnest_face(boxes)))
    }

    /// The least doubled area (fixed point) of the triangles setup draws of the boxes'
    /// faces (front-facing, not degenerate), their corners projected as setup projects
    /// them; `i64::MAX` if there is none.
    fn thinnest_face(&self, boxes: &[Aabb]) -> i64 {
        let mut thinnest = i64::MAX;
        for b in boxes {
            let p = b
                .clip_corners(&self.view_proj)
                .map(|pos| project(&ClipVertex { pos, attr: [0.0; 3] }, self.width, self.height));
            for [i, j, k] in BOX_TRIANGLES {
                // Negative for a face toward the eye.
                let area = doubled_area([&p[i], &p[j], &p[k]]);
                if area < 0 {
                    thinnest = thinnest.min(-area);
                }
            }
        }
        thinnest
    }

    /// Runs all recorded work.
    pub fn flush(&mut self) {
        if self.dirty.is_empty() && self.resolved == self.queries.len() {
            return;
        }
        let work = Work {
            query_tris: &self.query_tris,
            draw: self.arena.slabs(),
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
        self.arena.clear();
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
        self.tiles.par_iter_mut().for_each(Tile::clear_buffers);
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
    /// the frustum skips the clipper, its corners projected once (as a draw's vertices)
    /// and its twelve triangles set up four at a time.
    fn push_query_box(&mut self, b: &Aabb) {
        let c = b.clip_corners(&self.view_proj).map(|pos| ClipVertex { pos, attr: [0.0; 3] });
        let ctx = SetupContext { gbuffer: false, ..self.context(true) };
        if c.iter().all(|v| outcode(v.pos) == 0) {
            let p = c.map(|v| project(&v, self.width, self.height));
            let tri = |t: usize| BOX_TRIANGLES[t].map(|i| &p[i]);
            // Not drawn by an object or a draw call: what the one-at-a-time setup leaves.
            let none = (u32::MAX, u32::MAX);
            for t in (0..BOX_TRIANGLES.len()).step_by(4) {
                let four = [tri(t), tri(t + 1), tri(t + 2), tri(t + 3)];
                setup_projected4(four, ctx.width, ctx.height, ctx.cull_back, none, &mut self.query_tris);
            }
            return;
        }
        // Query boxes do not count as drawn triangles.
        let mut uncounted = RasterStats::default();
        let (mut poly, mut poly_projected) =
            (std::mem::take(&mut self.scratch.poly), std::mem::take(&mut self.scratch.poly_projected));
        for [i, j, k] in BOX_TRIANGLES {
            let (tri, tris) = ([&c[i], &c[j], &c[k]], &mut self.query_tris);
            let clip = (&mut poly, &mut poly_projected);
            setup_triangle(&ctx, tri, None, clip, &mut uncounted, |st, _, _| tris.push(st));
        }
        (self.scratch.poly, self.scratch.poly_projected) = (poly, poly_projected);
    }
}

#[cfg(test)]
mod tests {
    use super::{ceil, floor};
    use crate::test_rng::Lcg;

    #[test]
    fn floor_and_ceil_match_the_library() {
        let mut rng = Lcg::new(7);
        let mut values = vec![0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 8_388_607.5, -8_388_607.5, 2.1e9, -2.1e9];
        for _ in 0..100_000 {
            let scale = [1.0, 100.0, 1e4, 1e7, 2e9][rng.high() as usize % 5];
            values.push((rng.unit() * 2.0 - 1.0) as f32 * scale);
            values.push((rng.high() % 4_000) as f32 - 2_000.0);
        }
        values.extend(
            [1.0f32, 100.0, 4096.0].iter().flat_map(|&v| [v.next_up(), v.next_down(), -v.next_up(), -v.next_down()]),
        );
        for v in values {
            assert_eq!(floor(v), v.floor(), "floor({v})");
            assert_eq!(ceil(v), v.ceil(), "ceil({v})");
        }
    }
}
