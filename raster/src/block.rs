//! The inner loop for small triangles: the part of the triangle's bounding box inside a
//! tile, walked in groups of eight pixels from its left edge, with edge functions in
//! 32-bit lanes, so a group costs a handful of vector instructions and a row only a
//! few additions (no per-row span estimate).
//!
//! A triangle is small when its unclipped bounding box of W × H pixels has
//! `2WH + 8H + W ≤ 32000` ([`is_small`]). Its edge coefficients are then at most `H·2^8`
//! and `W·2^8`, and at any sample a group reaches (up to 7 pixels beside the box and one
//! row below it) `|E| ≤ 2^16·(H(W + 8) + W(H + 1)) < 2^31`, so i32 arithmetic is exact.
//!
//! Depth is the same f64 expression as [`crate::setup::Plane::at`] (multiply, then add,
//! rounded to f32), so this path, the span kernels and the scalar twins agree bit for
//! bit. The vector kernels (AVX-512 for drawing where the CPU has it, else AVX2) are
//! chosen at run time; the scalar twins are what tests compare each of them against.

use crate::setup::Plane;
use crate::span::SpanCount;

/// Whether a triangle whose vertices span `dx` × `dy` in fixed point with `subpixel_bits`
/// is small (see the module documentation for why i32 edge values are then exact).
pub fn is_small(dx: i64, dy: i64, subpixel_bits: u32) -> bool {
    // Whole pixels, rounded up and widened by one.
    let (w, h) = ((dx >> subpixel_bits) + 2, (dy >> subpixel_bits) + 2);
    w <= 32000 && h <= 32000 && 2 * w * h + 8 * h + w <= 32000
}

/// Pixels per group.
pub const GROUP: usize = 8;

/// The most groups a block may have: a tile's width.
pub const MAX_GROUPS: usize = crate::rasterizer::TILE as usize / GROUP;

/// The most rows a block may have: a tile's height.
pub const MAX_ROWS: usize = crate::rasterizer::TILE as usize;

/// A small triangle's rectangle of groups inside one tile.
#[derive(Clone, Copy, Debug)]
pub struct Block {
    /// Edge values at the centre of the first pixel of the first group and row.
    pub edges: [i32; 3],
    /// Edge steps per pixel in x and per row in y.
    pub dx: [i32; 3],
    pub dy: [i32; 3],
    pub z: Plane,
    /// Screen position of the first pixel of the first group and row.
    pub px: i32,
    pub py: i32,
    pub groups: usize,
    pub rows: usize,
}

/// The scalar twins' walk: every sample of the block, its buffer index, whether it is
/// inside and its depth, row by row; `visit` returns whether to stop after this row.
#[inline(always)]
fn each_sample(b: &Block, stride: usize, mut visit: impl FnMut(usize, bool, f32), mut stop: impl FnMut() -> bool) {
    let mut row_e = b.edges;
    for r in 0..b.rows {
        let z_row = b.z.row(b.py + r as i32);
        for lane in 0..b.groups * GROUP {
            let e = std::array::from_fn::<i32, 3, _>(|k| row_e[k] + lane as i32 * b.dx[k]);
            let z = (b.z.a * ((b.px + lane as i32) as f64 + 0.5) + z_row) as f32;
            visit(r * stride + lane, (e[0] | e[1] | e[2]) >= 0, z);
        }
        if stop() {
            return;
        }
        row_e = std::array::from_fn(|k| row_e[k] + b.dy[k]);
    }
}

/// With `TEST` off, every covered sample passes (the fill twin).
fn depth_body<const TEST: bool>(
    b: &Block,
    depth: &mut [f32],
    stride: usize,
    mut ids: Option<(&mut [u32], u32)>,
) -> SpanCount {
    let mut c = SpanCount::default();
    each_sample(
        b,
        stride,
        |i, inside, z| {
            let pass = inside && (!TEST || z < depth[i]);
            if pass {
                depth[i] = z;
                if let Some((ids, id)) = ids.as_mut() {
                    ids[i] = *id;
                }
            }
            c.covered += inside as u32;
            c.passed += pass as u32;
        },
        || false,
    );
    c
}

/// With `DEPTH` off, every covered sample counts as passing (the caller knows the
/// block lies in front of everything in its tile).
fn count_body<const DEPTH: bool>(b: &Block, depth: &[f32], stride: usize, any: bool) -> SpanCount {
    let c = std::cell::Cell::new(SpanCount::default());
    each_sample(
        b,
        stride,
        |i, inside, z| {
            let mut n = c.get();
            n.covered += inside as u32;
            n.passed += (inside && (!DEPTH || z < depth[i])) as u32;
            c.set(n);
        },
        || any && c.get().passed > 0,
    );
    c.get()
}

/// The scalar twin of [`Kernels::depth_block`] (out of line: the dispatch, inlined into the
/// tile loop, stays small).
#[inline(never)]
pub fn depth_block_scalar(b: &Block, depth: &mut [f32], stride: usize, ids: Option<(&mut [u32], u32)>) -> SpanCount {
    depth_body::<true>(b, depth, stride, ids)
}

/// The scalar twin of [`Kernels::fill_block`]: every covered sample is written.
#[inline(never)]
pub fn fill_block_scalar(b: &Block, depth: &mut [f32], stride: usize, ids: Option<(&mut [u32], u32)>) -> SpanCount {
    depth_body::<false>(b, depth, stride, ids)
}

/// The scalar twin of [`Kernels::count_block`].
pub fn count_block_scalar(b: &Block, depth: &[f32], stride: usize, any: bool) -> SpanCount {
    count_body::<true>(b, depth, stride, any)
}

/// The scalar twin of [`Kernels::cover_block`].
pub fn cover_block_scalar(b: &Block, any: bool) -> SpanCount {
    count_body::<false>(b, &[], 0, any)
}

#[cfg(target_arch = "x86_64")]
mod avx2;

#[cfg(target_arch = "x86_64")]
mod avx512;

/// The vector extension the drawing kernels use, detected once for a whole flush: the
/// tile loop would otherwise test the CPU's features again for every block. Opaque, so
/// that only detection makes one (a kernel for extensions the CPU lacks is undefined
/// behaviour).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Kernels(Isa);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Isa {
    Scalar,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Kernels {
    /// The kernels drawing uses by default: AVX2 where the CPU has it, else the scalar
    /// twins. The AVX-512 set (`--kernels avx512`) is not the default: it has none of the
    /// AVX2 set's later steps (the fill path's and the tall blocks' column walks), and no
    /// machine of this project with AVX-512 has timed the two since.
    pub fn detect() -> Kernels {
        Kernels::named("avx2").unwrap_or(Kernels(Isa::Scalar))
    }

    /// The set's name: `scalar`, `avx2` or `avx512`.
    pub fn name(self) -> &'static str {
        match self.0 {
            Isa::Scalar => "scalar",
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => "avx2",
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => "avx512",
        }
    }

    /// The set named `name`, if this CPU runs it.
    pub fn named(name: &str) -> Option<Kernels> {
        Kernels::available().into_iter().find(|k| k.name() == name)
    }

    /// Every set of kernels this CPU runs, slowest first (tests compare each with the
    /// scalar twins).
    pub fn available() -> Vec<Kernels> {
        #[cfg_attr(not(target_arch = "x86_64"), allow(unused_mut))]
        let mut all = vec![Kernels(Isa::Scalar)];
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx2") && has!("popcnt") {
                all.push(Kernels(Isa::Avx2));
                if has!("avx512f") && has!("avx512vl") {
                    all.push(Kernels(Isa::Avx512));
                }
            }
        }
        all
    }

    /// Depth-tests and writes the block over `depth` (rows `stride` apart, starting at
    /// the block's first pixel), and over `ids` with `id` when given.
    ///
    /// # Panics
    /// If a buffer is shorter than the block reaches (a caller bug, not user data).
    #[inline(always)]
    pub fn depth_block(self, b: &Block, depth: &mut [f32], stride: usize, ids: Option<(&mut [u32], u32)>) -> SpanCount {
        assert_fits(b, stride, depth, &ids);
        match self.0 {
            // SAFETY: detection found the features; the lengths were checked above.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { avx512::depth_block(b, depth, stride, ids) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { avx2::depth_block(b, depth, stride, ids) },
            Isa::Scalar => depth_block_scalar(b, depth, stride, ids),
        }
    }

    /// Writes every covered sample of the block: for a block the caller knows lies in
    /// front of every depth it covers, where the result is that of
    /// [`Kernels::depth_block`] without its depth test (and, with AVX-512's masked
    /// stores, without reading the depth buffer).
    ///
    /// # Panics
    /// As [`Kernels::depth_block`].
    #[inline(always)]
    pub fn fill_block(self, b: &Block, depth: &mut [f32], stride: usize, ids: Option<(&mut [u32], u32)>) -> SpanCount {
        assert_fits(b, stride, depth, &ids);
        match self.0 {
            // SAFETY: detection found the features; the lengths were checked above.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { avx512::fill_block(b, depth, stride, ids) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { avx2::fill_block(b, depth, stride, ids) },
            Isa::Scalar => fill_block_scalar(b, depth, stride, ids),
        }
    }

    /// Counts the block's covered samples and those passing the depth test; with `any`,
    /// stops after the first row with a passing sample.
    ///
    /// # Panics
    /// If `depth` is shorter than the block reaches (a caller bug, not user data).
    pub fn count_block(self, b: &Block, depth: &[f32], stride: usize, any: bool) -> SpanCount {
        assert!(depth.len() >= reach(b, stride), "block beyond its buffer");
        match self.0 {
            // SAFETY: detection found AVX2 and POPCNT (also with AVX-512); the length
            // was checked above.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 | Isa::Avx512 => unsafe { avx2::count_block(b, depth, stride, any) },
            Isa::Scalar => count_block_scalar(b, depth, stride, any),
        }
    }

    /// Counts the block's covered samples, every one as passing: for a block the caller
    /// knows lies in front of every depth it covers. With `any`, as
    /// [`Kernels::count_block`].
    pub fn cover_block(self, b: &Block, any: bool) -> SpanCount {
        match self.0 {
            // SAFETY: detection found AVX2 and POPCNT; no buffer is read.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 | Isa::Avx512 => unsafe { avx2::cover_block(b, any) },
            Isa::Scalar => cover_block_scalar(b, any),
        }
    }
}

/// Panics if `depth` (or `ids`) is shorter than the block reaches: a caller bug, not
/// user data.
#[inline(always)]
fn assert_fits(b: &Block, stride: usize, depth: &[f32], ids: &Option<(&mut [u32], u32)>) {
    let n = reach(b, stride);
    assert!(b.groups <= MAX_GROUPS && b.rows <= MAX_ROWS, "block larger than a tile");
    assert!(depth.len() >= n && ids.as_ref().is_none_or(|v| v.0.len() >= n), "block beyond its buffer");
}

/// The buffer length a block needs.
#[inline(always)]
fn reach(b: &Block, stride: usize) -> usize {
    if b.rows == 0 || b.groups == 0 {
        0
    } else {
        (b.rows - 1) * stride + GROUP * b.groups
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_kernels_match_their_scalar_twins() {
        let mut rng = crate::test_rng::Lcg::new(3);
        let mut next = || rng.high() as i32;
        for case in 0..500 {
            // Tall blocks too, where the AVX2 kernel walks only the rows each group reaches.
            let (groups, rows) = ((next() % MAX_GROUPS as i32 + 1) as usize, (next() % 40) as usize);
            let stride = GROUP * groups + (next() % 3 * 8) as usize;
            let b = Block {
                edges: [next() % 20000 - 10000, next() % 20000 - 10000, next() % 20000 - 10000],
                dx: [next() % 2000 - 1000, next() % 2000 - 1000, next() % 2000 - 1000],
                // Vertical edges (no change per row) are common in real meshes.
                dy: [0; 3].map(|_| if next() % 5 == 0 { 0 } else { next() % 2000 - 1000 }),
                z: Plane { a: (next() % 1000 - 500) as f64 * 1e-5, b: 1e-4, c: (next() % 1000) as f64 * 1e-3 },
                px: next() % 500,
                py: next() % 500,
                groups,
                rows,
            };
            let base: Vec<f32> = (0..reach(&b, stride)).map(|_| (next() % 1000) as f32 * 1e-3).collect();
            let (mut s, mut is) = (base.clone(), vec![7u32; base.len()]);
            let rs = depth_block_scalar(&b, &mut s, stride, Some((&mut is, 3)));
            let far = vec![f32::INFINITY; base.len()];
            let (mut sf, mut isf) = (far.clone(), vec![7u32; base.len()]);
            let filled = fill_block_scalar(&b, &mut sf, stride, Some((&mut isf, 3)));
            let (mut f, mut i_f) = (far.clone(), vec![7u32; base.len()]);
            assert_eq!(depth_block_scalar(&b, &mut f, stride, Some((&mut i_f, 3))), filled, "case {case}");
            assert_eq!((&f, &i_f), (&sf, &isf), "fill twin against depth twin, case {case}");
            // Behind the block everywhere (|z| < 5 here), each sample its own value: a fill
            // keeps the samples it does not cover.
            let behind: Vec<f32> = base.iter().map(|v| v + 100.0).collect();
            let (mut sb, mut isb) = (behind.clone(), vec![7u32; base.len()]);
            let rb = depth_block_scalar(&b, &mut sb, stride, Some((&mut isb, 3)));
            // Every set of kernels this CPU runs, each on its own (detection alone would
            // leave the AVX2 kernels untested on an AVX-512 CPU).
            for k in Kernels::available() {
                let (mut a, mut ia) = (base.clone(), vec![7u32; base.len()]);
                let ra = k.depth_block(&b, &mut a, stride, Some((&mut ia, 3)));
                assert_eq!((ra, &a, &ia), (rs, &s, &is), "{k:?}, case {case}");
                // Its own depths again: the LESS test passes none.
                assert_eq!(k.depth_block(&b, &mut a, stride, None).passed, 0, "{k:?} redrawn, case {case}");
                assert_eq!(&a, &s, "{k:?} redrawn, case {case}");
                let mut a = base.clone();
                assert_eq!(k.depth_block(&b, &mut a, stride, None), rs, "{k:?} without ids, case {case}");
                assert_eq!(&a, &s, "{k:?} without ids, case {case}");
                let (mut f, mut i_f) = (far.clone(), vec![7u32; base.len()]);
                assert_eq!(k.fill_block(&b, &mut f, stride, Some((&mut i_f, 3))), filled, "{k:?}, case {case}");
                assert_eq!((&f, &i_f), (&sf, &isf), "{k:?} fill, case {case}");
                let (mut f, mut i_f) = (behind.clone(), vec![7u32; base.len()]);
                assert_eq!(k.fill_block(&b, &mut f, stride, Some((&mut i_f, 3))), rb, "{k:?} behind, case {case}");
                assert_eq!((&f, &i_f), (&sb, &isb), "{k:?} fill behind, case {case}");
                let mut f = behind.clone();
                assert_eq!(k.fill_block(&b, &mut f, stride, None), rb, "{k:?} behind without ids, case {case}");
                assert_eq!(&f, &sb, "{k:?} fill behind without ids, case {case}");
                for any in [false, true] {
                    assert_eq!(
                        k.count_block(&b, &base, stride, any),
                        count_block_scalar(&b, &base, stride, any),
                        "{k:?}, case {case}"
                    );
                    let cover = k.cover_block(&b, any);
                    assert_eq!(cover, cover_block_scalar(&b, any), "{k:?}, case {case}");
                    assert_eq!(cover, count_block_scalar(&b, &far, stride, any), "{k:?}, case {case}");
                }
                assert_eq!(k.count_block(&b, &base, stride, false), rs, "{k:?}, case {case}");
            }
        }
    }
}
