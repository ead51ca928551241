//! The simulated device: draws and queries execute on the exact tile rasterizer, and
//! time comes from two virtual clocks driven by a linear cost model ([`CostProfile`]).
//!
//! - The CPU clock advances by the CPU cost of every API call and work item.
//! - A command reaches the GPU when it is submitted (the CPU time at the end of its API
//!   call) and starts when the GPU is also free; the GPU clock advances by its GPU cost.
//!   Fragment costs need the rasterizer's counts, so GPU times are settled lazily, when
//!   a result is needed, from the recorded commands in order.
//! - A query result becomes available a readback latency after the query completes on
//!   the GPU; a poll sees it only from then on; a wait moves the CPU clock to that
//!   moment (a stall).
//! - The frame lasts from its start until both clocks are done; the next frame starts
//!   there: `RT = max(ET_CPU, ET_GPU)` with stalls, the simplest form of the render-time
//!   model of Wimmer and Wonka (thesis eq. 2.2).
//!
//! Nothing reads the wall clock, so statistics are identical on any machine.

use super::profile::CostProfile;
use super::timeline::{Event, Lane, Timeline};
use super::{CpuWork, Device, FrameStats, QueryHandle, RenderState};
use crate::aabb::Aabb;
use crate::camera::Camera;
use crate::rasterizer::{Channels, DrawId, Frame, QueryId, QueryMode, Rasterizer};
use crate::scene::Scene;

/// How fragments are shaded (thesis fig. 4.10: shader complexity).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShaderMode {
    /// Depth only: no shading cost, one render state for all materials.
    DepthOnly,
    /// One fixed shader of cost 1 for all materials, one render state.
    Fixed,
    /// Each material's own shader (cost `Material::shader_cost`) and render state.
    Materials,
}

/// A command whose GPU time is not settled yet.
#[derive(Clone, Copy, Debug)]
enum Pending {
    Draw { draw: DrawId, object: u32, submit: f64, fixed: f64, shader: f64 },
    Query { index: usize, submit: f64 },
    State { submit: f64 },
}

#[derive(Clone, Copy, Debug)]
struct QueryState {
    raster: QueryId,
    /// Lower bound of its GPU completion, from fixed costs alone.
    earliest_done: f64,
    /// GPU completion, once settled.
    done: Option<f64>,
}

/// The simulated device; see the module documentation.
pub struct SimDevice<'a> {
    scene: &'a Scene,
    pub profile: CostProfile,
    pub shader_mode: ShaderMode,
    raster: Rasterizer,
    frame: u32,
    /// Clocks in microseconds.
    cpu: f64,
    gpu: f64,
    /// GPU clock counting only the fixed costs of pending commands (a lower bound).
    gpu_earliest: f64,
    frame_start: f64,
    state: Option<RenderState>,
    pending: Vec<Pending>,
    queries: Vec<QueryState>,
    stats: FrameStats,
    record: bool,
    timeline: Timeline,
}

impl<'a> SimDevice<'a> {
    pub fn new(scene: &'a Scene, profile: CostProfile, width: u32, height: u32, channels: Channels) -> Self {
        SimDevice {
            scene,
            profile,
            shader_mode: ShaderMode::Materials,
            raster: Rasterizer::new(width, height, channels),
            frame: 0,
            cpu: 0.0,
            gpu: 0.0,
            gpu_earliest: 0.0,
            frame_start: 0.0,
            state: None,
            pending: Vec::new(),
            queries: Vec::new(),
            stats: FrameStats::default(),
            record: false,
            timeline: Timeline::default(),
        }
    }

    /// Keep each frame's timeline (see [`SimDevice::timeline`]).
    pub fn record_timeline(&mut self, on: bool) {
        self.record = on;
    }

    /// The current frame's events so far.
    pub fn timeline(&self) -> &Timeline {
        &self.timeline
    }

    /// The rendered frame's buffers (settles all work).
    pub fn frame_buffers(&mut self) -> Frame {
        self.raster.frame()
    }

    /// Simulated time since the first frame began, in microseconds.
    pub fn now_us(&self) -> f64 {
        self.cpu
    }

    /// Advances the CPU clock; the event's detail is only formatted when recording.
    fn cpu_event(&mut self, kind: &'static str, detail: impl FnOnce() -> String, dur: f64) {
        if self.record && dur > 0.0 {
            self.timeline.events.push(Event {
                lane: Lane::Cpu,
                kind,
                detail: detail(),
                start_us: self.cpu - self.frame_start,
                dur_us: dur,
            });
        }
        self.cpu += dur;
        self.stats.cpu_busy_ms += dur * 1e-3;
    }

    /// Queues a command for the GPU, keeping the lower-bound clock current.
    fn submit(&mut self, p: Pending, fixed: f64) {
        self.gpu_earliest = self.gpu_earliest.max(self.cpu) + fixed;
        self.pending.push(p);
    }

    fn switch_state(&mut self, to: RenderState) {
        if self.state == Some(to) {
            return;
        }
        self.state = Some(to);
        self.stats.state_changes += 1;
        let detail = move || match to {
            RenderState::Query => "query".to_string(),
            RenderState::Shade(m) => format!("material {m}"),
        };
        self.cpu_event("state", detail, self.profile.cpu_state_change_us);
        self.submit(Pending::State { submit: self.cpu }, self.profile.gpu_state_change_us);
    }

    /// Runs the rasterizer and settles the GPU times of all pending commands, in order.
    fn settle(&mut self) {
        if self.pending.is_empty() {
            return;
        }
        self.raster.flush();
        let p = self.profile.clone();
        for cmd in std::mem::take(&mut self.pending) {
            let (submit, dur, kind, detail) = match cmd {
                Pending::Draw { draw, object, submit, fixed, shader } => {
                    let c = self.raster.draw_counts(draw);
                    self.stats.fragments += c.covered;
                    self.stats.shaded_fragments += c.passed;
                    let frag = (c.covered as f64 * p.gpu_fragment_ns
                        + c.passed as f64 * p.gpu_shaded_fragment_ns * shader)
                        * 1e-3;
                    (submit, fixed + frag, "draw", Some(object as usize))
                }
                Pending::Query { index, submit } => {
                    let c = self.raster.query_counts(self.queries[index].raster);
                    self.stats.query_fragments += c.covered;
                    (submit, p.gpu_query_us + c.covered as f64 * p.gpu_query_fragment_ns * 1e-3, "query", Some(index))
                }
                Pending::State { submit } => (submit, p.gpu_state_change_us, "state", None),
            };
            let start = self.gpu.max(submit);
            if self.record {
                if start > self.gpu && self.gpu >= self.frame_start {
                    let idle = start - self.gpu;
                    self.timeline.events.push(Event {
                        lane: Lane::Gpu,
                        kind: "idle",
                        detail: String::new(),
                        start_us: self.gpu - self.frame_start,
                        dur_us: idle,
                    });
                }
                if dur > 0.0 {
                    self.timeline.events.push(Event {
                        lane: Lane::Gpu,
                        kind,
                        detail: detail.map_or(String::new(), |d| d.to_string()),
                        start_us: start - self.frame_start,
                        dur_us: dur,
                    });
                }
            }
            self.gpu = start + dur;
            self.stats.gpu_busy_ms += dur * 1e-3;
            if let Pending::Query { index, .. } = cmd {
                self.queries[index].done = Some(self.gpu);
            }
        }
        self.gpu_earliest = self.gpu;
    }

    /// When the query's result reaches the CPU, settling GPU times if they matter.
    fn available_at(&mut self, q: usize) -> f64 {
        if self.queries[q].done.is_none() {
            self.settle();
        }
        self.queries[q].done.unwrap_or(self.gpu) + self.profile.readback_latency_us
    }
}

impl Device for SimDevice<'_> {
    fn begin_frame(&mut self, camera: &Camera, frame: u32) {
        self.frame = frame;
        self.frame_start = self.cpu;
        self.stats = FrameStats::default();
        self.timeline.events.clear();
        self.queries.clear();
        self.state = None;
        let aspect = self.raster.width() as f32 / self.raster.height() as f32;
        self.raster.begin_frame(camera.view(), camera.projection(aspect));
    }

    fn set_state(&mut self, state: RenderState) {
        let state = match (state, self.shader_mode) {
            (RenderState::Shade(_), ShaderMode::DepthOnly | ShaderMode::Fixed) => RenderState::Shade(0),
            (s, _) => s,
        };
        self.switch_state(state);
    }

    fn draw(&mut self, object: u32) {
        let Some(o) = self.scene.objects.get(object as usize) else { return };
        let (material, shader) = match self.shader_mode {
            ShaderMode::DepthOnly => (0, 0.0),
            ShaderMode::Fixed => (0, 1.0),
            ShaderMode::Materials => {
                (o.material, self.scene.materials.get(o.material as usize).map_or(1.0, |m| m.shader_cost as f64))
            }
        };
        self.switch_state(RenderState::Shade(material));
        self.cpu_event("draw", || object.to_string(), self.profile.cpu_draw_us);
        let model = o.transform(self.frame);
        let prev = o.is_dynamic().then(|| o.previous_transform(self.frame));
        let draw = self.raster.draw(&o.mesh, &model, prev.as_ref(), object, o.material, true);
        let tris = o.mesh.triangle_count() as u64;
        self.stats.draw_calls += 1;
        self.stats.triangles += tris;
        let fixed = self.profile.gpu_draw_us + tris as f64 * self.profile.gpu_triangle_ns * 1e-3;
        self.submit(Pending::Draw { draw, object, submit: self.cpu, fixed, shader }, fixed);
    }

    fn issue_query(&mut self, boxes: &[Aabb]) -> QueryHandle {
        self.switch_state(RenderState::Query);
        let index = self.queries.len();
        self.cpu_event("query", || index.to_string(), self.profile.cpu_query_us);
        let raster = self.raster.query(boxes, QueryMode::Count);
        if boxes.len() > 1 {
            self.stats.multi_queries += 1;
        } else {
            self.stats.single_queries += 1;
        }
        self.stats.query_boxes += boxes.len() as u64;
        self.submit(Pending::Query { index, submit: self.cpu }, self.profile.gpu_query_us);
        self.queries.push(QueryState { raster, earliest_done: self.gpu_earliest, done: None });
        QueryHandle(index as u32)
    }

    fn poll(&mut self, q: QueryHandle) -> Option<u64> {
        let i = q.0 as usize;
        self.stats.polls += 1;
        self.cpu_event("poll", || i.to_string(), self.profile.cpu_poll_us);
        let state = *self.queries.get(i)?;
        // Fragment costs only delay completion: if even the fixed costs put the result
        // in the future, it is not available and the rasterizer need not run yet.
        if state.done.is_none() && state.earliest_done + self.profile.readback_latency_us > self.cpu {
            return None;
        }
        (self.available_at(i) <= self.cpu).then(|| self.raster.result(state.raster))
    }

    fn wait(&mut self, q: QueryHandle) -> u64 {
        let i = q.0 as usize;
        if i >= self.queries.len() {
            return 0;
        }
        self.stats.polls += 1;
        self.cpu_event("wait", || i.to_string(), self.profile.cpu_poll_us);
        let at = self.available_at(i);
        if at > self.cpu {
            let stall = at - self.cpu;
            if self.record {
                self.timeline.events.push(Event {
                    lane: Lane::Cpu,
                    kind: "stall",
                    detail: i.to_string(),
                    start_us: self.cpu - self.frame_start,
                    dur_us: stall,
                });
            }
            self.stats.cpu_stall_ms += stall * 1e-3;
            self.cpu = at;
        }
        self.raster.result(self.queries[i].raster)
    }

    fn cpu_work(&mut self, work: CpuWork, count: u64) {
        let (kind, ns) = match work {
            CpuWork::Nodes => {
                self.stats.nodes += count;
                ("nodes", self.profile.cpu_node_ns)
            }
            CpuWork::SortItems => {
                self.stats.sorted_items += count;
                ("sort", self.profile.cpu_sort_item_ns)
            }
        };
        self.cpu_event(kind, || count.to_string(), count as f64 * ns * 1e-3);
    }

    fn end_frame(&mut self) -> FrameStats {
        self.settle();
        let end = self.cpu.max(self.gpu);
        if self.profile.frame_us > 0.0 {
            self.cpu = end;
            self.cpu_event("frame", String::new, self.profile.frame_us);
        }
        let end = end + self.profile.frame_us;
        let mut s = self.stats;
        s.frame_ms = (end - self.frame_start) * 1e-3;
        s.gpu_idle_ms = (s.frame_ms - s.gpu_busy_ms).max(0.0);
        if self.record && end > self.gpu {
            self.timeline.events.push(Event {
                lane: Lane::Gpu,
                kind: "idle",
                detail: String::new(),
                start_us: self.gpu - self.frame_start,
                dur_us: end - self.gpu,
            });
        }
        self.cpu = end;
        self.gpu = end;
        self.gpu_earliest = end;
        self.stats = s;
        s
    }
}
