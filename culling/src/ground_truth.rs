//! Ground truth of a frame and the accuracy of an algorithm against it: visible leaves
//! are those with at least one pixel in the full render's id buffer; a wrong pixel is one
//! whose final depth differs from the full render's by more than a relative tolerance
//! (depth, not ids, so coplanar ties do not count).

use crate::hierarchy::{NodeId, ObjectHierarchy};
use vislab_raster::NO_OBJECT;

/// Relative depth difference above which a pixel is wrong.
pub const DEPTH_TOLERANCE: f32 = 1e-6;

/// Per node: whether it is a leaf with a visible object, given the full render's ids.
pub fn visible_leaves(h: &ObjectHierarchy, ids: &[u32]) -> Vec<bool> {
    let mut object_visible = vec![false; h.objects.len()];
    for &id in ids {
        if id != NO_OBJECT {
            if let Some(v) = object_visible.get_mut(id as usize) {
                *v = true;
            }
        }
    }
    (0..h.nodes.len() as NodeId)
        .map(|n| h.is_leaf(n) && h.objects_of(n).iter().any(|&o| object_visible[o as usize]))
        .collect()
}

/// Pixels whose depth differs from the ground truth's beyond [`DEPTH_TOLERANCE`].
pub fn wrong_pixels(depth: &[f32], truth: &[f32]) -> u64 {
    depth.iter().zip(truth).filter(|(d, t)| (**d - **t).abs() > DEPTH_TOLERANCE * t.abs().max(1e-6)).count() as u64
}

/// Visible leaves not rendered.
pub fn false_negatives(visible: &[bool], rendered: &[NodeId]) -> u64 {
    let mut drawn = vec![false; visible.len()];
    rendered.iter().for_each(|&l| drawn[l as usize] = true);
    visible.iter().zip(&drawn).filter(|(v, d)| **v && !**d).count() as u64
}

/// Rendered leaves not visible.
pub fn false_positives(visible: &[bool], rendered: &[NodeId]) -> u64 {
    let mut drawn = vec![false; visible.len()];
    rendered.iter().for_each(|&l| drawn[l as usize] = true);
    visible.iter().zip(&drawn).filter(|(v, d)| !**v && **d).count() as u64
}
