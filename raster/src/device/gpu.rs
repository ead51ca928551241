//! The device interface on real hardware through wgpu 30 (cargo feature `wgpu`): the
//! same culling code that runs on the simulated device drives a GPU — or Mesa's lavapipe
//! on a machine without one.
//!
//! Object meshes live in vertex and index buffers; a draw pipeline writes depth and the
//! object id (an `R32Uint` target, for comparisons), a query pipeline tests depth with
//! colour and depth writes off. Draws are recorded and submitted with the next query, so
//! the GPU works while the CPU goes on; a query's result is resolved into a buffer that is
//! mapped asynchronously, so [`Device::poll`] sees real availability and
//! [`Device::wait`] really blocks. A multi-query draws all its boxes inside one occlusion
//! query. Frame and CPU times are wall-clock milliseconds of this machine; GPU busy time
//! comes from timestamps at the start and end of every pass where the adapter offers
//! timestamp queries (zero otherwise).
//!
//! The adapter comes from `WGPU_BACKEND` (vulkan, gl, …) and a name filter (the `adapter`
//! argument or `VISLAB_ADAPTER`); with no adapter, [`GpuDevice::new`] says so.

use super::{CpuWork, Device, FrameStats, QueryHandle, RenderState};
use crate::aabb::{Aabb, BOX_TRIANGLES};
use crate::camera::Camera;
use crate::scene::Scene;
use glam::Mat4;
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Bytes between per-draw uniform slots (wgpu's minimum dynamic offset alignment).
const SLOT: u64 = 256;
/// Occlusion queries in flight at most; beyond, the device waits and starts over.
const QUERY_CAPACITY: u32 = 4096;
/// Query box vertices between waits for the GPU.
const BOX_VERTICES: u64 = 36 * 8192;
const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const IDS: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
/// Depth is also written, as f32 bits, to an integer colour target: GL can neither copy
/// depth textures to buffers nor render to float targets.
const DEPTH_COPY: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;

const SHADER: &str = r#"
struct Draw { mvp: mat4x4<f32>, id: u32 };
@group(0) @binding(0) var<uniform> d: Draw;
@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    return d.mvp * vec4<f32>(p, 1.0);
}
struct Out { @location(0) id: u32, @location(1) z: u32 };
@fragment fn fs(@builtin(position) p: vec4<f32>) -> Out {
    return Out(d.id, bitcast<u32>(p.z));
}
"#;

struct Mesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

enum Command {
    Draw { object: u32, slot: u64 },
    Query { index: u32, first_vertex: u32, vertices: u32 },
}

/// Query results of one submission, mapped asynchronously.
struct Batch {
    first: u32,
    count: u32,
    /// The counts, then (with timestamps) the pass's start and end ticks.
    readback: wgpu::Buffer,
    /// 0 mapping, 1 mapped, 2 failed.
    mapped: Arc<AtomicU8>,
    read: bool,
}

/// A frame's depth (NDC, 0 near to 1 far) and object ids, row-major from the top.
pub struct GpuFrame {
    pub depth: Vec<f32>,
    pub ids: Vec<u32>,
}

/// The wgpu device.
pub struct GpuDevice<'a> {
    scene: &'a Scene,
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The adapter's name and backend, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)".
    pub adapter: String,
    width: u32,
    height: u32,
    depth_view: wgpu::TextureView,
    depth_copy_view: wgpu::TextureView,
    depth_copy: wgpu::Texture,
    ids_view: wgpu::TextureView,
    ids: wgpu::Texture,
    draw_pipeline: wgpu::RenderPipeline,
    query_pipeline: wgpu::RenderPipeline,
    uniforms: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    slots: u64,
    meshes: Vec<Option<Mesh>>,
    boxes: wgpu::Buffer,
    box_vertices: Vec<[f32; 3]>,
    box_flushed: u64,
    query_set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    /// Start and end of each pass, where the adapter offers timestamp queries.
    timestamps: Option<(wgpu::QuerySet, wgpu::Buffer)>,
    /// Nanoseconds per timestamp tick.
    tick_ns: f64,
    /// GPU time of this frame's passes so far.
    gpu_ns: f64,
    frame: u32,
    view_proj: Mat4,
    pending: Vec<Command>,
    /// Uniform slots written since the last flush: the first slot and their bytes (slots
    /// are handed out in order, so they are contiguous and go up in one write).
    uniform_first: u64,
    uniform_bytes: Vec<u8>,
    next_slot: u64,
    next_query: u32,
    /// Per query handle this frame: (query index, batch) once submitted.
    handles: Vec<(u32, Option<usize>)>,
    results: Vec<Option<u64>>,
    batches: Vec<Batch>,
    cleared: bool,
    state: Option<RenderState>,
    stats: FrameStats,
    frame_start: Instant,
}

impl<'a> GpuDevice<'a> {
    /// Opens the first adapter whose name contains `adapter` (or `VISLAB_ADAPTER`, or
    /// any) on the backends `WGPU_BACKEND` allows, with a `width` × `height` target.
    pub fn new(scene: &'a Scene, width: u32, height: u32, adapter: Option<&str>) -> Result<GpuDevice<'a>, String> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let filter = adapter.map(str::to_string).or_else(|| std::env::var("VISLAB_ADAPTER").ok());
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        let names: Vec<String> = adapters.iter().map(adapter_name).collect();
        let chosen = adapters
            .into_iter()
            .zip(&names)
            .find(|(_, n)| filter.as_deref().is_none_or(|f| n.to_lowercase().contains(&f.to_lowercase())))
            .map(|(a, _)| a)
            .ok_or_else(|| match (&filter, names.is_empty()) {
                (_, true) => "no wgpu adapter (on a machine without a GPU install Mesa's lavapipe: Debian packages mesa-vulkan-drivers and libvulkan1)".to_string(),
                (Some(f), false) => format!("no adapter matches '{f}' (found: {})", names.join(", ")),
                (None, false) => "no usable adapter".to_string(),
            })?;
        let name = adapter_name(&chosen);
        let timestamp_feature = chosen.features() & wgpu::Features::TIMESTAMP_QUERY;
        let (device, queue) = pollster::block_on(chosen.request_device(&wgpu::DeviceDescriptor {
            label: Some("vislab"),
            required_features: timestamp_feature,
            required_limits: chosen.limits(),
            ..Default::default()
        }))
        .map_err(|e| format!("{name}: {e}"))?;
        let timestamps = (!timestamp_feature.is_empty()).then(|| {
            let set = device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            });
            let resolve = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size: 16,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            (set, resolve)
        });
        let tick_ns = queue.get_timestamp_period() as f64;
        let texture = |format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: None,
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let (depth, depth_copy, ids) = (texture(DEPTH, usage), texture(DEPTH_COPY, usage), texture(IDS, usage));
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("vislab"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: None,
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(80),
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: None,
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |writes: bool| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(if writes { "draw" } else { "query" }),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: 12,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &wgpu::vertex_attr_array![0 => Float32x3],
                    })],
                },
                // The CPU rasterizer's conventions: counter-clockwise fronts, backs culled
                // for draws and query boxes alike.
                primitive: wgpu::PrimitiveState {
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: Some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH,
                    depth_write_enabled: Some(writes),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs"),
                    compilation_options: Default::default(),
                    targets: &[IDS, DEPTH_COPY].map(|format| {
                        Some(wgpu::ColorTargetState {
                            format,
                            blend: None,
                            write_mask: if writes { wgpu::ColorWrites::ALL } else { wgpu::ColorWrites::empty() },
                        })
                    }),
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let (draw_pipeline, query_pipeline) = (pipeline(true), pipeline(false));
        let slots = 2 * scene.objects.len() as u64 + 64;
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("uniforms"),
            size: slots * SLOT,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &uniforms,
                    offset: 0,
                    size: wgpu::BufferSize::new(80),
                }),
            }],
        });
        let boxes = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("query boxes"),
            size: BOX_VERTICES * 12,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let query_set = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("occlusion"),
            ty: wgpu::QueryType::Occlusion,
            count: QUERY_CAPACITY,
        });
        let resolve = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("resolve"),
            size: QUERY_CAPACITY as u64 * 8,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let meshes = scene.objects.iter().map(|o| upload(&device, &o.mesh)).collect();
        Ok(GpuDevice {
            scene,
            adapter: name,
            width,
            height,
            depth_view: depth.create_view(&Default::default()),
            depth_copy_view: depth_copy.create_view(&Default::default()),
            depth_copy,
            ids_view: ids.create_view(&Default::default()),
            ids,
            draw_pipeline,
            query_pipeline,
            uniforms,
            bind_group,
            slots,
            meshes,
            boxes,
            box_vertices: vec![],
            box_flushed: 0,
            query_set,
            resolve,
            timestamps,
            tick_ns,
            gpu_ns: 0.0,
            frame: 0,
            view_proj: Mat4::IDENTITY,
            pending: vec![],
            uniform_first: 0,
            uniform_bytes: vec![],
            next_slot: 1,
            next_query: 0,
            handles: vec![],
            results: vec![],
            batches: vec![],
            cleared: false,
            state: None,
            stats: FrameStats::default(),
            frame_start: Instant::now(),
            device,
            queue,
        })
    }

    fn switch_state(&mut self, s: RenderState) {
        if self.state != Some(s) {
            self.state = Some(s);
            self.stats.state_changes += 1;
        }
    }

    fn push_uniform(&mut self, slot: u64, mvp: Mat4, id: u32) {
        let mut bytes = [0u8; 80];
        for (i, v) in mvp.to_cols_array().iter().enumerate() {
            bytes[4 * i..4 * i + 4].copy_from_slice(&v.to_le_bytes());
        }
        bytes[64..68].copy_from_slice(&id.to_le_bytes());
        if self.uniform_bytes.is_empty() {
            self.uniform_first = slot;
        }
        let at = ((slot - self.uniform_first) * SLOT) as usize;
        self.uniform_bytes.resize(at + SLOT as usize, 0);
        self.uniform_bytes[at..at + 80].copy_from_slice(&bytes);
    }

    /// Submits the recorded draws and queries as one render pass, resolves its queries
    /// and starts mapping their results.
    fn flush(&mut self) {
        if self.pending.is_empty() && self.cleared {
            return;
        }
        if !self.uniform_bytes.is_empty() {
            self.queue.write_buffer(&self.uniforms, self.uniform_first * SLOT, &self.uniform_bytes);
            self.uniform_bytes.clear();
        }
        let new_vertices = &self.box_vertices[self.box_flushed as usize..];
        if !new_vertices.is_empty() {
            let bytes: Vec<u8> = new_vertices.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
            self.queue.write_buffer(&self.boxes, self.box_flushed * 12, &bytes);
            self.box_flushed = self.box_vertices.len() as u64;
        }
        let mut encoder = self.device.create_command_encoder(&Default::default());
        let commands = std::mem::take(&mut self.pending);
        let (mut first, mut last) = (u32::MAX, 0u32);
        {
            let load = !std::mem::replace(&mut self.cleared, true);
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: None,
                color_attachments: &[(&self.ids_view, u32::MAX as f64), (&self.depth_copy_view, 1f32.to_bits() as f64)]
                    .map(|(view, clear)| {
                        Some(wgpu::RenderPassColorAttachment {
                            view,
                            depth_slice: None,
                            resolve_target: None,
                            ops: wgpu::Operations {
                                load: if load {
                                    wgpu::LoadOp::Clear(wgpu::Color { r: clear, g: 0.0, b: 0.0, a: 0.0 })
                                } else {
                                    wgpu::LoadOp::Load
                                },
                                store: wgpu::StoreOp::Store,
                            },
                        })
                    }),
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: if load { wgpu::LoadOp::Clear(1.0) } else { wgpu::LoadOp::Load },
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: self.timestamps.as_ref().map(|(set, _)| wgpu::RenderPassTimestampWrites {
                    query_set: set,
                    beginning_of_pass_write_index: Some(0),
                    end_of_pass_write_index: Some(1),
                }),
                occlusion_query_set: Some(&self.query_set),
                multiview_mask: None,
            });
            for c in &commands {
                match *c {
                    Command::Draw { object, slot } => {
                        let Some(Some(mesh)) = self.meshes.get(object as usize) else { continue };
                        pass.set_pipeline(&self.draw_pipeline);
                        pass.set_bind_group(0, &self.bind_group, &[(slot * SLOT) as u32]);
                        pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                        pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                        pass.draw_indexed(0..mesh.count, 0, 0..1);
                    }
                    Command::Query { index, first_vertex, vertices } => {
                        pass.set_pipeline(&self.query_pipeline);
                        pass.set_bind_group(0, &self.bind_group, &[0]);
                        pass.set_vertex_buffer(0, self.boxes.slice(..));
                        pass.begin_occlusion_query(index);
                        pass.draw(first_vertex..first_vertex + vertices, 0..1);
                        pass.end_occlusion_query();
                        first = first.min(index);
                        last = last.max(index);
                    }
                }
            }
        }
        let (first, count) = if first == u32::MAX { (0, 0) } else { (first, last - first + 1) };
        let batch = (count > 0 || self.timestamps.is_some()).then(|| {
            let stamps = if self.timestamps.is_some() { 16 } else { 0 };
            let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("query results"),
                size: count as u64 * 8 + stamps,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            // Resolved to the start of the buffer (offsets must be 256-aligned) and copied
            // out in the same submission, so batches never overwrite each other.
            if count > 0 {
                encoder.resolve_query_set(&self.query_set, first..first + count, &self.resolve, 0);
                encoder.copy_buffer_to_buffer(&self.resolve, 0, &readback, 0, count as u64 * 8);
            }
            if let Some((set, resolve)) = &self.timestamps {
                encoder.resolve_query_set(set, 0..2, resolve, 0);
                encoder.copy_buffer_to_buffer(resolve, 0, &readback, count as u64 * 8, 16);
            }
            Batch { first, count, readback, mapped: Arc::new(AtomicU8::new(0)), read: false }
        });
        self.queue.submit([encoder.finish()]);
        if let Some(b) = batch {
            let flag = b.mapped.clone();
            b.readback
                .slice(..)
                .map_async(wgpu::MapMode::Read, move |r| flag.store(if r.is_ok() { 1 } else { 2 }, Ordering::Release));
            let index = self.batches.len();
            for h in self.handles.iter_mut().filter(|h| h.1.is_none() && h.0 >= b.first && h.0 < b.first + b.count) {
                h.1 = Some(index);
            }
            self.batches.push(b);
        }
    }

    /// Copies a mapped batch's counts into the handles' results.
    fn read_batch(&mut self, b: usize) {
        let batch = &mut self.batches[b];
        if batch.read || batch.mapped.load(Ordering::Acquire) == 0 {
            return;
        }
        let counts: Vec<u64> = match batch.readback.slice(..).get_mapped_range() {
            Ok(view) => view.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect(),
            Err(_) => vec![],
        };
        batch.readback.unmap();
        batch.read = true;
        let (first, count) = (batch.first, batch.count as usize);
        if self.timestamps.is_some() {
            if let [start, end] = counts[count..] {
                self.gpu_ns += end.saturating_sub(start) as f64 * self.tick_ns;
            }
        }
        for (h, (index, owner)) in self.handles.iter().enumerate() {
            if *owner == Some(b) {
                self.results[h] = Some(counts.get((index - first) as usize).copied().unwrap_or(0));
            }
        }
    }

    /// Waits until the GPU has finished everything submitted and every batch is read.
    fn drain(&mut self) {
        self.flush();
        let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
        for b in 0..self.batches.len() {
            self.read_batch(b);
        }
    }

    /// Whether the adapter measures GPU time with timestamp queries.
    pub fn has_timestamps(&self) -> bool {
        self.timestamps.is_some()
    }

    /// Reads the current depth and ids back (waits for the GPU).
    pub fn read_frame(&mut self) -> GpuFrame {
        self.drain();
        let row = (self.width as u64 * 4).div_ceil(256) * 256;
        let size = row * self.height as u64;
        let read = |texture: &wgpu::Texture, aspect| {
            let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let mut encoder = self.device.create_command_encoder(&Default::default());
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect },
                wgpu::TexelCopyBufferInfo {
                    buffer: &buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(row as u32),
                        rows_per_image: Some(self.height),
                    },
                },
                wgpu::Extent3d { width: self.width, height: self.height, depth_or_array_layers: 1 },
            );
            self.queue.submit([encoder.finish()]);
            buffer.slice(..).map_async(wgpu::MapMode::Read, |_| {});
            let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
            let mut words = Vec::with_capacity((self.width * self.height) as usize);
            if let Ok(view) = buffer.slice(..).get_mapped_range() {
                for y in 0..self.height as usize {
                    let start = y * row as usize;
                    let line = &view[start..start + self.width as usize * 4];
                    words.extend(line.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])));
                }
            }
            words
        };
        let depth = read(&self.depth_copy, wgpu::TextureAspect::All).into_iter().map(f32::from_bits).collect();
        let ids = read(&self.ids, wgpu::TextureAspect::All);
        GpuFrame { depth, ids }
    }
}

fn adapter_name(a: &wgpu::Adapter) -> String {
    let info = a.get_info();
    format!("{} ({:?})", info.name, info.backend)
}

fn upload(device: &wgpu::Device, mesh: &crate::scene::Mesh) -> Option<Mesh> {
    use wgpu::util::DeviceExt;
    if mesh.triangles.is_empty() {
        return None;
    }
    let n = mesh.positions.len() as u32;
    let indices: Vec<u32> = mesh.triangles.iter().filter(|t| t.iter().all(|&i| i < n)).flatten().copied().collect();
    let vertices: Vec<u8> = mesh.positions.iter().flat_map(|p| p.to_array()).flat_map(f32::to_le_bytes).collect();
    let index_bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
    let buffer = |contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents, usage })
    };
    Some(Mesh {
        vertices: buffer(&vertices, wgpu::BufferUsages::VERTEX),
        indices: buffer(&index_bytes, wgpu::BufferUsages::INDEX),
        count: indices.len() as u32,
    })
}

impl Device for GpuDevice<'_> {
    fn begin_frame(&mut self, camera: &Camera, frame: u32) {
        self.drain();
        self.frame = frame;
        self.view_proj = camera.projection(self.width as f32 / self.height as f32) * camera.view();
        self.stats = FrameStats::default();
        self.gpu_ns = 0.0;
        self.state = None;
        self.cleared = false;
        self.next_slot = 1;
        self.next_query = 0;
        self.handles.clear();
        self.results.clear();
        self.batches.clear();
        self.box_vertices.clear();
        self.box_flushed = 0;
        self.push_uniform(0, self.view_proj, u32::MAX);
        self.frame_start = Instant::now();
    }

    fn set_state(&mut self, state: RenderState) {
        self.switch_state(state);
    }

    fn draw(&mut self, object: u32) {
        let Some(o) = self.scene.objects.get(object as usize) else { return };
        self.switch_state(RenderState::Shade(o.material));
        if self.next_slot >= self.slots {
            // Every slot is in use this frame: let the GPU catch up and start over.
            self.drain();
            self.next_slot = 1;
        }
        let slot = self.next_slot;
        self.next_slot += 1;
        self.push_uniform(slot, self.view_proj * o.transform(self.frame), object);
        self.pending.push(Command::Draw { object, slot });
        self.stats.draw_calls += 1;
        self.stats.triangles += o.mesh.triangle_count() as u64;
    }

    fn issue_query(&mut self, boxes: &[Aabb]) -> QueryHandle {
        self.switch_state(RenderState::Query);
        if self.next_query >= QUERY_CAPACITY || self.box_vertices.len() as u64 + 36 * boxes.len() as u64 > BOX_VERTICES
        {
            self.drain();
            self.next_query = 0;
            self.box_vertices.clear();
            self.box_flushed = 0;
        }
        let first_vertex = self.box_vertices.len() as u32;
        for b in boxes {
            let c = b.corners();
            // The triangles the CPU rasterizer's query draws.
            for t in BOX_TRIANGLES {
                self.box_vertices.extend(t.map(|i| c[i].to_array()));
            }
        }
        let index = self.next_query;
        self.next_query += 1;
        self.pending.push(Command::Query { index, first_vertex, vertices: 36 * boxes.len() as u32 });
        if boxes.len() > 1 {
            self.stats.multi_queries += 1;
        } else {
            self.stats.single_queries += 1;
        }
        self.stats.query_boxes += boxes.len() as u64;
        self.handles.push((index, None));
        self.results.push(None);
        self.flush();
        QueryHandle(self.handles.len() as u32 - 1)
    }

    fn poll(&mut self, q: QueryHandle) -> Option<u64> {
        self.stats.polls += 1;
        let (_, batch) = *self.handles.get(q.0 as usize)?;
        let batch = batch?;
        if self.results[q.0 as usize].is_none() {
            let _ = self.device.poll(wgpu::PollType::Poll);
            self.read_batch(batch);
        }
        self.results[q.0 as usize]
    }

    fn wait(&mut self, q: QueryHandle) -> u64 {
        self.stats.polls += 1;
        let i = q.0 as usize;
        let Some(&(_, batch)) = self.handles.get(i) else { return 0 };
        if let Some(r) = self.results[i] {
            return r;
        }
        let start = Instant::now();
        if let Some(b) = batch {
            while self.batches[b].mapped.load(Ordering::Acquire) == 0 {
                if self.device.poll(wgpu::PollType::wait_indefinitely()).is_err() {
                    break;
                }
            }
            self.read_batch(b);
        }
        self.stats.cpu_stall_ms += start.elapsed().as_secs_f64() * 1e3;
        self.results[i].unwrap_or(0)
    }

    fn cpu_work(&mut self, work: CpuWork, count: u64) {
        match work {
            CpuWork::Nodes => self.stats.nodes += count,
            CpuWork::SortItems => self.stats.sorted_items += count,
        }
    }

    fn end_frame(&mut self) -> FrameStats {
        self.drain();
        let mut s = self.stats;
        s.frame_ms = self.frame_start.elapsed().as_secs_f64() * 1e3;
        s.cpu_busy_ms = (s.frame_ms - s.cpu_stall_ms).max(0.0);
        if self.timestamps.is_some() {
            s.gpu_busy_ms = self.gpu_ns * 1e-6;
            s.gpu_idle_ms = (s.frame_ms - s.gpu_busy_ms).max(0.0);
        }
        s
    }
}
