//! # vislab-raster
//!
//! The "GPU" of vislab: the scene model, cameras and frusta, and an exact tile-based
//! z-buffer rasterizer with occlusion queries and G-buffers:
//!
//! - [`clip`]: homogeneous clipping against near, far and a guard band;
//! - [`setup`]: fixed-point triangle setup (8 sub-pixel bits, top-left rule);
//! - [`setup_batch`]: the same setup four triangles at a time (AVX2 and scalar twin);
//! - [`span`]: the branch-free row kernels (AVX2 build and scalar twin);
//! - [`block`]: eight-pixel group kernels for small triangles (AVX2 and scalar twin);
//! - [`hiz`]: a tile's depth bounds for hierarchical z (AVX2 and scalar twin);
//! - [`rasterizer`]: the recorded stream of draws and queries, flushed over the tiles
//!   in parallel, and the frame's buffers;
//! - `arena`: the set-up draw triangles the tiles' bins index, in slabs;
//! - `draw_call`: a draw call's vertices transformed, its triangles clipped, set up and
//!   binned into tiles;
//! - `tile`: one tile's in-order run of its bin: hierarchical z, depth / id / G-buffer
//!   draws and exact occlusion-query counts;
//! - [`images`]: PNG and EXR output;
//! - [`device`]: the device interface and the simulated device (virtual CPU and GPU
//!   clocks, query latency, state-change costs).

pub mod aabb;
mod arena;
pub mod block;
pub mod camera;
pub mod clip;
pub mod corner_bounds;
pub mod device;
mod draw_call;
pub mod halton;
pub mod hiz;
pub mod images;
pub mod rasterizer;
pub mod scene;
pub mod setup;
pub mod setup_batch;
pub mod span;
#[cfg(test)]
mod test_rng;
mod tile;

pub use aabb::Aabb;
pub use camera::{Camera, Containment, Frustum};
pub use rasterizer::{
    Channels, Counts, DrawCall, DrawId, Frame, QueryId, QueryMode, RasterStats, Rasterizer, NO_OBJECT, TILE,
};
pub use scene::{Animation, Material, Mesh, Motion, Object, Scene, FPS};

// glam's SSE2 and NEON code round some operations differently, so every crate takes its
// scalar code (feature `scalar-math`, which also gives its vectors their fields' alignment):
// results then do not depend on the architecture (`.ci/cpu-identity`).
const _: () = assert!(
    std::mem::align_of::<glam::Vec4>() == 4,
    "glam must run its scalar code: enable its scalar-math feature (Cargo.toml)"
);
