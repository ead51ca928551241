//! Ground truth of a frame and the accuracy of an algorithm against it: visible leaves
//! are those with at least one pixel in the full render's id buffer; a wrong pixel is one
//! whose final depth differs from the full render's by more than a relative tolerance
//! (depth, not ids, so coplanar ties do not count). A false negative is a visible leaf
//! that was not drawn and whose absence shows: it owns a wrong pixel. A leaf seen only
//! where other geometry lies at exactly the same depth (abutting ground tiles far away,
//! say) is visible in the id buffer, yet a query on it rightly finds no sample passing
//! the LESS test, and leaving it out changes no pixel; such ties are not counted.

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
    depth.iter().zip(truth).filter(|(d, t)| is_wrong(**d, **t)).count() as u64
}

/// The leaf holding each object (`NodeId::MAX` for none).
pub fn leaf_of_objects(h: &ObjectHierarchy) -> Vec<NodeId> {
    let mut leaf_of = vec![NodeId::MAX; h.objects.len()];
    for l in h.leaves() {
        for &o in h.objects_of(l) {
            leaf_of[o as usize] = l;
        }
    }
    leaf_of
}

/// Visible leaves not rendered that own a wrong pixel (see the module documentation);
/// `leaf_of` is [`leaf_of_objects`] of the frame's hierarchy.
pub fn false_negatives(
    h: &ObjectHierarchy,
    leaf_of: &[NodeId],
    rendered: &[NodeId],
    ids: &[u32],
    depth: &[f32],
    truth: &[f32],
) -> u64 {
    let mut drawn = vec![false; h.nodes.len()];
    rendered.iter().for_each(|&l| drawn[l as usize] = true);
    let mut missed = vec![false; h.nodes.len()];
    for ((&id, d), t) in ids.iter().zip(depth).zip(truth) {
        if id != NO_OBJECT && is_wrong(*d, *t) {
            if let Some(&l) = leaf_of.get(id as usize).filter(|&&l| l != NodeId::MAX) {
                missed[l as usize] |= !drawn[l as usize];
            }
        }
    }
    missed.iter().filter(|&&m| m).count() as u64
}

fn is_wrong(d: f32, t: f32) -> bool {
    (d - t).abs() > DEPTH_TOLERANCE * t.abs().max(1e-6)
}

/// Rendered leaves not visible.
pub fn false_positives(visible: &[bool], rendered: &[NodeId]) -> u64 {
    let mut drawn = vec![false; visible.len()];
    rendered.iter().for_each(|&l| drawn[l as usize] = true);
    visible.iter().zip(&drawn).filter(|(v, d)| !**v && **d).count() as u64
}
