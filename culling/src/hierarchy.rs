//! The object hierarchy that every online culling algorithm traverses (thesis 4.3).
//!
//! A bounding volume hierarchy over object boxes: the static objects in a branch built
//! with obvhs's SAH-driven builder, the dynamic objects in a separate branch rebuilt every
//! frame with spatial-median splits, both joined under a common root (thesis 4.3.6.1).
//! Interior nodes holding at most `leaf_triangles` triangles are *virtual leaves*:
//! traversal treats them as leaves (thesis 4.3.4).
//!
//! Every node owns a contiguous range of [`ObjectHierarchy::objects`], so the objects
//! below any node are one slice.

use obvhs::aabb::Aabb as BvhAabb;
use obvhs::bvh2::builder::build_bvh2;
use obvhs::BvhBuildParams;
use std::ops::Range;
use std::time::Duration;
use vislab_raster::Aabb;

/// Index of a node in [`ObjectHierarchy::nodes`].
pub type NodeId = u32;

/// One hierarchy node.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub bounds: Aabb,
    /// Both children of an interior node; `None` for a real leaf.
    pub children: Option<[NodeId; 2]>,
    pub parent: Option<NodeId>,
    /// Triangles of all objects below.
    pub triangles: u64,
    /// The objects below, as a range of [`ObjectHierarchy::objects`].
    pub objects: Range<u32>,
    /// Whether traversal treats this node as a leaf (a real leaf, or an interior node
    /// under the triangle limit whose ancestors are not).
    pub virtual_leaf: bool,
    /// Distance from the root.
    pub depth: u32,
}

/// Build settings, documented with their defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HierarchyParams {
    /// Objects per real leaf of the static branch (the SAH collapse may put fewer).
    pub max_objects_per_leaf: u32,
    /// Interior nodes with at most this many triangles become virtual leaves (4.3.4).
    /// 0 turns virtual leaves off (only real leaves are leaves).
    pub leaf_triangles: u64,
}

impl Default for HierarchyParams {
    fn default() -> Self {
        HierarchyParams { max_objects_per_leaf: 4, leaf_triangles: 2_000 }
    }
}

/// The object hierarchy; see the module documentation.
#[derive(Clone, Debug)]
pub struct ObjectHierarchy {
    pub nodes: Vec<Node>,
    /// Object ids, ordered so that each node's objects are contiguous.
    pub objects: Vec<u32>,
    pub params: HierarchyParams,
    /// Node 0 is the common root of a static and a dynamic branch.
    joint_root: bool,
    /// Nodes `dynamic_start..` belong to the dynamic branch and are rebuilt each frame.
    dynamic_start: u32,
    /// `objects[dynamic_objects_start..]` are the dynamic objects.
    dynamic_objects_start: u32,
    object_triangles: Vec<u64>,
}

impl ObjectHierarchy {
    /// Builds the hierarchy over objects given by their world `bounds` at the current
    /// frame, `triangles` per object, and whether each is `dynamic`. The root is node 0;
    /// with no objects it is an empty leaf.
    pub fn build(bounds: &[Aabb], triangles: &[u64], dynamic: &[bool], params: HierarchyParams) -> Self {
        assert!(bounds.len() == triangles.len() && bounds.len() == dynamic.len());
        let statics: Vec<u32> = (0..bounds.len() as u32).filter(|&i| !dynamic[i as usize]).collect();
        let dynamics: Vec<u32> = (0..bounds.len() as u32).filter(|&i| dynamic[i as usize]).collect();
        let joint_root = !statics.is_empty() && !dynamics.is_empty();
        let mut h = ObjectHierarchy {
            nodes: Vec::new(),
            objects: Vec::with_capacity(bounds.len()),
            params,
            joint_root,
            dynamic_start: 0,
            dynamic_objects_start: 0,
            object_triangles: triangles.to_vec(),
        };
        if joint_root {
            h.nodes.push(Node {
                bounds: Aabb::EMPTY,
                children: None,
                parent: None,
                triangles: 0,
                objects: 0..bounds.len() as u32,
                virtual_leaf: false,
                depth: 0,
            });
        }
        if !statics.is_empty() {
            h.build_static(&statics, bounds);
        }
        h.dynamic_start = h.nodes.len() as u32;
        h.dynamic_objects_start = h.objects.len() as u32;
        h.objects.extend_from_slice(&dynamics);
        if bounds.is_empty() {
            h.nodes.push(Node {
                bounds: Aabb::EMPTY,
                children: None,
                parent: None,
                triangles: 0,
                objects: 0..0,
                virtual_leaf: true,
                depth: 0,
            });
            h.dynamic_start = 1;
        }
        h.rebuild_dynamic(bounds);
        h
    }

    pub fn root(&self) -> NodeId {
        0
    }

    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id as usize]
    }

    /// Whether traversal stops at `id` (a real or virtual leaf).
    pub fn is_leaf(&self, id: NodeId) -> bool {
        self.nodes[id as usize].virtual_leaf
    }

    /// The objects below `id`.
    pub fn objects_of(&self, id: NodeId) -> &[u32] {
        let r = &self.nodes[id as usize].objects;
        &self.objects[r.start as usize..r.end as usize]
    }

    /// The nodes traversal treats as leaves, in node order.
    pub fn leaves(&self) -> impl Iterator<Item = NodeId> + '_ {
        (0..self.nodes.len() as u32).filter(|&n| self.is_leaf(n))
    }

    /// The dynamic branch's node ids (rebuilt every frame).
    pub fn dynamic_nodes(&self) -> Range<NodeId> {
        self.dynamic_start..self.nodes.len() as u32
    }

    fn build_static(&mut self, statics: &[u32], bounds: &[Aabb]) {
        let boxes: Vec<BvhAabb> = statics
            .iter()
            .map(|&o| BvhAabb::new(bounds[o as usize].min.into(), bounds[o as usize].max.into()))
            .collect();
        let mut config = BvhBuildParams::medium_build();
        config.max_prims_per_leaf = self.params.max_objects_per_leaf.clamp(1, 255);
        let mut build_time = Duration::ZERO;
        let bvh = build_bvh2(&boxes, config, &mut build_time);
        let parent = self.joint_root.then_some(0);
        let mut preorder = Vec::new();
        self.copy_bvh(&bvh, 0, statics, parent, parent.map_or(0, |_| 1), &mut preorder);
        self.finish_subtree(&preorder);
    }

    /// Depth-first copy of an obvhs subtree, so each subtree's objects are contiguous.
    fn copy_bvh(
        &mut self,
        bvh: &obvhs::bvh2::Bvh2,
        src: usize,
        statics: &[u32],
        parent: Option<NodeId>,
        depth: u32,
        preorder: &mut Vec<NodeId>,
    ) -> NodeId {
        let n = &bvh.nodes[src];
        let id = self.nodes.len() as NodeId;
        let start = self.objects.len() as u32;
        let first = n.first_index as usize;
        if n.prim_count > 0 {
            for &p in &bvh.primitive_indices[first..first + n.prim_count as usize] {
                self.objects.push(statics[p as usize]);
            }
        }
        self.nodes.push(Node {
            bounds: Aabb::new(n.aabb.min.into(), n.aabb.max.into()),
            children: None,
            parent,
            triangles: 0,
            objects: start..start,
            virtual_leaf: false,
            depth,
        });
        preorder.push(id);
        if n.prim_count == 0 {
            let a = self.copy_bvh(bvh, first, statics, Some(id), depth + 1, preorder);
            let b = self.copy_bvh(bvh, first + 1, statics, Some(id), depth + 1, preorder);
            self.nodes[id as usize].children = Some([a, b]);
        }
        self.nodes[id as usize].objects.end = self.objects.len() as u32;
        id
    }

    /// Rebuilds the dynamic branch from the objects' world `bounds` at this frame with
    /// spatial-median splits on the longest axis (thesis 4.3.6.1). Classifications of the
    /// new nodes are recovered with [`ObjectHierarchy::pull_up_visibility`].
    pub fn rebuild_dynamic(&mut self, bounds: &[Aabb]) {
        let (start, end) = (self.dynamic_objects_start, self.objects.len() as u32);
        if start == end {
            return;
        }
        self.nodes.truncate(self.dynamic_start as usize);
        let parent = self.joint_root.then_some(0);
        let mut preorder = Vec::new();
        let d = self.median_split(start..end, bounds, parent, parent.map_or(0, |_| 1), &mut preorder);
        self.finish_subtree(&preorder);
        if self.joint_root {
            let s = 1;
            let (a, b) = (&self.nodes[s], &self.nodes[d as usize]);
            let (bounds, triangles) = (a.bounds.union(&b.bounds), a.triangles + b.triangles);
            let root = &mut self.nodes[0];
            root.children = Some([s as NodeId, d]);
            root.bounds = bounds;
            root.triangles = triangles;
        }
    }

    fn median_split(
        &mut self,
        range: Range<u32>,
        bounds: &[Aabb],
        parent: Option<NodeId>,
        depth: u32,
        preorder: &mut Vec<NodeId>,
    ) -> NodeId {
        let slice = &mut self.objects[range.start as usize..range.end as usize];
        let node_bounds = slice.iter().fold(Aabb::EMPTY, |b, &o| b.union(&bounds[o as usize]));
        let id = self.nodes.len() as NodeId;
        self.nodes.push(Node {
            bounds: node_bounds,
            children: None,
            parent,
            triangles: 0,
            objects: range.clone(),
            virtual_leaf: false,
            depth,
        });
        preorder.push(id);
        if slice.len() > 1 {
            let e = node_bounds.extent();
            let axis = if e.x >= e.y && e.x >= e.z {
                0
            } else if e.y >= e.z {
                1
            } else {
                2
            };
            let mid = node_bounds.center()[axis];
            let key = |o: u32| bounds[o as usize].center()[axis];
            slice.sort_by(|&a, &b| key(a).total_cmp(&key(b)).then(a.cmp(&b)));
            // Split at the spatial median; an object median when all centroids fall on
            // one side of it.
            let mut split = slice.partition_point(|&o| key(o) < mid);
            if split == 0 || split == slice.len() {
                split = slice.len() / 2;
            }
            let split = range.start + split as u32;
            let a = self.median_split(range.start..split, bounds, Some(id), depth + 1, preorder);
            let b = self.median_split(split..range.end, bounds, Some(id), depth + 1, preorder);
            self.nodes[id as usize].children = Some([a, b]);
        }
        id
    }

    /// Fills triangle counts bottom-up and marks virtual leaves top-down over the nodes
    /// of one branch, given in pre-order (parents before children).
    fn finish_subtree(&mut self, preorder: &[NodeId]) {
        for &id in preorder.iter().rev() {
            let tris = match self.nodes[id as usize].children {
                Some([a, b]) => self.nodes[a as usize].triangles + self.nodes[b as usize].triangles,
                None => self.objects_of(id).iter().map(|&o| self.object_triangles[o as usize]).sum(),
            };
            self.nodes[id as usize].triangles = tris;
        }
        let limit = self.params.leaf_triangles;
        // A node is a virtual leaf when it qualifies and no ancestor is a leaf.
        let mut below_leaf = vec![false; self.nodes.len()];
        for &id in preorder {
            let n = &self.nodes[id as usize];
            let hidden = n.parent.is_some_and(|p| self.nodes[p as usize].virtual_leaf || below_leaf[p as usize]);
            let leaf = n.children.is_none() || n.triangles <= limit;
            below_leaf[id as usize] = hidden;
            self.nodes[id as usize].virtual_leaf = leaf && !hidden;
        }
    }

    /// Visibility of the dynamic branch's nodes recovered from the objects' previous
    /// classifications: a node is visible if any object below it was (thesis 4.3.6.1).
    /// Returns one flag per node of [`ObjectHierarchy::dynamic_nodes`].
    pub fn pull_up_visibility(&self, object_visible: impl Fn(u32) -> bool) -> Vec<bool> {
        self.dynamic_nodes().map(|n| self.objects_of(n).iter().any(|&o| object_visible(o))).collect()
    }
}
