//! # vislab-raster
//!
//! The "GPU" of vislab: the scene model, cameras and frusta, and (growing) an exact
//! tile-based z-buffer rasterizer with occlusion queries and G-buffers.

pub mod aabb;
pub mod camera;
pub mod scene;

pub use aabb::Aabb;
pub use camera::{Camera, Containment, Frustum};
pub use scene::{Animation, Material, Mesh, Motion, Object, Scene, FPS};
