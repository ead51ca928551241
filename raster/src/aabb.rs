//! Axis-aligned bounding boxes: the bounding volumes of objects, hierarchy nodes and
//! occlusion queries.

use glam::{Mat4, Vec3, Vec4};

/// A box's twelve triangles as indices of its [`Aabb::corners`], two a face,
/// counter-clockwise seen from outside, so back-face culling leaves the faces toward
/// the eye.
pub const BOX_TRIANGLES: [[usize; 3]; 12] = {
    // The faces as corner quads (bit 0 = x, bit 1 = y, bit 2 = z).
    const QUADS: [[usize; 4]; 6] = [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]];
    let mut t = [[0; 3]; 12];
    let mut f = 0;
    while f < 6 {
        let q = QUADS[f];
        t[2 * f] = [q[0], q[1], q[2]];
        t[2 * f + 1] = [q[0], q[2], q[3]];
        f += 1;
    }
    t
};

/// An axis-aligned box `[min, max]`. The empty box has `min > max` on every axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The empty box: the identity of [`Aabb::union`].
    pub const EMPTY: Aabb = Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    pub fn new(min: Vec3, max: Vec3) -> Self {
        Aabb { min, max }
    }

    /// The smallest box holding all `points`.
    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a Vec3>) -> Self {
        points.into_iter().fold(Aabb::EMPTY, |b, p| b.union_point(*p))
    }

    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb::new(self.min.min(o.min), self.max.max(o.max))
    }

    pub fn union_point(&self, p: Vec3) -> Aabb {
        Aabb::new(self.min.min(p), self.max.max(p))
    }

    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    pub fn extent(&self) -> Vec3 {
        (self.max - self.min).max(Vec3::ZERO)
    }

    /// Surface area, the measure of the surface area heuristic (thesis 2.2.7).
    pub fn surface_area(&self) -> f32 {
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    pub fn contains_point(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// Whether `o` lies inside this box (boundaries included).
    pub fn contains(&self, o: &Aabb) -> bool {
        o.is_empty() || (o.min.cmpge(self.min).all() && o.max.cmple(self.max).all())
    }

    /// The eight corners, bit i of the index choosing max on axis i.
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            )
        })
    }

    /// The eight corners ([`Aabb::corners`]' order) transformed by `m` as points,
    /// bit for bit `m * corner.extend(1.0)`: that product sums its columns scaled by x,
    /// y, z and w in this order, so the six scaled columns are computed once and only
    /// the sums are per corner (every query projects its boxes this way). On x86-64 in
    /// SSE lanes (`lanes` below): glam's own vector code is off (`scalar-math`, so that
    /// figures do not depend on the architecture).
    pub fn clip_corners(&self, m: &Mat4) -> [Vec4; 8] {
        // SAFETY: SSE is part of x86-64's baseline.
        #[cfg(target_arch = "x86_64")]
        return unsafe { lanes::clip_corners(self, m) };
        #[cfg(not(target_arch = "x86_64"))]
        return self.clip_corners_scalar(m);
    }

    /// The scalar twin of [`Aabb::clip_corners`].
    pub fn clip_corners_scalar(&self, m: &Mat4) -> [Vec4; 8] {
        let x = [m.x_axis * self.min.x, m.x_axis * self.max.x];
        let y = [m.y_axis * self.min.y, m.y_axis * self.max.y];
        let z = [m.z_axis * self.min.z, m.z_axis * self.max.z];
        // `w_axis · 1` is `w_axis` exactly.
        std::array::from_fn(|i| x[i & 1] + y[(i >> 1) & 1] + z[i >> 2] + m.w_axis)
    }

    /// The box around this box after an affine transform.
    pub fn transformed(&self, m: &Mat4) -> Aabb {
        if self.is_empty() {
            return *self;
        }
        Aabb::from_points(self.corners().iter().map(|c| m.transform_point3(*c)).collect::<Vec<_>>().iter())
    }
}

/// [`Aabb::clip_corners`] in SSE lanes: each lane the product and sums of the scalar
/// twin, so the corners are bit for bit the same.
#[cfg(target_arch = "x86_64")]
pub(crate) mod lanes {
    use super::*;
    use std::arch::x86_64::*;

    #[target_feature(enable = "sse")]
    pub fn load(v: Vec4) -> __m128 {
        _mm_setr_ps(v.x, v.y, v.z, v.w)
    }

    #[target_feature(enable = "sse")]
    pub fn store(v: __m128) -> Vec4 {
        let mut a = [0.0f32; 4];
        // SAFETY: `a` holds four floats.
        unsafe { _mm_storeu_ps(a.as_mut_ptr(), v) };
        Vec4::from_array(a)
    }

    /// A matrix's columns, loaded once for many boxes.
    #[derive(Clone, Copy)]
    pub struct Columns([__m128; 4]);

    #[target_feature(enable = "sse")]
    pub fn columns(m: &Mat4) -> Columns {
        Columns([load(m.x_axis), load(m.y_axis), load(m.z_axis), load(m.w_axis)])
    }

    /// The corners of `b` transformed by the matrix of `c`, in [`Aabb::corners`]' order.
    #[target_feature(enable = "sse")]
    pub fn corners(b: &Aabb, Columns([cx, cy, cz, cw]): Columns) -> [__m128; 8] {
        let scaled = |c: __m128, lo: f32, hi: f32| [_mm_mul_ps(c, _mm_set1_ps(lo)), _mm_mul_ps(c, _mm_set1_ps(hi))];
        let (x, y, z) = (scaled(cx, b.min.x, b.max.x), scaled(cy, b.min.y, b.max.y), scaled(cz, b.min.z, b.max.z));
        std::array::from_fn(|i| _mm_add_ps(_mm_add_ps(_mm_add_ps(x[i & 1], y[(i >> 1) & 1]), z[i >> 2]), cw))
    }

    #[target_feature(enable = "sse")]
    pub fn clip_corners(b: &Aabb, m: &Mat4) -> [Vec4; 8] {
        let c = corners(b, columns(m));
        [store(c[0]), store(c[1]), store(c[2]), store(c[3]), store(c[4]), store(c[5]), store(c[6]), store(c[7])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn union_and_containment() {
        let a = Aabb::new(Vec3::ZERO, Vec3::ONE);
        let b = Aabb::new(Vec3::splat(2.0), Vec3::splat(3.0));
        let u = a.union(&b);
        assert!(u.contains(&a) && u.contains(&b));
        assert_eq!(Aabb::EMPTY.union(&a), a);
        assert!(Aabb::EMPTY.is_empty());
        assert_eq!(u.surface_area(), 54.0);
    }

    #[test]
    fn clip_corners_are_the_corners_times_the_matrix_bit_for_bit() {
        let mut rng = crate::test_rng::Lcg::new(5);
        let mut next = || (rng.unit() as f32 - 0.5) * 200.0;
        for _ in 0..500 {
            let m = Mat4::from_cols_array(&std::array::from_fn(|_| next()));
            let (a, b) = (Vec3::new(next(), next(), next()), Vec3::new(next(), next(), next()));
            let bx = Aabb::new(a.min(b), a.max(b));
            let want = bx.corners().map(|c| m * c.extend(1.0));
            for got in [bx.clip_corners_scalar(&m), bx.clip_corners(&m)] {
                for (w, g) in want.iter().zip(&got) {
                    assert_eq!(w.to_array().map(f32::to_bits), g.to_array().map(f32::to_bits), "{m:?} {bx:?}");
                }
            }
        }
    }

    #[test]
    fn transformed_box_contains_transformed_corners() {
        let a = Aabb::new(Vec3::new(-1.0, 0.0, 2.0), Vec3::new(1.0, 3.0, 4.0));
        let m = Mat4::from_rotation_y(0.7) * Mat4::from_translation(Vec3::new(5.0, 1.0, 0.0));
        let t = a.transformed(&m);
        for c in a.corners() {
            let p = m.transform_point3(c);
            assert!(t.min.cmple(p + 1e-5).all() && t.max.cmpge(p - 1e-5).all());
        }
    }
}
