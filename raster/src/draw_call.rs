//! A draw call's way into the tiles' bins: its vertices transformed, classified and
//! projected a chunk at a time, its triangles clipped (only those crossing the frustum)
//! and set up (those inside four at a time), and each chunk of set-up triangles binned
//! into the tiles its bounding boxes touch while it is still in cache.

use crate::arena::Arena;
use crate::clip::{clip_triangle, guard, ClipVertex, FRUSTUM};
use crate::rasterizer::{RasterStats, TILE};
use crate::setup::{attr_planes, project, setup_projected, AttrPlanes, Projected, Rejected, ScreenTri};
use crate::setup_batch::{setup_appending, setup_projected4, transform_classify_project};
use crate::tile::Item;
use crate::Mesh;
use glam::{Mat4, Vec3};
use std::ops::Range;

/// Per-triangle data a G-buffer write needs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shading {
    pub object: u32,
    pub material: u32,
    pub normal: Vec3,
    pub planes: AttrPlanes,
    pub dynamic: bool,
}

/// Triangles of a mesh set up between two binnings: small enough that the new part of
/// the arena is still in cache when it is binned.
const SETUP_CHUNK: usize = 256;

/// Vertices transformed at a time (see `setup_draw`).
const VERTEX_CHUNK: usize = 1024;

/// The tiles' bins, as binning writes them.
pub(crate) struct Bins<'a> {
    pub bins: &'a mut [Vec<Item>],
    pub dirty: &'a mut Vec<u32>,
    pub tiles_x: u32,
}

impl Bins<'_> {
    /// Appends work to a tile's bin, remembering the tile for the next flush.
    #[inline]
    pub fn push(&mut self, tile: usize, item: Item) {
        let bin = &mut self.bins[tile];
        if bin.is_empty() {
            self.dirty.push(tile as u32);
        }
        bin.push(item);
    }

    /// Bins `tris[first..]`, slab `slab` of the frame's arena, into every tile their
    /// bounding boxes touch (out of line: inlined into a single draw's setup loop, it
    /// cost that loop more instructions than the call saves).
    #[inline(never)]
    pub fn add(&mut self, tris: &[ScreenTri], first: usize, slab: usize) {
        for (i, st) in tris.iter().enumerate().skip(first) {
            for tile in tiles_of(st, self.tiles_x) {
                self.push(tile, Item::draw(Arena::index(slab, i), st));
            }
        }
    }
}

/// One draw call for [`Rasterizer::draw_many`](crate::Rasterizer::draw_many).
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
pub(crate) struct SetupContext {
    pub view_proj: Mat4,
    pub width: u32,
    pub height: u32,
    pub gbuffer: bool,
    pub cull_back: bool,
}

/// Reused buffers of one setup thread.
#[derive(Default)]
pub(crate) struct SetupScratch {
    verts: Vec<ClipVertex>,
    outcodes: Vec<u8>,
    /// The vertices projected, for triangles that need no clipping.
    projected: Vec<Projected>,
    pub poly: Vec<ClipVertex>,
    pub poly_projected: Vec<Projected>,
}

/// A chunk of draw calls' triangles binned as they were set up (by index into the
/// chunk's triangles), and the tiles they touched.
#[derive(Default)]
pub(crate) struct ChunkBins {
    pub bins: Vec<Vec<Item>>,
    pub touched: Vec<u32>,
}

impl ChunkBins {
    /// Empties it for a frame of `tiles` tiles, keeping its buffers.
    pub fn clear(&mut self, tiles: usize) {
        for &t in &self.touched {
            self.bins[t as usize].clear();
        }
        self.touched.clear();
        self.bins.resize_with(tiles, Vec::new);
    }
}

/// Triangles set up from draw calls, waiting to be binned.
#[derive(Default)]
pub(crate) struct SetUp {
    pub tris: Vec<ScreenTri>,
    /// One per triangle for G-buffer draws, else empty.
    pub shading: Vec<Shading>,
    pub stats: RasterStats,
}

impl SetUp {
    /// Empties it for reuse, keeping its buffers.
    pub fn clear(&mut self) {
        self.tris.clear();
        self.shading.clear();
        self.stats = RasterStats::default();
    }
}

/// Transforms a draw call's vertices and sets up the triangles `part` of its mesh into
/// `out`. `on_chunk(tris, first)` is called whenever triangles from `first` on are new
/// (every [`SETUP_CHUNK`] of the part's triangles and at the end).
// Inlined into its two callers, as when they shared a module (4 instructions a triangle).
#[inline]
pub(crate) fn setup_draw(
    ctx: &SetupContext,
    call: &DrawCall<'_>,
    part: Range<usize>,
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
    let triangles = &mesh.triangles[part.clone()];
    // The scratch arrays hold the vertices from `base` on: a later part of a large mesh
    // starts with its own least vertex, not with the mesh's first.
    let base = if part.start == 0 { 0 } else { triangles.iter().flatten().copied().min().unwrap_or(0) };
    let positions = &mesh.positions[(base as usize).min(mesh.positions.len())..];
    let mut first = out.tris.len();
    // Triangles inside the frustum wait to be set up four at a time (depth and id draws;
    // G-buffer draws, which need each triangle's attributes, take them one by one).
    let mut pending = Pending::default();
    for (n, t) in triangles.iter().enumerate() {
        if n % SETUP_CHUNK == 0 {
            pending.flush(ctx, &scratch.projected, call.object, draw, out);
            if out.tris.len() > first {
                on_chunk(&out.tris, first);
                first = out.tris.len();
            }
        }
        // No index is below `base`, the least of them.
        let t = &t.map(|i| i - base);
        let top = t[0].max(t[1]).max(t[2]) as usize;
        if top >= positions.len() {
            out.stats.nan_triangles += 1;
            continue;
        }
        // Vertices are transformed as the triangles first reach them, a chunk at a time,
        // so that with the usual ascending indices they are still in cache when used.
        if top >= scratch.verts.len() {
            let end = (top + 1).next_multiple_of(VERTEX_CHUNK).min(positions.len());
            let start = scratch.verts.len();
            transform_classify_project(
                &positions[start..end],
                &mvp,
                (ctx.width, ctx.height),
                &mut scratch.verts,
                &mut scratch.outcodes,
                &mut scratch.projected,
            );
            if let (Some(prev), true) = (call.previous, ctx.gbuffer) {
                for (v, &p) in scratch.verts[start..].iter_mut().zip(&positions[start..end]) {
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
            let [a, b, c] = t.map(|i| model.transform_point3(positions[i as usize]));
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
pub(crate) fn setup_triangle(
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
pub(crate) fn tiles_of(t: &ScreenTri, tiles_x: u32) -> impl Iterator<Item = usize> {
    let [x0, y0, x1, y1] = t.bbox;
    let (tx0, ty0) = (x0 as u32 / TILE, y0 as u32 / TILE);
    let (tx1, ty1) = ((x1 as u32 - 1) / TILE, (y1 as u32 - 1) / TILE);
    (ty0..=ty1).flat_map(move |ty| (tx0..=tx1).map(move |tx| (ty * tiles_x + tx) as usize))
}
