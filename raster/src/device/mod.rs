//! The device interface that culling algorithms program against, so the same algorithm
//! code runs on the simulated device ([`sim`]) and on real hardware.
//!
//! A frame: [`Device::begin_frame`], then draws, state changes, occlusion queries
//! (one or more boxes each), non-blocking polls and blocking waits, and CPU work items
//! (hierarchy nodes visited, render-queue items sorted); [`Device::end_frame`] returns the
//! frame's statistics. Draws and queries switch the render state themselves when needed
//! (a draw needs its material's shading state, a query the query state with colour and
//! depth writes off); each switch is counted and costed as a state change.

#[cfg(feature = "wgpu")]
pub mod gpu;
pub mod profile;
pub mod sim;
pub mod timeline;

use crate::aabb::Aabb;
use crate::camera::Camera;

pub use profile::{CostProfile, ProfileError};
pub use sim::{ShaderMode, SimDevice};
pub use timeline::{Event, Lane, Timeline};

/// The render state a draw or query needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RenderState {
    /// Shading with a material (in depth-only or fixed shading, all materials share
    /// state 0).
    Shade(u32),
    /// Occlusion queries: colour and depth writes off.
    Query,
}

/// A query issued this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct QueryHandle(pub u32);

/// CPU work an algorithm reports, charged by the cost model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CpuWork {
    /// Hierarchy nodes visited by the traversal.
    Nodes,
    /// Render-queue items sorted by material.
    SortItems,
}

/// One frame's statistics. Times are simulated milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameStats {
    pub frame_ms: f64,
    pub cpu_busy_ms: f64,
    /// CPU time spent waiting for query results.
    pub cpu_stall_ms: f64,
    pub gpu_busy_ms: f64,
    /// GPU time with nothing to do (starvation).
    pub gpu_idle_ms: f64,
    pub draw_calls: u64,
    pub triangles: u64,
    pub fragments: u64,
    pub shaded_fragments: u64,
    /// Queries with one box.
    pub single_queries: u64,
    /// Queries with several boxes.
    pub multi_queries: u64,
    /// Boxes over all queries.
    pub query_boxes: u64,
    pub query_fragments: u64,
    pub state_changes: u64,
    pub polls: u64,
    pub nodes: u64,
    pub sorted_items: u64,
}

impl FrameStats {
    pub fn queries(&self) -> u64 {
        self.single_queries + self.multi_queries
    }
}

/// What a culling algorithm needs of a GPU; see the module documentation.
pub trait Device {
    /// Starts a frame of the scene at animation frame `frame`, seen by `camera`.
    fn begin_frame(&mut self, camera: &Camera, frame: u32);
    /// Sets the render state explicitly (draws and queries also switch it themselves).
    fn set_state(&mut self, state: RenderState);
    /// Draws scene object `object` at this frame's transform.
    fn draw(&mut self, object: u32);
    /// Issues an occlusion query over `boxes` (a multi-query when several).
    fn issue_query(&mut self, boxes: &[Aabb]) -> QueryHandle;
    /// The query's sample count if it is available now; never blocks.
    fn poll(&mut self, q: QueryHandle) -> Option<u64>;
    /// The query's sample count, waiting (stalling the CPU) until it is available.
    fn wait(&mut self, q: QueryHandle) -> u64;
    /// Charges CPU work.
    fn cpu_work(&mut self, work: CpuWork, count: u64);
    /// Ends the frame: waits for the GPU and returns the frame's statistics.
    fn end_frame(&mut self) -> FrameStats;
}
