//! What every online culling algorithm shares: the interface the frame loop calls, the
//! per-frame input, the front-to-back distance queue, and how a leaf is rendered and a
//! node queried through the device.

use crate::hierarchy::{NodeId, ObjectHierarchy};
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use vislab_raster::device::{CpuWork, Device};
use vislab_raster::{Aabb, Camera, Containment, Frustum};

/// One frame as an algorithm sees it.
pub struct FrameInput<'a> {
    pub hierarchy: &'a ObjectHierarchy,
    pub camera: &'a Camera,
    pub frustum: Frustum,
    /// Frame index in the walkthrough (0, 1, ...).
    pub frame: u32,
    /// Ground truth: which nodes are visible leaves this frame (only OPT reads it).
    pub visible_leaves: &'a [bool],
    /// Each object's material, for render queues sorted by material.
    pub materials: &'a [u32],
    /// Per node: whether it holds a potentially visible object (PVS-restricted
    /// rendering, thesis 6.2.1); `None` when every object is.
    pub potentially_visible: Option<&'a [bool]>,
}

/// One answered query: the nodes it covered (several for a multi-query) and whether
/// it said visible.
#[derive(Clone, Debug, PartialEq)]
pub struct QueryRecord {
    pub nodes: Vec<NodeId>,
    pub visible: bool,
}

/// What an algorithm reports of a frame beyond the device statistics: what it drew and
/// what its queries said (the node classification view of thesis fig. 2.16 and 4.2).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameReport {
    /// Leaves whose objects were drawn.
    pub rendered_leaves: Vec<NodeId>,
    pub queries: Vec<QueryRecord>,
}

/// An online culling algorithm: renders one frame through a device, keeping whatever
/// state it carries from frame to frame.
pub trait Culler {
    /// The name the experiments use.
    fn name(&self) -> String;
    /// Renders the frame (between the device's begin and end of frame).
    fn render_frame(&mut self, input: &FrameInput<'_>, device: &mut dyn Device) -> FrameReport;
    /// The p_keep history, for algorithms that keep one (CHC++).
    fn p_keep(&self) -> Option<&crate::pkeep::PKeep> {
        None
    }
}

/// Front-to-back traversal order: nodes by distance from the eye to their box, ties by
/// node id, so the order is deterministic.
#[derive(Default)]
pub struct DistanceQueue {
    heap: BinaryHeap<Entry>,
}

#[derive(PartialEq)]
struct Entry(f32, NodeId, bool);

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl DistanceQueue {
    /// Pushes `node` with a flag carried along (thesis 4.3.5: "previously frustum
    /// culled" passed down to the subtree).
    pub fn push(&mut self, h: &ObjectHierarchy, eye: glam::Vec3, node: NodeId, flag: bool) {
        self.heap.push(Entry(box_distance(&h.node(node).bounds, eye), node, flag));
    }

    pub fn pop(&mut self) -> Option<(NodeId, bool)> {
        self.heap.pop().map(|e| (e.1, e.2))
    }

    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }
}

/// The query queue of CHC-style traversal: queries in issue order with their node and
/// whether it was previously visible. The front query is polled while there is other
/// work, and waited on when there is none.
#[derive(Default)]
pub struct QueryQueue {
    queue: std::collections::VecDeque<(NodeId, vislab_raster::device::QueryHandle, bool)>,
}

impl QueryQueue {
    pub fn push(&mut self, node: NodeId, query: vislab_raster::device::QueryHandle, was_visible: bool) {
        self.queue.push_back((node, query, was_visible));
    }

    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }

    /// The front query's node, visible pixels and previous visibility, if its result is
    /// available — or, with `wait`, once it is.
    pub fn next_result(&mut self, device: &mut dyn Device, wait: bool) -> Option<(NodeId, u64, bool)> {
        let &(n, q, was_visible) = self.queue.front()?;
        let pixels = if wait { device.wait(q) } else { device.poll(q)? };
        self.queue.pop_front();
        Some((n, pixels, was_visible))
    }
}

/// Distance from `eye` to the box (0 inside).
pub fn box_distance(b: &Aabb, eye: glam::Vec3) -> f32 {
    (b.min - eye).max(eye - b.max).max(glam::Vec3::ZERO).length()
}

/// Whether a node's box can be seen at all.
pub fn in_frustum(input: &FrameInput<'_>, node: NodeId) -> bool {
    input.potentially_visible.is_none_or(|pv| pv[node as usize])
        && input.frustum.classify(&input.hierarchy.node(node).bounds) != Containment::Outside
}

/// A query over a box the eye is inside, or that reaches the near plane, cannot be
/// trusted (its front faces are clipped away): such nodes count as visible unqueried.
pub fn eye_near(input: &FrameInput<'_>, b: &Aabb) -> bool {
    let margin = glam::Vec3::splat(input.camera.near * 2.0);
    Aabb::new(b.min - margin, b.max + margin).contains_point(input.camera.position)
}

/// Draws every object of leaf `leaf`.
pub fn render_leaf(h: &ObjectHierarchy, leaf: NodeId, device: &mut dyn Device, report: &mut FrameReport) {
    for &o in h.objects_of(leaf) {
        device.draw(o);
    }
    report.rendered_leaves.push(leaf);
}

/// Draws `objects` sorted by material (one state change per material), charging the
/// sort: the render queue of a game engine (thesis 4.3.2.3).
pub fn render_sorted(input: &FrameInput<'_>, objects: &mut Vec<u32>, device: &mut dyn Device) {
    if objects.is_empty() {
        return;
    }
    device.cpu_work(CpuWork::SortItems, objects.len() as u64);
    objects.sort_by_key(|&o| (input.materials.get(o as usize).copied().unwrap_or(0), o));
    for o in objects.drain(..) {
        device.draw(o);
    }
}

/// Charges the traversal's CPU cost of visiting one node.
pub fn visit(device: &mut dyn Device) {
    device.cpu_work(CpuWork::Nodes, 1);
}

/// A deterministic pseudo-random number in `0..n` for (seed, node, frame): independent
/// of traversal order and thread count.
pub fn hash_random(seed: u64, node: NodeId, frame: u32, n: u32) -> u32 {
    let mut z = seed ^ ((node as u64) << 32 | frame as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) % n.max(1) as u64) as u32
}
