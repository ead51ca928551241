//! The object space partition of thesis 3.5.2.1: a bounding volume hierarchy over the
//! scene's triangles whose leaves are the objects PVSs refer to. Every triangle lies in
//! exactly one leaf, so the hierarchy takes O(n) memory. It starts from an SAH subdivision
//! (3.5.5.4) and is refined by splitting a leaf with a plane: triangles go to the side of
//! their centroid (3.5.5.3).

use super::sampling::SceneRays;
use glam::Vec3;
use std::collections::BinaryHeap;
use vislab_raster::Aabb;

/// What the partition needs of each scene triangle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Triangles {
    pub centroid: Vec<Vec3>,
    pub bounds: Vec<Aabb>,
}

impl Triangles {
    /// The triangles a ray caster holds, in its order (the order of `Segment::triangles`).
    pub fn of_rays(rays: &SceneRays) -> Triangles {
        let mut t = Triangles::default();
        for i in 0..rays.triangle_count() {
            let [a, b, c] = rays.triangle(i);
            t.centroid.push((a + b + c) / 3.0);
            t.bounds.push(Aabb::from_points(&[a, b, c]));
        }
        t
    }

    pub fn len(&self) -> usize {
        self.centroid.len()
    }

    pub fn is_empty(&self) -> bool {
        self.centroid.is_empty()
    }
}

/// A hierarchy node: the triangles `order[first .. first + count]`.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectNode {
    pub bounds: Aabb,
    pub first: u32,
    pub count: u32,
    pub children: Option<[usize; 2]>,
}

/// The bounding volume hierarchy; its leaves are the objects.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectTree {
    pub nodes: Vec<ObjectNode>,
    /// Triangle indices; each node holds a contiguous range.
    pub order: Vec<u32>,
    /// The leaf node holding each triangle.
    pub leaf_of: Vec<u32>,
}

/// Bins per axis of the SAH build.
const SAH_BINS: usize = 16;

impl ObjectTree {
    /// One object holding every triangle.
    pub fn root(tris: &Triangles) -> ObjectTree {
        let order: Vec<u32> = (0..tris.len() as u32).collect();
        let mut tree = ObjectTree { nodes: vec![], order, leaf_of: vec![0; tris.len()] };
        let root = tree.node(tris, 0, tris.len() as u32);
        tree.nodes.push(root);
        tree
    }

    /// An SAH subdivision into `leaves` objects (fewer when leaves cannot be split): the
    /// leaf with the most triangles is split next, at its binned SAH optimum.
    pub fn sah(tris: &Triangles, leaves: usize) -> ObjectTree {
        let mut tree = ObjectTree::root(tris);
        let mut queue = BinaryHeap::from([(tree.nodes[0].count, std::cmp::Reverse(0usize))]);
        let mut count = 1;
        while count < leaves {
            let Some((_, std::cmp::Reverse(n))) = queue.pop() else { break };
            let Some((axis, position)) = tree.sah_plane(tris, n) else { continue };
            if let Some(children) = tree.split(tris, n, axis, position) {
                count += 1;
                for c in children {
                    queue.push((tree.nodes[c].count, std::cmp::Reverse(c)));
                }
            }
        }
        tree
    }

    fn node(&self, tris: &Triangles, first: u32, count: u32) -> ObjectNode {
        let range = &self.order[first as usize..(first + count) as usize];
        let bounds = range.iter().fold(Aabb::EMPTY, |b, &t| b.union(&tris.bounds[t as usize]));
        ObjectNode { bounds, first, count, children: None }
    }

    /// The triangles of node `n`.
    pub fn triangles(&self, n: usize) -> &[u32] {
        let node = &self.nodes[n];
        &self.order[node.first as usize..(node.first + node.count) as usize]
    }

    pub fn is_leaf(&self, n: usize) -> bool {
        self.nodes.get(n).is_some_and(|node| node.children.is_none())
    }

    /// Indices of the leaf nodes, in creation order.
    pub fn leaves(&self) -> Vec<usize> {
        (0..self.nodes.len()).filter(|&n| self.is_leaf(n)).collect()
    }

    /// Splits leaf `n`: triangles whose centroid lies below `axis` = `position` go to the
    /// first child. `None` (and no change) when either side would be empty.
    pub fn split(&mut self, tris: &Triangles, n: usize, axis: usize, position: f32) -> Option<[usize; 2]> {
        if !self.is_leaf(n) {
            return None;
        }
        let (first, count) = (self.nodes[n].first as usize, self.nodes[n].count as usize);
        let range = &mut self.order[first..first + count];
        let below = range.iter().filter(|&&t| tris.centroid[t as usize][axis] < position).count();
        if below == 0 || below == count {
            return None;
        }
        // A stable partition keeps the result independent of anything but the inputs.
        let (mut lo, mut hi): (Vec<u32>, Vec<u32>) =
            range.iter().partition(|&&t| tris.centroid[t as usize][axis] < position);
        lo.append(&mut hi);
        range.copy_from_slice(&lo);
        let a = self.node(tris, first as u32, below as u32);
        let b = self.node(tris, (first + below) as u32, (count - below) as u32);
        let children = [self.nodes.len(), self.nodes.len() + 1];
        self.nodes.push(a);
        self.nodes.push(b);
        self.nodes[n].children = Some(children);
        for c in children {
            for i in 0..self.nodes[c].count {
                let t = self.order[(self.nodes[c].first + i) as usize];
                self.leaf_of[t as usize] = c as u32;
            }
        }
        Some(children)
    }

    /// The binned SAH plane of node `n` (cost A_L·N_L + A_R·N_R over centroid bins).
    fn sah_plane(&self, tris: &Triangles, n: usize) -> Option<(usize, f32)> {
        let ids = self.triangles(n);
        let cb = ids.iter().fold(Aabb::EMPTY, |b, &t| b.union_point(tris.centroid[t as usize]));
        let mut best: Option<(f32, usize, f32)> = None;
        for axis in 0..3 {
            let (lo, hi) = (cb.min[axis], cb.max[axis]);
            if hi - lo <= f32::EPSILON * (1.0 + lo.abs()) {
                continue;
            }
            let mut bins = [(0u32, Aabb::EMPTY); SAH_BINS];
            let scale = SAH_BINS as f32 / (hi - lo);
            for &t in ids {
                let k = (((tris.centroid[t as usize][axis] - lo) * scale) as usize).min(SAH_BINS - 1);
                bins[k].0 += 1;
                bins[k].1 = bins[k].1.union(&tris.bounds[t as usize]);
            }
            // Suffix sums give the right side of every plane between bins.
            let mut right = [(0u32, Aabb::EMPTY); SAH_BINS];
            let mut acc = (0u32, Aabb::EMPTY);
            for k in (1..SAH_BINS).rev() {
                acc = (acc.0 + bins[k].0, acc.1.union(&bins[k].1));
                right[k] = acc;
            }
            let mut left = (0u32, Aabb::EMPTY);
            for k in 1..SAH_BINS {
                left = (left.0 + bins[k - 1].0, left.1.union(&bins[k - 1].1));
                if left.0 == 0 || right[k].0 == 0 {
                    continue;
                }
                let cost = left.1.surface_area() * left.0 as f32 + right[k].1.surface_area() * right[k].0 as f32;
                if best.is_none_or(|b| cost < b.0) {
                    best = Some((cost, axis, lo + k as f32 / scale));
                }
            }
        }
        best.map(|(_, axis, position)| (axis, position))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` small triangles along a line in x, one unit apart.
    fn row(n: usize) -> Triangles {
        let mut t = Triangles::default();
        for i in 0..n {
            let c = Vec3::new(i as f32, 0.0, 0.0);
            t.centroid.push(c);
            t.bounds.push(Aabb { min: c - 0.1, max: c + 0.1 });
        }
        t
    }

    #[test]
    fn sah_gives_the_requested_leaves_and_every_triangle_is_in_one() {
        let t = row(100);
        let tree = ObjectTree::sah(&t, 10);
        let leaves = tree.leaves();
        assert_eq!(leaves.len(), 10);
        let mut seen = vec![0; 100];
        for &l in &leaves {
            for &tri in tree.triangles(l) {
                seen[tri as usize] += 1;
                assert_eq!(tree.leaf_of[tri as usize] as usize, l);
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
    }

    #[test]
    fn a_split_goes_by_centroid_and_refuses_empty_sides() {
        let t = row(10);
        let mut tree = ObjectTree::root(&t);
        assert_eq!(tree.split(&t, 0, 0, -1.0), None);
        assert_eq!(tree.split(&t, 0, 1, 0.5), None);
        let [a, b] = tree.split(&t, 0, 0, 3.5).unwrap();
        assert_eq!(tree.triangles(a), &[0, 1, 2, 3]);
        assert_eq!(tree.nodes[b].count, 6);
        assert!((tree.nodes[a].bounds.max.x - 3.1).abs() < 1e-6);
        assert_eq!(tree.split(&t, 0, 0, 5.0), None, "an inner node does not split");
    }
}
