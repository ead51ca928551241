//! Per-node visibility classification carried from frame to frame by the coherent
//! algorithms (CHC, CHC++, NOHC), with the visibility persistence that CHC++'s
//! multi-queries estimate coherence from (thesis 4.3.3.1).

use crate::hierarchy::{NodeId, ObjectHierarchy};

/// The classification state of every node, plus each dynamic object's, from which the
/// rebuilt dynamic branch recovers its classification (thesis 4.3.6.1).
#[derive(Clone, Debug, Default)]
pub struct NodeVisibility {
    pub visible: Vec<bool>,
    /// Frame of the last visit plus one (0: never visited).
    pub last_visited: Vec<u32>,
    /// Whether the node was found outside the frustum at its last visit.
    pub frustum_culled: Vec<bool>,
    /// First frame in which a previously visible leaf is queried again (n_av).
    pub next_test: Vec<u32>,
    /// Frame in which the classification last changed (persistence = frame − this).
    pub changed: Vec<u32>,
    object_visible: Vec<bool>,
}

impl NodeVisibility {
    /// Prepares the state for `frame`: sizes the arrays, and gives the dynamic branch,
    /// rebuilt this frame, the classification pulled up from its objects' classification
    /// of the previous frame.
    pub fn begin_frame(&mut self, h: &ObjectHierarchy, frame: u32) {
        let n = h.nodes.len();
        self.visible.resize(n, false);
        self.last_visited.resize(n, 0);
        self.frustum_culled.resize(n, false);
        self.next_test.resize(n, 0);
        self.changed.resize(n, 0);
        self.object_visible.resize(h.objects.len().max(self.object_visible.len()), false);
        let dynamic = h.dynamic_nodes();
        let pulled = h.pull_up_visibility(|o| self.object_visible.get(o as usize).copied().unwrap_or(false));
        for (node, v) in dynamic.zip(pulled) {
            let i = node as usize;
            self.visible[i] = v;
            self.last_visited[i] = frame;
            self.frustum_culled[i] = false;
            self.next_test[i] = frame;
            self.changed[i] = frame;
        }
    }

    /// Remembers the dynamic objects' classification for the next frame's rebuild.
    pub fn end_frame(&mut self, h: &ObjectHierarchy) {
        for node in h.dynamic_nodes() {
            if h.is_leaf(node) {
                for &o in h.objects_of(node) {
                    self.object_visible[o as usize] = self.visible[node as usize];
                }
            }
        }
    }

    /// Whether the node was visible in the previous frame (CHC's `WasVisible`). With
    /// `keep_old` (thesis 4.3.5), a node whose subtree was frustum culled keeps the
    /// classification it had before.
    pub fn was_visible(&self, node: NodeId, frame: u32, keep_old: bool) -> bool {
        let i = node as usize;
        self.visible[i] && (keep_old || self.last_visited[i] == frame)
    }

    /// Whether the node was frustum culled at its visit in the previous frame.
    pub fn previously_frustum_culled(&self, node: NodeId, frame: u32) -> bool {
        self.frustum_culled[node as usize] && self.last_visited[node as usize] == frame
    }

    /// Marks a visit in `frame`.
    pub fn visit(&mut self, node: NodeId, frame: u32, frustum_culled: bool) {
        self.last_visited[node as usize] = frame + 1;
        self.frustum_culled[node as usize] = frustum_culled;
    }

    /// CHC's visit of a dequeued node: a node outside the frustum becomes invisible and
    /// `None` is returned; otherwise the node is invisible by default (pulled up later)
    /// and its previous visibility is returned.
    pub fn enter(&mut self, node: NodeId, frame: u32, in_frustum: bool) -> Option<bool> {
        if !in_frustum {
            self.visible[node as usize] = false;
            self.visit(node, frame, true);
            return None;
        }
        let was_visible = self.was_visible(node, frame, false);
        self.visit(node, frame, false);
        self.visible[node as usize] = false;
        Some(was_visible)
    }

    /// Frames the node has kept its classification.
    pub fn persistence(&self, node: NodeId, frame: u32) -> u32 {
        frame.saturating_sub(self.changed[node as usize])
    }

    /// Records a query result for the persistence count (the classification itself is
    /// set by the caller: pulled up when visible, cleared when not).
    pub fn note_result(&mut self, node: NodeId, visible: bool, was_visible: bool, frame: u32) {
        if visible != was_visible {
            self.changed[node as usize] = frame;
        }
    }

    /// Applies one node's query result (the single-node part of thesis fig. 4.7
    /// `HandleReturnedQuery`): a visible node is pulled up, an invisible one stays
    /// invisible. Returns whether the node turned visible, so its subtree must be
    /// traversed now.
    pub fn apply_result(
        &mut self,
        h: &ObjectHierarchy,
        node: NodeId,
        visible: bool,
        was_visible: bool,
        frame: u32,
    ) -> bool {
        self.note_result(node, visible, was_visible, frame);
        if visible {
            self.pull_up(h, node);
        } else {
            self.visible[node as usize] = false;
        }
        visible && !was_visible
    }

    /// Marks the node and its ancestors visible (CHC's `PullUpVisibility`).
    pub fn pull_up(&mut self, h: &ObjectHierarchy, node: NodeId) {
        let mut n = Some(node);
        while let Some(id) = n {
            if self.visible[id as usize] {
                break;
            }
            self.visible[id as usize] = true;
            n = h.node(id).parent;
        }
    }
}
