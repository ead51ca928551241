//! Triangle setup in fixed point: vertices snapped to 1/256 pixel ([`SUBPIXEL_BITS`]),
//! integer edge functions with the top-left fill rule, so a shared edge covers every
//! sample exactly once (watertight), and attribute planes for depth and G-buffer data.
//!
//! Samples lie at pixel centres. An edge function is `E(p) = a·p.x + b·p.y + c` over
//! fixed-point sample positions; a sample is inside when all three are ≥ 0. Samples
//! exactly on an edge belong to the triangle only if the edge is a top or left edge
//! (an antisymmetric rule, which is what makes shared edges watertight); for the other
//! edges `c` is lowered by one.

use crate::clip::ClipVertex;

pub const SUBPIXEL_BITS: u32 = 8;
const ONE: i64 = 1 << SUBPIXEL_BITS;
const HALF: i64 = ONE / 2;

/// An affine function of the pixel-centre position: `v = a·x + b·y + c`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Plane {
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

impl Plane {
    /// The value at the centre of pixel (`px`, `py`), evaluated as
    /// `a·x + row(py)`, the order the span kernels use, so every path agrees bit for bit.
    #[inline(always)]
    pub fn at(&self, px: i32, py: i32) -> f64 {
        self.a * (px as f64 + 0.5) + self.row(py)
    }

    /// Bounds `(lo, hi)` of [`Plane::at`] over the pixel centres of the rectangle
    /// `[x0, y0, x1, y1)` (not empty) that hold as evaluated, not just exactly: `at` adds
    /// a term in x to a term in y, each rounded monotonically, so the sums of the extreme
    /// terms bound it (and rounding to f32 keeps the order). A plane is finite, so plain
    /// compares order the terms (`f64::min` would add NaN handling).
    #[inline]
    pub fn range_over(&self, [x0, y0, x1, y1]: [i32; 4]) -> (f64, f64) {
        let x = |px: i32| self.a * (px as f64 + 0.5);
        let ((xl, xr), (yt, yb)) = ((x(x0), x(x1 - 1)), (self.row(y0), self.row(y1 - 1)));
        let ((x_lo, x_hi), (y_lo, y_hi)) = (ordered(xl, xr), ordered(yt, yb));
        (x_lo + y_lo, x_hi + y_hi)
    }

    /// The part of the value constant along row `py`.
    #[inline(always)]
    pub fn row(&self, py: i32) -> f64 {
        self.b * (py as f64 + 0.5) + self.c
    }
}

/// `(a, b)` as (lesser, greater).
#[inline(always)]
fn ordered(a: f64, b: f64) -> (f64, f64) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

/// The planes through a triangle's three screen positions: the inverse determinant is
/// computed once and shared by every attribute's plane.
struct Planes {
    x0: f64,
    y0: f64,
    d1: (f64, f64),
    d2: (f64, f64),
    inv_det: f64,
}

impl Planes {
    fn new(x: [f64; 3], y: [f64; 3]) -> Planes {
        let (d1, d2) = ((x[1] - x[0], y[1] - y[0]), (x[2] - x[0], y[2] - y[0]));
        Planes { x0: x[0], y0: y[0], d1, d2, inv_det: 1.0 / (d1.0 * d2.1 - d2.0 * d1.1) }
    }

    /// The plane taking the values `v` at the three positions.
    #[inline(always)]
    fn plane(&self, v: [f64; 3]) -> Plane {
        let (v1, v2) = (v[1] - v[0], v[2] - v[0]);
        let a = (v1 * self.d2.1 - v2 * self.d1.1) * self.inv_det;
        let b = (self.d1.0 * v2 - self.d2.0 * v1) * self.inv_det;
        Plane { a, b, c: v[0] - a * self.x0 - b * self.y0 }
    }
}

/// An integer edge function. `repr(C)`: the batched setup writes a triangle's edges as
/// nine consecutive i64 (`setup_batch`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C)]
pub struct Edge {
    pub a: i64,
    pub b: i64,
    pub c: i64,
}

impl Edge {
    /// The value at the centre of pixel (`px`, `py`).
    #[inline(always)]
    pub fn at(&self, px: i32, py: i32) -> i64 {
        self.a * (px as i64 * ONE + HALF) + self.b * (py as i64 * ONE + HALF) + self.c
    }

    /// The change per pixel step in x.
    #[inline(always)]
    pub fn step_x(&self) -> i64 {
        self.a * ONE
    }

    /// The change per pixel step in y.
    #[inline(always)]
    pub fn step_y(&self) -> i64 {
        self.b * ONE
    }
}

/// A triangle ready for rasterization. Aligned to a cache line, so the two lines a tile
/// prefetches of a triangle are all of it (the frame's arena is read scattered, and an
/// unaligned one would straddle three).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(align(64))]
pub struct ScreenTri {
    pub edges: [Edge; 3],
    /// Pixel bounds `[x0, y0, x1, y1)`, clipped to the viewport.
    pub bbox: [i32; 4],
    /// NDC depth in [0, 1].
    pub z: Plane,
    /// The vertices' nearest depth rounded down to f32 ([`below`]): no covered sample's
    /// depth is nearer, so hierarchical z may reject the triangle where it is no nearer
    /// than a tile's farthest depth.
    pub z_min: f32,
    /// The drawing object's id (what the id buffer receives).
    pub object: u32,
    /// The draw call it came from, for per-draw counters.
    pub draw: u32,
    /// Whether the unclipped bounding box is small enough for the block kernels' i32
    /// edge values to be exact ([`crate::block::is_small`]).
    pub small: bool,
}

/// Perspective-correct attribute planes of a triangle, for G-buffers: `1/w` and the
/// motion vector divided by w (so `motion = plane / (1/w)`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AttrPlanes {
    pub inv_w: Plane,
    pub motion_w: [Plane; 3],
}

/// Rounds half away from zero, like `f64::round`, without a library call (the clip
/// guard band keeps |v| far below the range of i64).
#[inline(always)]
fn round(v: f64) -> i64 {
    if v >= 0.0 {
        (v + 0.5) as i64
    } else {
        (v - 0.5) as i64
    }
}

/// Why a triangle produced nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rejected {
    Degenerate,
    BackFacing,
    Offscreen,
}

/// A vertex projected to the screen: its position snapped to fixed point and its NDC
/// depth clamped to [0, 1].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Projected {
    pub fx: i64,
    pub fy: i64,
    pub z: f64,
}

/// Projects a clip-space vertex for a `width` × `height` viewport. Meaningful inside the
/// clipper's guard band (where the fixed-point position stays in range).
#[inline]
pub fn project(v: &ClipVertex, width: u32, height: u32) -> Projected {
    let p = v.pos;
    let inv = 1.0 / p.w as f64;
    let sx = (p.x as f64 * inv * 0.5 + 0.5) * width as f64;
    let sy = (0.5 - p.y as f64 * inv * 0.5) * height as f64;
    Projected { fx: round(sx * ONE as f64), fy: round(sy * ONE as f64), z: (p.z as f64 * inv).clamp(0.0, 1.0) }
}

/// Sets up one triangle of already clipped clip-space vertices for a `width` × `height`
/// viewport. With `cull_back`, triangles facing away (clockwise in NDC) are rejected.
pub fn setup(v: [&ClipVertex; 3], width: u32, height: u32, cull_back: bool) -> Result<ScreenTri, Rejected> {
    let p = v.map(|v| project(v, width, height));
    setup_projected([&p[0], &p[1], &p[2]], width, height, cull_back)
}

/// [`setup`] of vertices already projected.
pub fn setup_projected(p: [&Projected; 3], width: u32, height: u32, cull_back: bool) -> Result<ScreenTri, Rejected> {
    let (fx, fy, z) = ([p[0].fx, p[1].fx, p[2].fx], [p[0].fy, p[1].fy, p[2].fy], [p[0].z, p[1].z, p[2].z]);
    // Twice the signed area in y-down screen space; counter-clockwise in NDC is negative.
    let area = (fx[1] - fx[0]) * (fy[2] - fy[0]) - (fx[2] - fx[0]) * (fy[1] - fy[0]);
    if area == 0 {
        return Err(Rejected::Degenerate);
    }
    if cull_back && area > 0 {
        return Err(Rejected::BackFacing);
    }
    // Order the vertices so the inside is where all edge functions are positive.
    let (i1, i2) = if area < 0 { (1, 2) } else { (2, 1) };
    let (x, y) = ([fx[0], fx[i1], fx[i2]], [fy[0], fy[i1], fy[i2]]);
    let edge = |i: usize, j: usize| {
        let a = y[j] - y[i];
        let b = x[i] - x[j];
        // Bitwise, not short-circuit: the sign of `a` is a coin toss, a branch on it
        // mispredicts half the time.
        let top_left = (a < 0) | ((a == 0) & (b > 0));
        let c = -a * x[i] - b * y[i] - (!top_left) as i64;
        Edge { a, b, c }
    };
    let edges = [edge(0, 1), edge(1, 2), edge(2, 0)];
    let (lo_x, hi_x) = (x[0].min(x[1]).min(x[2]), x[0].max(x[1]).max(x[2]));
    let (lo_y, hi_y) = (y[0].min(y[1]).min(y[2]), y[0].max(y[1]).max(y[2]));
    let min_x = (lo_x - HALF + ONE - 1) >> SUBPIXEL_BITS;
    let min_y = (lo_y - HALF + ONE - 1) >> SUBPIXEL_BITS;
    let max_x = ((hi_x - HALF) >> SUBPIXEL_BITS) + 1;
    let max_y = ((hi_y - HALF) >> SUBPIXEL_BITS) + 1;
    let bbox =
        [min_x.max(0) as i32, min_y.max(0) as i32, max_x.min(width as i64) as i32, max_y.min(height as i64) as i32];
    if bbox[0] >= bbox[2] || bbox[1] >= bbox[3] {
        return Err(Rejected::Offscreen);
    }
    let small = crate::block::is_small(hi_x - lo_x, hi_y - lo_y, SUBPIXEL_BITS);
    Ok(ScreenTri {
        edges,
        bbox,
        z: through(p).plane(z),
        z_min: below(z[0].min(z[1]).min(z[2])),
        object: u32::MAX,
        draw: u32::MAX,
        small,
    })
}

/// The largest f32 not above `d` (a depth, so `d ≥ 0`). A covered sample's depth is the
/// f64 plane at its centre, which can lie a few f64 steps below the nearest vertex's
/// depth, rounded to the nearest f32: where that vertex's depth lies just above a
/// midpoint between two f32 values, the sample rounds down while the vertex rounds up,
/// one f32 step nearer than the vertex rounded to nearest. Rounded down, the bound
/// holds wherever the plane's rounding stays within half an f32 step. One step back is
/// the bits less one (`f` is then above `d ≥ 0`, so positive): no branch, as the batched
/// setup does it.
pub fn below(d: f64) -> f32 {
    let f = d as f32;
    f32::from_bits(f.to_bits() - (f as f64 > d) as u32)
}

/// The planes through the three projected positions.
#[inline(always)]
fn through(p: [&Projected; 3]) -> Planes {
    let to_pixels = 1.0 / ONE as f64;
    Planes::new(p.map(|p| p.fx as f64 * to_pixels), p.map(|p| p.fy as f64 * to_pixels))
}

/// The G-buffer's attribute planes of a triangle set up from the projections `p` of
/// the vertices `v` (only G-buffer draws need them, so depth and id draws skip them).
pub fn attr_planes(p: [&Projected; 3], v: [&ClipVertex; 3]) -> AttrPlanes {
    let through = through(p);
    let inv_w = [1.0 / v[0].pos.w as f64, 1.0 / v[1].pos.w as f64, 1.0 / v[2].pos.w as f64];
    AttrPlanes {
        inv_w: through.plane(inv_w),
        motion_w: std::array::from_fn(|k| through.plane([0, 1, 2].map(|i| v[i].attr[k] as f64 * inv_w[i]))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_covered_sample_is_nearer_than_the_nearest_depth() {
        // The nearest vertex at a pixel centre, its depth a few f64 steps above a
        // midpoint between two f32 values: rounded to nearest, about one covered sample
        // per thousand triangles lay one f32 step nearer than its triangle's bound.
        let mut rng = crate::test_rng::Lcg::new(3);
        let mut next = || rng.unit();
        for case in 0..20_000 {
            let v = (0.2 + 0.7 * next()) as f32;
            let mid = (v as f64 + v.next_down() as f64) / 2.0;
            let m = f64::from_bits(mid.to_bits() + 1 + (next() * 8.0) as u64);
            let (px, py) = (20 + (next() * 20.0) as i64, 20 + (next() * 20.0) as i64);
            let p0 = Projected { fx: px * ONE + HALF, fy: py * ONE + HALF, z: m };
            let mut corner = || Projected {
                fx: p0.fx + (next() * 3000.0) as i64 - 1500,
                fy: p0.fy + (next() * 3000.0) as i64 - 1500,
                z: m + next() * 1e-3,
            };
            let (p1, p2) = (corner(), corner());
            let Ok(t) = setup_projected([&p0, &p1, &p2], 128, 128, false) else { continue };
            for y in t.bbox[1]..t.bbox[3] {
                for x in t.bbox[0]..t.bbox[2] {
                    if t.edges.iter().all(|e| e.at(x, y) >= 0) {
                        let z = t.z.at(x, y) as f32;
                        assert!(z >= t.z_min, "case {case}: sample ({x}, {y}) at {z} nearer than {}", t.z_min);
                    }
                }
            }
        }
    }

    #[test]
    fn below_is_the_largest_f32_not_above() {
        for d in [0.0, 0.25, 0.3, 1.0 / 3.0, 0.999_999_999, 1.0] {
            let f = below(d);
            assert!(f as f64 <= d && (f.next_up() as f64) > d, "{d}: {f}");
        }
    }

    #[test]
    fn the_range_over_a_rectangle_bounds_every_evaluated_sample() {
        let mut rng = crate::test_rng::Lcg::new(11);
        let mut next = || rng.unit();
        for case in 0..2000 {
            // Steep planes too (slivers), where the two terms nearly cancel.
            let scale = [1e-4, 1.0, 1e6][case % 3];
            let p = Plane { a: (next() - 0.5) * scale, b: (next() - 0.5) * scale, c: next() * scale * 2000.0 };
            let (x0, y0) = ((next() * 1900.0) as i32, (next() * 1000.0) as i32);
            let rect = [x0, y0, x0 + 1 + (next() * 20.0) as i32, y0 + 1 + (next() * 20.0) as i32];
            let (lo, hi) = p.range_over(rect);
            for py in rect[1]..rect[3] {
                for px in rect[0]..rect[2] {
                    let v = p.at(px, py);
                    assert!(lo <= v && v <= hi, "case {case}: {v} outside [{lo}, {hi}]");
                }
            }
        }
    }
}
