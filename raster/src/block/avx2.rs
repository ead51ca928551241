//! Eight pixels per step: edge values in i32 lanes (the sign bit of their OR marks
//! samples outside), depth in two f64 halves rounded to f32, blended into the depth
//! (and id) buffer under the combined mask.

use super::*;
use std::arch::asm;
use std::arch::x86_64::*;

/// The loop state of one block (shared with the AVX-512 kernels).
pub(super) struct Lanes {
    pub row_e: [__m256i; 3],
    pub step: [__m256i; 3],
    pub dy: [__m256i; 3],
    pub x0: [__m256d; 2],
    pub slope: __m256d,
}

#[inline(always)]
pub(super) unsafe fn lanes(b: &Block) -> Lanes {
    let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let x = b.px as f64 + 0.5;
    // Loops, not `array::from_fn`: a closure's body is a function of its own, without
    // the caller's target features, where the intrinsics would become calls.
    let (mut row_e, mut step, mut dy) =
        ([_mm256_setzero_si256(); 3], [_mm256_setzero_si256(); 3], [_mm256_setzero_si256(); 3]);
    for k in 0..3 {
        row_e[k] =
            _mm256_add_epi32(_mm256_set1_epi32(b.edges[k]), _mm256_mullo_epi32(lane, _mm256_set1_epi32(b.dx[k])));
        step[k] = _mm256_set1_epi32(8 * b.dx[k]);
        dy[k] = _mm256_set1_epi32(b.dy[k]);
    }
    Lanes {
        row_e,
        step,
        dy,
        x0: [_mm256_setr_pd(x, x + 1.0, x + 2.0, x + 3.0), _mm256_setr_pd(x + 4.0, x + 5.0, x + 6.0, x + 7.0)],
        slope: _mm256_set1_pd(b.z.a),
    }
}

#[inline(always)]
pub(super) unsafe fn next_row(l: &mut Lanes) {
    for k in 0..3 {
        l.row_e[k] = _mm256_add_epi32(l.row_e[k], l.dy[k]);
    }
}

/// Edge values `e` moved `rows` rows down (`dy` a row).
#[inline(always)]
unsafe fn down(e: &[__m256i; 3], dy: &[__m256i; 3], rows: usize) -> [__m256i; 3] {
    let mut v = *e;
    for (v, &d) in v.iter_mut().zip(dy) {
        *v = _mm256_add_epi32(*v, _mm256_mullo_epi32(_mm256_set1_epi32(rows as i32), d));
    }
    v
}

/// All-ones lanes for samples outside the triangle, and the group's depths.
#[inline(always)]
unsafe fn group(e: &[__m256i; 3], x: &[__m256d; 2], slope: __m256d, row: __m256d) -> (__m256, __m256) {
    let outside = _mm256_castsi256_ps(_mm256_srai_epi32(_mm256_or_si256(_mm256_or_si256(e[0], e[1]), e[2]), 31));
    (outside, depths(x, slope, row))
}

/// The group's depths: the plane's f64 value rounded to f32.
#[inline(always)]
pub(super) unsafe fn depths(x: &[__m256d; 2], slope: __m256d, row: __m256d) -> __m256 {
    let lo = _mm256_cvtpd_ps(_mm256_add_pd(_mm256_mul_pd(slope, x[0]), row));
    let hi = _mm256_cvtpd_ps(_mm256_add_pd(_mm256_mul_pd(slope, x[1]), row));
    _mm256_set_m128(hi, lo)
}

#[inline(always)]
pub(super) unsafe fn advance(e: &mut [__m256i; 3], x: &mut [__m256d; 2], l: &Lanes) {
    for (e, &s) in e.iter_mut().zip(&l.step) {
        *e = _mm256_add_epi32(*e, s);
    }
    let eight = _mm256_set1_pd(8.0);
    *x = [_mm256_add_pd(x[0], eight), _mm256_add_pd(x[1], eight)];
}

/// # Safety
/// The CPU must support AVX2 and POPCNT, the block must have at most [`MAX_GROUPS`]
/// groups and [`MAX_ROWS`] rows, and `depth` (and `ids`) must hold
/// `(rows − 1)·stride + 8·groups` values.
#[target_feature(enable = "avx2,popcnt")]
pub unsafe fn depth_block(b: &Block, depth: &mut [f32], stride: usize, ids: Option<(&mut [u32], u32)>) -> SpanCount {
    // One loop with ids and one without: no test of the id buffer in every group.
    match ids {
        Some((ids, id)) => depth_walk::<true, true>(b, depth.as_mut_ptr(), stride, ids.as_mut_ptr(), id),
        None => depth_walk::<false, true>(b, depth.as_mut_ptr(), stride, std::ptr::null_mut(), 0),
    }
}

/// [`depth_block`] without the depth test: every covered sample is written (the old
/// values are still read, for the blend: a masked store is slow on AMD's Zen 3).
///
/// # Safety
/// As for [`depth_block`].
#[target_feature(enable = "avx2,popcnt")]
pub unsafe fn fill_block(b: &Block, depth: &mut [f32], stride: usize, ids: Option<(&mut [u32], u32)>) -> SpanCount {
    match ids {
        Some((ids, id)) => depth_walk::<true, false>(b, depth.as_mut_ptr(), stride, ids.as_mut_ptr(), id),
        None => depth_walk::<false, false>(b, depth.as_mut_ptr(), stride, std::ptr::null_mut(), 0),
    }
}

/// With `TEST` off, every covered sample passes.
#[inline(always)]
unsafe fn depth_walk<const IDS: bool, const TEST: bool>(
    b: &Block,
    depth: *mut f32,
    stride: usize,
    ids: *mut u32,
    id: u32,
) -> SpanCount {
    let l = lanes(b);
    // The x term of each group's depths is the same on every row (and a row's y term
    // on every group): one product per group and block (the sum is rounded as before).
    // The tables are left uninitialised beyond what the block uses: zeroing them cost
    // more per block than filling them.
    let mut ax = std::mem::MaybeUninit::<[[__m256d; 2]; MAX_GROUPS]>::uninit();
    let mut x = l.x0;
    for g in 0..b.groups {
        ax.as_mut_ptr()
            .cast::<[__m256d; 2]>()
            .add(g)
            .write([_mm256_mul_pd(l.slope, x[0]), _mm256_mul_pd(l.slope, x[1])]);
        let eight = _mm256_set1_pd(8.0);
        x = [_mm256_add_pd(x[0], eight), _mm256_add_pd(x[1], eight)];
    }
    // SAFETY: the first `groups` entries were written just above (at most MAX_GROUPS).
    let ax = std::slice::from_raw_parts(ax.as_ptr().cast::<[__m256d; 2]>(), b.groups);
    let mut w = Writer::<IDS, TEST> {
        dy: l.dy,
        depth,
        stride,
        ids,
        id: _mm256_castsi256_ps(_mm256_set1_epi32(id as i32)),
        inside: _mm256_setzero_si256(),
        passed: _mm256_setzero_si256(),
    };
    // Each row's y term, read by every group of the row.
    // Four rows at a time, `Plane::row`'s operations: (py + r) + 1/2 is exact.
    let mut rz = std::mem::MaybeUninit::<[f64; MAX_ROWS]>::uninit();
    let (zb, zc) = (_mm256_set1_pd(b.z.b), _mm256_set1_pd(b.z.c));
    let mut y = _mm256_add_pd(_mm256_set1_pd(b.py as f64 + 0.5), _mm256_setr_pd(0.0, 1.0, 2.0, 3.0));
    for r in (0..b.rows).step_by(4) {
        _mm256_storeu_pd(rz.as_mut_ptr().cast::<f64>().add(r), _mm256_add_pd(_mm256_mul_pd(zb, y), zc));
        y = _mm256_add_pd(y, _mm256_set1_pd(4.0));
    }
    const _: () = assert!(MAX_ROWS.is_multiple_of(4));
    // SAFETY: the first `rows` entries (and up to three beyond, within MAX_ROWS, a
    // multiple of four) were written just above.
    let rz = std::slice::from_raw_parts(rz.as_ptr().cast::<f64>(), b.rows);
    if b.rows > TALL {
        let (lo, hi) = column_rows(b);
        let mut e = l.row_e;
        for (g, a) in ax.iter().enumerate() {
            let (lo, hi) = (lo[g] as usize, hi[g] as usize);
            if lo < hi {
                w.column(a, lo * stride + GROUP * g, down(&e, &l.dy, lo), &rz[lo..hi]);
            }
            for (e, &s) in e.iter_mut().zip(&l.step) {
                *e = _mm256_add_epi32(*e, s);
            }
        }
    } else if b.groups == 2 {
        // The two groups of each row in one step, sharing the row's y term.
        let mut e = [l.row_e, l.row_e];
        for (e, &s) in e[1].iter_mut().zip(&l.step) {
            *e = _mm256_add_epi32(*e, s);
        }
        let mut i = 0;
        for &z in rz {
            let row = _mm256_set1_pd(z);
            w.group(&ax[0], i, &e[0], row);
            w.group(&ax[1], i + GROUP, &e[1], row);
            for e in e.iter_mut() {
                for (e, &d) in e.iter_mut().zip(&l.dy) {
                    *e = _mm256_add_epi32(*e, d);
                }
            }
            i += stride;
        }
    } else {
        // Column by column: a row's y term is then one load, and the loop keeps its
        // edge values in registers (walked by rows, it spent more per row than per
        // group on 10-pixel triangles).
        let mut e = l.row_e;
        for (g, a) in ax.iter().enumerate() {
            w.column(a, GROUP * g, e, rz);
            for (e, &s) in e.iter_mut().zip(&l.step) {
                *e = _mm256_add_epi32(*e, s);
            }
        }
    }
    let (covered, passed) = sums(w.inside, w.passed);
    SpanCount { covered, passed: if TEST { passed } else { covered } }
}

/// Blocks taller than this are walked only over the rows each group can reach (see
/// [`column_rows`]); for shorter ones that costs more than it saves.
const TALL: usize = 16;

/// For each group, rows `[lo, hi)` outside which it has no sample inside the
/// triangle. On row r an edge's largest value over the group is `C + r·dy`, at the
/// group's corner toward which the edge grows (`C` on the first row, computed in f64,
/// where these integers are exact); it is negative on every row before `ceil(−C/dy)`
/// when dy > 0, and after `floor(−C/dy)` when dy < 0. The quotient of two integers,
/// rounded to the nearest f64, never crosses an integer, so the bounds from it are
/// never tighter than the true ones.
#[inline(always)]
unsafe fn column_rows(b: &Block) -> ([i32; MAX_GROUPS], [i32; MAX_GROUPS]) {
    let (mut lo, mut hi) = ([0i32; MAX_GROUPS], [0i32; MAX_GROUPS]);
    let rows = _mm256_set1_pd(b.rows as f64);
    for half in 0..b.groups.div_ceil(4) {
        let g = _mm256_setr_pd(0.0, 1.0, 2.0, 3.0);
        let g = _mm256_add_pd(g, _mm256_set1_pd(4.0 * half as f64));
        let (mut first, mut last) = (_mm256_setzero_pd(), rows);
        for k in 0..3 {
            let (dx, dy) = (b.dx[k] as f64, b.dy[k] as f64);
            let across = b.edges[k] as f64 + 7.0 * dx.max(0.0);
            let c = _mm256_add_pd(_mm256_set1_pd(across), _mm256_mul_pd(g, _mm256_set1_pd(8.0 * dx)));
            if dy > 0.0 {
                let t = _mm256_div_pd(_mm256_sub_pd(_mm256_setzero_pd(), c), _mm256_set1_pd(dy));
                first = _mm256_max_pd(first, _mm256_ceil_pd(t));
            } else if dy < 0.0 {
                let t = _mm256_div_pd(_mm256_sub_pd(_mm256_setzero_pd(), c), _mm256_set1_pd(dy));
                last = _mm256_min_pd(last, _mm256_add_pd(_mm256_floor_pd(t), _mm256_set1_pd(1.0)));
            } else {
                // Constant along the column: every row or none.
                let outside = _mm256_cmp_pd(c, _mm256_setzero_pd(), _CMP_LT_OQ);
                last = _mm256_blendv_pd(last, _mm256_setzero_pd(), outside);
            }
        }
        last = _mm256_max_pd(last, _mm256_setzero_pd());
        first = _mm256_min_pd(first, last);
        _mm_storeu_si128(lo.as_mut_ptr().add(4 * half).cast(), _mm256_cvtpd_epi32(first));
        _mm_storeu_si128(hi.as_mut_ptr().add(4 * half).cast(), _mm256_cvtpd_epi32(last));
    }
    (lo, hi)
}

/// The depth kernel's state: buffers, the edge steps per row and per-lane counts;
/// with `IDS`, the id buffer is written too; without `TEST`, no depth test (and no
/// count of passing samples: all covered ones pass).
struct Writer<const IDS: bool, const TEST: bool> {
    dy: [__m256i; 3],
    depth: *mut f32,
    stride: usize,
    ids: *mut u32,
    id: __m256,
    /// Per-lane counts of samples inside and passing (each mask lane is −1).
    inside: __m256i,
    passed: __m256i,
}

impl<const IDS: bool, const TEST: bool> Writer<IDS, TEST> {
    /// One group on consecutive rows from buffer index `i`, with x terms `a`, edge
    /// values `e` on the first row and the rows' y terms `rz`.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn column(&mut self, a: &[__m256d; 2], mut i: usize, mut e: [__m256i; 3], rz: &[f64]) {
        // Counts of its own, added once: kept in `self`, the loop copied one each row.
        let (inside, passed) = (self.inside, self.passed);
        (self.inside, self.passed) = (_mm256_setzero_si256(), _mm256_setzero_si256());
        for &z in rz {
            self.group(a, i, &e, _mm256_set1_pd(z));
            for (e, &d) in e.iter_mut().zip(&self.dy) {
                *e = _mm256_add_epi32(*e, d);
            }
            i += self.stride;
        }
        self.inside = _mm256_add_epi32(self.inside, inside);
        self.passed = _mm256_add_epi32(self.passed, passed);
    }

    /// The group at buffer index `i`, with x terms `a`, edge values `e` and the row's
    /// y term: no branch (the stores are full, of blends over the old values).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn group(&mut self, a: &[__m256d; 2], i: usize, e: &[__m256i; 3], row: __m256d) {
        let inside = _mm256_cmpgt_epi32(_mm256_or_si256(_mm256_or_si256(e[0], e[1]), e[2]), _mm256_set1_epi32(-1));
        let lo = _mm256_cvtpd_ps(_mm256_add_pd(a[0], row));
        let hi = _mm256_cvtpd_ps(_mm256_add_pd(a[1], row));
        let z = _mm256_set_m128(hi, lo);
        let p = self.depth.add(i);
        let old = load!(p);
        let pass = if TEST {
            _mm256_and_ps(_mm256_castsi256_ps(inside), _mm256_cmp_ps(z, old, _CMP_LT_OQ))
        } else {
            _mm256_castsi256_ps(inside)
        };
        _mm256_storeu_ps(p, _mm256_blendv_ps(old, z, pass));
        if IDS {
            let q = self.ids.add(i).cast::<f32>();
            _mm256_storeu_ps(q, _mm256_blendv_ps(load!(q), self.id, pass));
        }
        self.inside = _mm256_sub_epi32(self.inside, inside);
        if TEST {
            self.passed = _mm256_sub_epi32(self.passed, _mm256_castps_si256(pass));
        }
    }
}

/// Loads eight values in assembly, opaque to the compiler, which would fuse a blend
/// over a plain load and a store to the same place into a masked store (which made
/// the depth kernel nearly twice as slow on AMD's Zen 3).
macro_rules! load {
    ($p:expr) => {{
        let v: __m256;
        asm!("vmovups {v}, [{p}]", p = in(reg) $p, v = out(ymm_reg) v, options(pure, readonly, nostack, preserves_flags));
        v
    }};
}
use load;

/// The sums of the eight lanes of `a` and of `b`, reduced together.
#[inline(always)]
unsafe fn sums(a: __m256i, b: __m256i) -> (u32, u32) {
    // [a0+a1, a2+a3, b0+b1, b2+b3 | a4+a5, a6+a7, b4+b5, b6+b7], then the halves.
    let h = _mm256_hadd_epi32(a, b);
    let s = _mm_add_epi32(_mm256_castsi256_si128(h), _mm256_extracti128_si256(h, 1));
    let s = _mm_hadd_epi32(s, s);
    (_mm_cvtsi128_si32(s) as u32, _mm_extract_epi32(s, 1) as u32)
}

/// # Safety
/// As for [`depth_block`].
#[target_feature(enable = "avx2,popcnt")]
pub unsafe fn count_block(b: &Block, depth: &[f32], stride: usize, any: bool) -> SpanCount {
    count::<true>(b, depth, stride, any)
}

/// # Safety
/// The CPU must support AVX2 and POPCNT.
#[target_feature(enable = "avx2,popcnt")]
pub unsafe fn cover_block(b: &Block, any: bool) -> SpanCount {
    count::<false>(b, &[], 0, any)
}

#[inline(always)]
unsafe fn count<const DEPTH: bool>(b: &Block, depth: &[f32], stride: usize, any: bool) -> SpanCount {
    // With `any` the walk stops after the first row with a passing sample, as the
    // scalar twin's does, so it goes row by row.
    if !any && b.rows > TALL {
        return count_columns::<DEPTH>(b, depth, stride);
    }
    let c = std::cell::Cell::new(SpanCount::default());
    walk(
        b,
        |r, g, outside, z| {
            let mut n = c.get();
            n.covered += (!_mm256_movemask_ps(outside) & 0xff).count_ones();
            if DEPTH {
                let old = _mm256_loadu_ps(depth.as_ptr().add(r * stride + GROUP * g));
                let pass = _mm256_andnot_ps(outside, _mm256_cmp_ps(z, old, _CMP_LT_OQ));
                n.passed += (_mm256_movemask_ps(pass) as u32).count_ones();
            } else {
                n.passed = n.covered;
            }
            c.set(n);
        },
        || any && c.get().passed > 0,
    );
    c.get()
}

/// [`count`] of a tall block without the early-out: column by column over the rows each
/// group can reach ([`column_rows`]), as the drawing kernels walk it. The groups it skips
/// have no sample inside, so the counts are the row walk's.
#[inline(always)]
unsafe fn count_columns<const DEPTH: bool>(b: &Block, depth: &[f32], stride: usize) -> SpanCount {
    let l = lanes(b);
    let (lo, hi) = column_rows(b);
    let (mut covered, mut passed) = (0u32, 0u32);
    let (mut e, mut x) = (l.row_e, l.x0);
    for g in 0..b.groups {
        let (lo, hi) = (lo[g] as usize, hi[g] as usize);
        let mut f = down(&e, &l.dy, lo);
        for r in lo..hi {
            // Without the depth test, the depths are never used (and not computed).
            let row = if DEPTH { _mm256_set1_pd(b.z.row(b.py + r as i32)) } else { _mm256_setzero_pd() };
            let (outside, z) = group(&f, &x, l.slope, row);
            covered += (!_mm256_movemask_ps(outside) & 0xff).count_ones();
            if DEPTH {
                let old = _mm256_loadu_ps(depth.as_ptr().add(r * stride + GROUP * g));
                let pass = _mm256_andnot_ps(outside, _mm256_cmp_ps(z, old, _CMP_LT_OQ));
                passed += (_mm256_movemask_ps(pass) as u32).count_ones();
            }
            for (f, &d) in f.iter_mut().zip(&l.dy) {
                *f = _mm256_add_epi32(*f, d);
            }
        }
        advance(&mut e, &mut x, &l);
    }
    SpanCount { covered, passed: if DEPTH { passed } else { covered } }
}

/// The block's groups row by row: `visit(row, group, outside lanes, depths)`;
/// `stop` after each row ends the walk.
#[inline(always)]
unsafe fn walk(b: &Block, mut visit: impl FnMut(usize, usize, __m256, __m256), mut stop: impl FnMut() -> bool) {
    let mut l = lanes(b);
    for r in 0..b.rows {
        let row = _mm256_set1_pd(b.z.row(b.py + r as i32));
        let (mut e, mut x) = (l.row_e, l.x0);
        for g in 0..b.groups {
            let (outside, z) = group(&e, &x, l.slope, row);
            advance(&mut e, &mut x, &l);
            visit(r, g, outside, z);
        }
        if stop() {
            return;
        }
        next_row(&mut l);
    }
}
