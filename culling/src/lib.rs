//! # vislab-culling
//!
//! The object hierarchy (thesis 4.3) and the online occlusion culling algorithms of
//! thesis chapter 4, written against the device interface of `vislab-raster`:
//!
//! - [`vfc`] — hierarchical view-frustum culling;
//! - [`sw`] — hierarchical stop-and-wait occlusion culling;
//! - [`chc`] — Coherent Hierarchical Culling (Bittner et al. 2004);
//! - [`chcpp`] — CHC++ (thesis fig. 4.6, 4.7) with [`pkeep`] (eq. 4.1–4.5) and
//!   [`tight_bounds`] (4.3.4);
//! - [`nohc`] — Near Optimal Hierarchical Culling (Guthe et al. 2006);
//! - [`opt`] — renders the ground-truth visible leaves, no queries (the lower bound);
//! - [`ground_truth`] — visible leaves, false negatives, wrong pixels.

pub mod chc;
pub mod chcpp;
pub mod culler;
pub mod ground_truth;
pub mod hierarchy;
pub mod nohc;
pub mod opt;
pub mod pkeep;
pub mod pvs;
pub mod sw;
pub mod tight_bounds;
pub mod vfc;
pub mod visibility;

pub use culler::{Culler, FrameInput, FrameReport, QueryRecord};
pub use hierarchy::{HierarchyParams, Node, NodeId, ObjectHierarchy};
