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
        self.value(px as f64 + 0.5, py as f64 + 0.5)
    }

    /// The value at the point (`x`, `y`) in pixels, evaluated as [`Plane::at`] does.
    #[inline(always)]
    pub fn value(&self, x: f64, y: f64) -> f64 {
        self.a * x + (self.b * y + self.c)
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

    /// A lower bound, as f32, of the value rounded to f32 at every pixel centre inside
    /// the triangle with corners at `x`, `y` (pixels) on a `width` × `height` screen.
    ///
    /// Evaluated as [`Plane::at`] does, with three roundings, a value at a point whose
    /// coordinates are at most X and Y in magnitude lies within 3u·M of the exact
    /// plane, M = |a|·X + |b|·Y + |c| (u = 2⁻⁵³, to first order). The exact plane is
    /// linear, so over the triangle it is no lower than at a corner: a covered sample's
    /// value is at least the least corner value as evaluated, less 6u·M for the two
    /// evaluations. [`NEAREST_SLACK`]·M covers that and the bound's own roundings, and
    /// rounding to the nearest f32 keeps the order. The vertices' depths are not used: a
    /// plane through them can miss them by far more where its terms nearly cancel
    /// (slivers), and a depth that is an f32 already (0 at the near plane) leaves the
    /// samples around it no room to round.
    #[inline(always)]
    pub fn nearest(&self, x: [f64; 3], y: [f64; 3], width: u32, height: u32) -> f32 {
        let extent = |v: [f64; 3], size: u32| v[0].abs().max(v[1].abs()).max(v[2].abs()).max(size as f64);
        let m = self.a.abs() * extent(x, width) + self.b.abs() * extent(y, height) + self.c.abs();
        let corners = self.value(x[0], y[0]).min(self.value(x[1], y[1])).min(self.value(x[2], y[2]));
        (corners - m * NEAREST_SLACK) as f32
    }
}

/// What [`Plane::nearest`] subtracts per unit of M: 2⁻⁴⁹, above the 6u = 6·2⁻⁵³ of two
/// evaluations with room for the bound's own roundings.
pub const NEAREST_SLACK: f64 = 1.0 / (1u64 << 49) as f64;

/// How far below the least of its vertices' depths a covered sample's depth may lie, as
/// [`setup_projected`] sets up the plane and [`Plane::at`] evaluates it, for a triangle of
/// doubled area `area` ([`doubled_area`], not zero) whose vertices span
/// at most `extent` and lie at most `reach` from the origin (pixels, x and y).
///
/// The positions are fixed point over 2⁸, so the determinant D = area / 2¹⁶ is exact in
/// f64, and the depths z lie in [0, 1]. The exact plane through the vertices, with slopes
/// A and B, is no lower over the triangle than its least vertex depth. Each set-up slope
/// rounds five times: |a − A| ≤ 5u·Kₐ with Kₐ = (|Δy₁| + |Δy₂|)/|D| ≤ 2·extent_y/|D|
/// (|Δz| ≤ 1), and likewise b with the x spans. A sample lies within `extent` of the
/// first vertex, so the slopes move it by at most 5u(Kₐ·extent_x + K_b·extent_y); `c`
/// and the evaluation add at most 3u(1 + Kₐ·reach_x + K_b·reach_y) and 3u(1 +
/// 2Kₐ·reach_x + 2K_b·reach_y) (u = 2⁻⁵³, to first order). All together stay below
/// 9u(1 + Kₐ(extent_x + reach_x) + K_b(extent_y + reach_y)); [`NEAREST_SLACK`] = 16u
/// leaves room for the second-order terms and this bound's own roundings.
pub fn depth_below_vertices(area: i64, extent: [f64; 2], reach: [f64; 2]) -> f64 {
    let d = area.unsigned_abs() as f64 / (ONE * ONE) as f64;
    let k = 2.0 * (extent[1] * (extent[0] + reach[0]) + extent[0] * (extent[1] + reach[1])) / d;
    (1.0 + k) * NEAREST_SLACK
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
    /// A bound no covered sample's depth is nearer than ([`Plane::nearest`]), so
    /// hierarchical z may reject the triangle where it is no nearer than a tile's
    /// farthest depth.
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

/// Twice the signed area of the triangle of `p` in fixed point (y-down screen space), as
/// setup takes it: zero is degenerate, counter-clockwise in NDC is negative.
#[inline(always)]
pub fn doubled_area(p: [&Projected; 3]) -> i64 {
    (p[1].fx - p[0].fx) * (p[2].fy - p[0].fy) - (p[2].fx - p[0].fx) * (p[1].fy - p[0].fy)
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
    let area = doubled_area(p);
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
        // Inside lies where E grows: to the right of a left edge (a > 0) and below a
        // top edge (a = 0, b > 0), screen y pointing down. Bitwise, not short-circuit:
        // the sign of `a` is a coin toss, a branch on it mispredicts half the time.
        let top_left = (a > 0) | ((a == 0) & (b > 0));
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
    let (px, py) = pixels(p);
    let plane = Planes::new(px, py).plane(z);
    Ok(ScreenTri {
        edges,
        bbox,
        z: plane,
        z_min: plane.nearest(px, py, width, height),
        object: u32::MAX,
        draw: u32::MAX,
        small,
    })
}

/// The three projected positions in pixels (exact: fixed point over a power of two).
#[inline(always)]
fn pixels(p: [&Projected; 3]) -> ([f64; 3], [f64; 3]) {
    let to_pixels = 1.0 / ONE as f64;
    (p.map(|p| p.fx as f64 * to_pixels), p.map(|p| p.fy as f64 * to_pixels))
}

/// The G-buffer's attribute planes of a triangle set up from the projections `p` of
/// the vertices `v` (only G-buffer draws need them, so depth and id draws skip them).
pub fn attr_planes(p: [&Projected; 3], v: [&ClipVertex; 3]) -> AttrPlanes {
    let (px, py) = pixels(p);
    let through = Planes::new(px, py);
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
            covered_depths_above_the_bound(&t, case);
        }
    }

    /// Checks every sample `t` covers against its bound; returns their depths.
    fn covered_depths_above_the_bound(t: &ScreenTri, case: usize) -> Vec<f32> {
        let mut depths = vec![];
        for y in t.bbox[1]..t.bbox[3] {
            for x in t.bbox[0]..t.bbox[2] {
                if t.edges.iter().all(|e| e.at(x, y) >= 0) {
                    let z = t.z.at(x, y) as f32;
                    assert!(z >= t.z_min, "case {case}: sample ({x}, {y}) at {z} nearer than {}", t.z_min);
                    depths.push(z);
                }
            }
        }
        depths
    }

    #[test]
    fn no_covered_sample_is_nearer_than_the_bound_at_the_near_plane_or_on_slivers() {
        // A corner at a pixel centre on the near plane (depth 0, an f32 already, so the
        // samples around it have no room to round), the far side a thin sliver with a
        // steep plane. Of the 71,540 covered samples, 3,594 lay nearer than the least
        // vertex depth rounded down (the bound before `Plane::nearest`; rounded to
        // nearest, the same), 1,515 nearer than the least corner value as evaluated
        // without the slack for the evaluations' rounding.
        let mut rng = crate::test_rng::Lcg::new(7);
        let mut next = || rng.unit();
        let (mut samples, mut nearest_at_zero) = (0, 0);
        for case in 0..20_000 {
            let p0 = Projected {
                fx: (next() * 1900.0) as i64 * ONE + HALF,
                fy: (next() * 1000.0) as i64 * ONE + HALF,
                z: 0.0,
            };
            let (dx, dy) = ((next() - 0.5) * 4000.0, (next() - 0.5) * 4000.0);
            // Every other triangle with its first edge on the near plane and diagonal
            // through pixel centres: the samples on it evaluate to the planes' rounding
            // around depth 0, some below both corners.
            let p1 = if case % 2 == 0 {
                Projected { fx: p0.fx + dx as i64, fy: p0.fy + dy as i64, z: next() }
            } else {
                let k = (dx / 256.0) as i64;
                Projected { fx: p0.fx + k * ONE, fy: p0.fy + k * ONE * [1, -1][case % 4 / 2], z: 0.0 }
            };
            let (t, off) = (next(), (next() * 600.0) as i64 - 300);
            let p2 = Projected { fx: p0.fx + (dx * t) as i64 + off, fy: p0.fy + (dy * t) as i64 - off, z: next() };
            let Ok(st) = setup_projected([&p0, &p1, &p2], 1920, 1080, false) else { continue };
            let depths = covered_depths_above_the_bound(&st, case);
            samples += depths.len();
            nearest_at_zero += depths.iter().filter(|&&z| z == 0.0).count();
        }
        assert!(samples > 50_000 && nearest_at_zero > 5000, "{samples} samples, {nearest_at_zero} at depth 0");
    }

    #[test]
    fn no_covered_sample_lies_further_below_the_least_vertex_depth_than_the_bound() {
        // Long slivers a few fixed-point units wide (the worst conditioned planes), with
        // the least depth on the long edge through pixel centres: in every other case
        // along a row, so each sample on it is where the exact plane takes that depth.
        // Near zero in two cases of three, where an f32 step is small: the rectangle test
        // of query boxes once allowed a plane's rounding one f32 step below the corners.
        let mut rng = crate::test_rng::Lcg::new(13);
        let mut next = || rng.unit();
        let (mut samples, mut worst, mut steps_below) = (0, [0.0f64; 3], [0; 3]);
        for case in 0..12_000 {
            let scale = case % 3;
            let least = next() * [1.0, 1e-3, 1e-9][scale];
            let (fx, fy) = ((next() * 1900.0) as i64 * ONE + HALF, (next() * 1060.0) as i64 * ONE + HALF);
            let (len, ang) = (20.0 + next() * 4000.0, next() * std::f64::consts::TAU);
            let dx = (len * libm::cos(ang)) as i64 * ONE;
            let dy = if case % 2 == 0 { (len * libm::sin(ang)) as i64 * ONE } else { 0 };
            let (t, off) = (next(), [0; 2].map(|_| (next() * 4.0) as i64 - 2));
            let p = [
                Projected { fx, fy, z: least },
                Projected { fx: fx + dx, fy: fy + dy, z: least },
                Projected {
                    fx: fx + (dx as f64 * t) as i64 + off[0],
                    fy: fy + (dy as f64 * t) as i64 + off[1],
                    z: least + next(),
                },
            ];
            let Ok(st) = setup_projected([&p[0], &p[1], &p[2]], 1920, 1080, false) else { continue };
            let (fx, fy) = (p.map(|p| p.fx), p.map(|p| p.fy));
            let area = doubled_area([&p[0], &p[1], &p[2]]);
            let span = |v: [i64; 3]| (v.iter().max().unwrap() - v.iter().min().unwrap()) as f64 / ONE as f64;
            let reach = |v: [i64; 3]| v.iter().map(|v| v.abs()).max().unwrap() as f64 / ONE as f64;
            let bound = depth_below_vertices(area, [span(fx), span(fy)], [reach(fx), reach(fy)]);
            for y in st.bbox[1]..st.bbox[3] {
                for x in st.bbox[0]..st.bbox[2] {
                    if st.edges.iter().all(|e| e.at(x, y) >= 0) {
                        let z = st.z.at(x, y);
                        assert!(z >= least - bound, "case {case}: ({x}, {y}) at {z}, {} below {least}", least - z);
                        samples += 1;
                        worst[scale] = worst[scale].max((least - z) / bound);
                        steps_below[scale] += ((z as f32) < (least as f32).next_down()) as usize;
                    }
                }
            }
        }
        // Measured: 1,012,964 samples; at most 0.046, 0.060 and 0.057 of the bound below
        // the least depth; 0, 2,737 and 164,326 samples more than an f32 step below it.
        assert!(samples > 500_000, "{samples} samples");
        assert!(worst.iter().all(|&w| w > 1.0 / 64.0), "the bound is needlessly loose: {worst:?}");
        assert!(steps_below[1] > 1000 && steps_below[2] > 1000, "{steps_below:?} more than an f32 step below");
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
