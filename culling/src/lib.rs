//! # vislab-culling
//!
//! The object hierarchy traversed by online occlusion culling (thesis chapter 4) and,
//! growing, the culling algorithms and visibility preprocessing of vislab.

pub mod hierarchy;

pub use hierarchy::{HierarchyParams, Node, NodeId, ObjectHierarchy};
