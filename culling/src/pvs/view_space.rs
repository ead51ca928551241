//! The view space partition of the interleaved subdivision (thesis 3.5.2.1): an
//! axis-aligned kD-tree whose leaves are the view cells.

use super::bsp::clip;
use super::sampling::Segment;
use vislab_raster::Aabb;

/// A kD node; `split` is (axis, position, [below, above]) for inner nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewNode {
    pub bounds: Aabb,
    pub split: Option<(usize, f32, [usize; 2])>,
}

/// The kD-tree over view space (node 0 is the root).
#[derive(Clone, Debug, PartialEq)]
pub struct ViewTree {
    pub nodes: Vec<ViewNode>,
}

impl ViewTree {
    pub fn new(view_space: Aabb) -> ViewTree {
        ViewTree { nodes: vec![ViewNode { bounds: view_space, split: None }] }
    }

    pub fn is_leaf(&self, n: usize) -> bool {
        self.nodes.get(n).is_some_and(|node| node.split.is_none())
    }

    /// Indices of the leaf nodes, in creation order.
    pub fn leaves(&self) -> Vec<usize> {
        (0..self.nodes.len()).filter(|&n| self.is_leaf(n)).collect()
    }

    /// Splits leaf `n` at `axis` = `position`; returns the children (below, above).
    pub fn split(&mut self, n: usize, axis: usize, position: f32) -> [usize; 2] {
        let b = self.nodes[n].bounds;
        let (mut below, mut above) = (b, b);
        below.max[axis] = position;
        above.min[axis] = position;
        let children = [self.nodes.len(), self.nodes.len() + 1];
        self.nodes.push(ViewNode { bounds: below, split: None });
        self.nodes.push(ViewNode { bounds: above, split: None });
        self.nodes[n].split = Some((axis, position, children));
        children
    }

    /// Spatial median splits with a cycling axis down to `depth` (3.5.5.4).
    pub fn median(view_space: Aabb, depth: u32) -> ViewTree {
        let mut tree = ViewTree::new(view_space);
        let mut level = vec![0usize];
        for d in 0..depth {
            let axis = d as usize % 3;
            level = level
                .into_iter()
                .flat_map(|n| {
                    let b = tree.nodes[n].bounds;
                    tree.split(n, axis, 0.5 * (b.min[axis] + b.max[axis]))
                })
                .collect();
        }
        tree
    }

    /// The leaves below node `from` that segment `s` passes through, in tree order.
    pub fn leaves_of(&self, s: &Segment, from: usize, out: &mut Vec<u32>) {
        if clip(s, &self.nodes[from].bounds).is_none() {
            return;
        }
        let mut stack = vec![from];
        while let Some(n) = stack.pop() {
            match self.nodes[n].split {
                None => out.push(n as u32),
                Some((axis, position, [below, above])) => {
                    let Some((a, b)) = clip(s, &self.nodes[n].bounds) else { continue };
                    // A segment goes to each side it reaches into (as the BSP of 3.4 does).
                    if a[axis].max(b[axis]) > position {
                        stack.push(above);
                    }
                    if a[axis].min(b[axis]) < position {
                        stack.push(below);
                    }
                }
            }
        }
    }

    /// The leaf containing point `p` (ties go above the plane), if `p` is in view space.
    pub fn locate(&self, p: glam::Vec3) -> Option<usize> {
        if !self.nodes[0].bounds.contains_point(p) {
            return None;
        }
        let mut n = 0;
        while let Some((axis, position, children)) = self.nodes[n].split {
            n = children[(p[axis] >= position) as usize];
        }
        Some(n)
    }
}
