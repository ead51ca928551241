//! Convex polytopes: view cells once a plane that is not axis-aligned has cut them
//! (the geometry-aligned planes of thesis 3.4.3.1). A polytope is kept as its faces,
//! convex polygons with their vertices in cyclic order, in f64; splitting by a plane
//! clips every face and closes each side with the cap polygon, and volume and bounds
//! follow from the faces.

use glam::{DVec3, Vec3};
use vislab_raster::Aabb;

/// The plane `normal · p = offset`; points with `normal · p < offset` lie below it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub normal: Vec3,
    pub offset: f32,
}

impl Plane {
    /// The plane `p[axis] = position`.
    pub fn axis(axis: usize, position: f32) -> Plane {
        let mut normal = Vec3::ZERO;
        normal[axis] = 1.0;
        Plane { normal, offset: position }
    }

    /// Signed distance (times |normal|): negative below.
    pub fn distance(&self, p: Vec3) -> f32 {
        self.normal.dot(p) - self.offset
    }

    /// The same plane with below and above exchanged.
    pub fn flipped(&self) -> Plane {
        Plane { normal: -self.normal, offset: -self.offset }
    }

    fn distance64(&self, p: DVec3) -> f64 {
        self.normal.as_dvec3().dot(p) - self.offset as f64
    }
}

/// A convex polytope as its faces.
#[derive(Clone, Debug, PartialEq)]
pub struct Polytope {
    faces: Vec<Vec<DVec3>>,
}

impl Polytope {
    pub fn from_box(b: &Aabb) -> Polytope {
        let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
        let corner = |i: usize| DVec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][i >> 2]);
        let quads = [[0, 2, 6, 4], [1, 5, 7, 3], [0, 4, 5, 1], [2, 3, 7, 6], [0, 1, 3, 2], [4, 6, 7, 5]];
        Polytope { faces: quads.iter().map(|q| q.iter().map(|&i| corner(i)).collect()).collect() }
    }

    /// The box `b` cut down by the half-spaces below each of `cuts`; `None` when nothing
    /// of volume is left.
    pub fn from_cuts(b: &Aabb, cuts: &[Plane]) -> Option<Polytope> {
        cuts.iter().try_fold(Polytope::from_box(b), |p, c| p.split(c)[0].take())
    }

    fn vertices(&self) -> impl Iterator<Item = DVec3> + '_ {
        self.faces.iter().flatten().copied()
    }

    /// Tolerance for a vertex lying on a plane: relative to the polytope's size.
    fn epsilon(&self) -> f64 {
        let (lo, hi) = self.vertices().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
        1e-9 * (hi - lo).length().max(1e-30)
    }

    /// The parts below and above `plane`; a side with no volume is `None`.
    pub fn split(&self, plane: &Plane) -> [Option<Polytope>; 2] {
        let eps = self.epsilon() * plane.normal.length() as f64;
        let (lo, hi) = self
            .vertices()
            .map(|v| plane.distance64(v))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), d| (l.min(d), h.max(d)));
        if hi <= eps {
            return [Some(self.clone()), None];
        }
        if lo >= -eps {
            return [None, Some(self.clone())];
        }
        let (mut below, mut above, mut cap) = (vec![], vec![], vec![]);
        for face in &self.faces {
            let (mut b, mut a) = (vec![], vec![]);
            for (i, &p) in face.iter().enumerate() {
                let q = face[(i + 1) % face.len()];
                let (dp, dq) = (plane.distance64(p), plane.distance64(q));
                if dp <= eps {
                    b.push(p);
                }
                if dp >= -eps {
                    a.push(p);
                }
                if dp.abs() <= eps {
                    cap.push(p);
                }
                if (dp < -eps && dq > eps) || (dp > eps && dq < -eps) {
                    let x = p + (q - p) * (dp / (dp - dq));
                    b.push(x);
                    a.push(x);
                    cap.push(x);
                }
            }
            for (side, poly) in [(&mut below, b), (&mut above, a)] {
                if poly.len() >= 3 {
                    side.push(poly);
                }
            }
        }
        let cap = convex_polygon(cap, plane.normal.as_dvec3(), eps);
        if cap.len() >= 3 {
            above.push(cap.iter().rev().copied().collect());
            below.push(cap);
        }
        [below, above].map(|faces| {
            let p = Polytope { faces };
            (p.faces.len() >= 4 && p.volume() > 0.0).then_some(p)
        })
    }

    /// The volume: with c inside, the sum over faces of area · distance(c, face) / 3.
    pub fn volume(&self) -> f64 {
        let n = self.faces.iter().map(|f| f.len()).sum::<usize>().max(1) as f64;
        let c = self.vertices().sum::<DVec3>() / n;
        self.faces
            .iter()
            .map(|f| {
                let normal = newell(f);
                let area = normal.length();
                if area <= 0.0 {
                    return 0.0;
                }
                area * (normal / area).dot(f[0] - c).abs() / 3.0
            })
            .sum()
    }

    /// The area of this polytope's boundary lying in the closed region below every plane
    /// of `region` (within a relative tolerance): positive when a neighbouring cell
    /// given by `region` shares a face with it.
    pub fn contact_area(&self, region: &[Plane]) -> f64 {
        let eps = self.epsilon() * 1e3;
        self.faces
            .iter()
            .map(|f| {
                let part = region.iter().fold(f.clone(), |poly, p| clip_polygon(&poly, p, eps));
                if part.len() >= 3 {
                    newell(&part).length()
                } else {
                    0.0
                }
            })
            .sum()
    }

    /// A squared length that separates a shared face from rounding: a millionth of
    /// the squared size.
    pub fn area_tolerance(&self) -> f64 {
        let e = self.epsilon() * 1e9;
        1e-6 * e * e
    }

    pub fn bounds(&self) -> Aabb {
        let (lo, hi) = self.vertices().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
        Aabb { min: lo.as_vec3(), max: hi.as_vec3() }
    }
}

/// The part of a convex polygon below `plane` (points within `eps` of it count).
fn clip_polygon(poly: &[DVec3], plane: &Plane, eps: f64) -> Vec<DVec3> {
    let mut out = vec![];
    for (i, &p) in poly.iter().enumerate() {
        let q = poly[(i + 1) % poly.len()];
        let (dp, dq) = (plane.distance64(p), plane.distance64(q));
        if dp <= eps {
            out.push(p);
        }
        if (dp < -eps && dq > eps) || (dp > eps && dq < -eps) {
            out.push(p + (q - p) * (dp / (dp - dq)));
        }
    }
    out
}

/// The six half-spaces of a box, as planes it lies below.
pub fn box_planes(b: &Aabb) -> [Plane; 6] {
    std::array::from_fn(|i| {
        let axis = i / 2;
        if i % 2 == 0 {
            Plane::axis(axis, b.max[axis])
        } else {
            Plane::axis(axis, b.min[axis]).flipped()
        }
    })
}

/// Newell's normal of a polygon: its direction is the normal, its length the area.
fn newell(f: &[DVec3]) -> DVec3 {
    (0..f.len()).map(|i| f[i].cross(f[(i + 1) % f.len()])).sum::<DVec3>() * 0.5
}

/// Points on a plane ordered around their centroid (counter-clockwise seen along
/// `normal`), duplicates within `eps` removed.
fn convex_polygon(mut points: Vec<DVec3>, normal: DVec3, eps: f64) -> Vec<DVec3> {
    let mut unique: Vec<DVec3> = vec![];
    for p in points.drain(..) {
        if unique.iter().all(|q| q.distance(p) > eps) {
            unique.push(p);
        }
    }
    if unique.len() < 3 {
        return unique;
    }
    let c = unique.iter().sum::<DVec3>() / unique.len() as f64;
    let (u, v) = normal.normalize().any_orthonormal_pair();
    let angle = |p: &DVec3| libm::atan2((p - c).dot(v), (p - c).dot(u));
    unique.sort_by(|a, b| angle(a).total_cmp(&angle(b)));
    unique
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> Aabb {
        Aabb { min: Vec3::ZERO, max: Vec3::ONE }
    }

    #[test]
    fn a_box_has_its_volume_and_bounds() {
        let b = Aabb { min: Vec3::new(-1.0, 0.0, 2.0), max: Vec3::new(3.0, 0.5, 5.0) };
        let p = Polytope::from_box(&b);
        assert!((p.volume() - 6.0).abs() < 1e-12);
        assert_eq!(p.bounds(), b);
    }

    #[test]
    fn a_diagonal_cut_halves_the_cube() {
        let plane = Plane { normal: Vec3::new(1.0, 1.0, 0.0), offset: 1.0 };
        let [below, above] = Polytope::from_box(&unit()).split(&plane);
        let (below, above) = (below.unwrap(), above.unwrap());
        assert!((below.volume() - 0.5).abs() < 1e-9 && (above.volume() - 0.5).abs() < 1e-9);
        // A corner cut: the tetrahedron x + y + z < 1 has volume 1/6.
        let corner = Plane { normal: Vec3::ONE, offset: 1.0 };
        let [tet, rest] = Polytope::from_box(&unit()).split(&corner);
        assert!((tet.unwrap().volume() - 1.0 / 6.0).abs() < 1e-9);
        assert!((rest.unwrap().volume() - 5.0 / 6.0).abs() < 1e-9);
    }

    #[test]
    fn repeated_oblique_cuts_keep_the_volume_and_agree_with_sampling() {
        let planes = [
            Plane { normal: Vec3::new(0.3, -0.8, 0.52), offset: -0.1 },
            Plane { normal: Vec3::new(-0.6, 0.2, 0.77), offset: 0.4 },
            Plane { normal: Vec3::new(0.9, 0.4, -0.1), offset: 0.7 },
        ];
        let mut pieces = vec![(Polytope::from_box(&unit()), vec![])];
        for p in &planes {
            let mut next = vec![];
            for (piece, mut cuts) in pieces {
                let [b, a] = piece.split(p);
                if let Some(b) = b {
                    let mut c = cuts.clone();
                    c.push(*p);
                    next.push((b, c));
                }
                if let Some(a) = a {
                    cuts.push(p.flipped());
                    next.push((a, cuts));
                }
            }
            pieces = next;
        }
        let total: f64 = pieces.iter().map(|(p, _)| p.volume()).sum();
        assert!((total - 1.0).abs() < 1e-9, "pieces cover {total}");
        // Each piece's volume against a grid count of the points inside its half-spaces.
        let n = 40;
        for (piece, cuts) in &pieces {
            let inside = (0..n * n * n)
                .filter(|i| {
                    let p = (Vec3::new((i % n) as f32, ((i / n) % n) as f32, (i / (n * n)) as f32) + 0.5) / n as f32;
                    cuts.iter().all(|c| c.distance(p) < 0.0)
                })
                .count();
            let estimate = inside as f64 / (n * n * n) as f64;
            assert!((piece.volume() - estimate).abs() < 0.02, "{} vs {estimate}", piece.volume());
            assert_eq!(Polytope::from_cuts(&unit(), cuts).map(|p| p.volume() > 0.0), Some(true));
        }
    }

    #[test]
    fn the_two_sides_of_a_cut_share_a_face_and_far_cells_do_not() {
        let plane = Plane { normal: Vec3::new(1.0, 2.0, 0.0), offset: 1.5 };
        let [below, above] = Polytope::from_box(&unit()).split(&plane);
        let (below, above) = (below.unwrap(), above.unwrap());
        let above_region: Vec<Plane> = box_planes(&above.bounds()).into_iter().chain([plane.flipped()]).collect();
        let face = below.contact_area(&above_region);
        // The cut face: the plane crosses the cube's x–y square along a segment, times 1 in z.
        let expect = (Vec3::new(1.0, 0.25, 0.0) - Vec3::new(0.0, 0.75, 0.0)).length() as f64;
        assert!((face - expect).abs() < 1e-6, "{face} vs {expect}");
        let far = Aabb { min: Vec3::splat(2.0), max: Vec3::splat(3.0) };
        assert_eq!(below.contact_area(&box_planes(&far)), 0.0);
        // Boxes meeting at an edge only share no area.
        let edge = Aabb { min: Vec3::new(1.0, 1.0, 0.0), max: Vec3::new(2.0, 2.0, 1.0) };
        assert!(Polytope::from_box(&unit()).contact_area(&box_planes(&edge)) < 1e-9);
    }

    #[test]
    fn a_plane_missing_the_polytope_leaves_it_whole() {
        let [below, above] = Polytope::from_box(&unit()).split(&Plane::axis(0, 2.0));
        assert_eq!(above, None);
        assert!((below.unwrap().volume() - 1.0).abs() < 1e-12);
    }
}
