//! The AVX2 kernel's arithmetic with AVX-512 mask registers: the inside and pass
//! masks are compares into mask registers and the writes are masked stores, so a
//! group costs the same whether it is empty, partly or fully covered (no branch per
//! group, which the edges of a triangle make unpredictable).

use super::*;
use std::arch::x86_64::*;

/// # Safety
/// The CPU must support AVX-512 F and VL and POPCNT, and `depth` (and `ids`) must
/// hold `(rows − 1)·stride + 8·groups` values.
#[target_feature(enable = "avx512f,avx512vl,popcnt")]
pub unsafe fn depth_block(b: &Block, depth: &mut [f32], stride: usize, ids: Option<(&mut [u32], u32)>) -> SpanCount {
    write::<true>(b, depth, stride, ids)
}

/// # Safety
/// As for [`depth_block`].
#[target_feature(enable = "avx512f,avx512vl,popcnt")]
pub unsafe fn fill_block(b: &Block, depth: &mut [f32], stride: usize, ids: Option<(&mut [u32], u32)>) -> SpanCount {
    write::<false>(b, depth, stride, ids)
}

/// With `TEST` off, every covered sample passes and the depth buffer is not read.
#[inline(always)]
unsafe fn write<const TEST: bool>(
    b: &Block,
    depth: &mut [f32],
    stride: usize,
    ids: Option<(&mut [u32], u32)>,
) -> SpanCount {
    let mut l = avx2::lanes(b);
    let (id, ids) = match ids {
        Some((ids, id)) => (_mm256_set1_epi32(id as i32), ids.as_mut_ptr()),
        None => (_mm256_setzero_si256(), std::ptr::null_mut()),
    };
    let (mut covered, mut passed) = (0u32, 0u32);
    for r in 0..b.rows {
        let row = _mm256_set1_pd(b.z.row(b.py + r as i32));
        let (mut e, mut x) = (l.row_e, l.x0);
        for g in 0..b.groups {
            let inside =
                _mm256_cmpge_epi32_mask(_mm256_or_si256(_mm256_or_si256(e[0], e[1]), e[2]), _mm256_setzero_si256());
            let z = avx2::depths(&x, l.slope, row);
            let i = r * stride + GROUP * g;
            let p = depth.as_mut_ptr().add(i);
            let pass = if TEST { _mm256_mask_cmp_ps_mask(inside, z, _mm256_loadu_ps(p), _CMP_LT_OQ) } else { inside };
            _mm256_mask_storeu_ps(p, pass, z);
            if !ids.is_null() {
                _mm256_mask_storeu_epi32(ids.add(i).cast(), pass, id);
            }
            covered += (inside as u32).count_ones();
            passed += (pass as u32).count_ones();
            avx2::advance(&mut e, &mut x, &l);
        }
        avx2::next_row(&mut l);
    }
    SpanCount { covered, passed }
}
