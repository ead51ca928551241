//! The culling experiment: every algorithm over one walkthrough on the simulated device,
//! frame by frame, with ground truth and accuracy (`vislab cull`).

use crate::error::{Error, Result};
use crate::scenes::LoadedScene;
use crate::walkthrough::CameraPath;
use rayon::prelude::*;
use vislab_culling::chc::{Chc, ChcParams};
use vislab_culling::chcpp::{ChcPlusPlus, ChcPlusPlusParams, Components};
use vislab_culling::ground_truth;
use vislab_culling::nohc::Nohc;
use vislab_culling::opt::Opt;
use vislab_culling::sw::StopAndWait;
use vislab_culling::vfc::Vfc;
use vislab_culling::{Culler, FrameInput, FrameReport, HierarchyParams, ObjectHierarchy};
use vislab_raster::device::{CostProfile, Device, FrameStats, ShaderMode, SimDevice};
use vislab_raster::{Channels, Frustum, Rasterizer};

/// One algorithm configuration of an experiment.
#[derive(Clone, Debug, PartialEq)]
pub enum Algorithm {
    Vfc,
    Sw {
        threshold: u64,
    },
    Chc(ChcParams),
    ChcPlusPlus(ChcPlusPlusParams),
    Nohc {
        threshold: u64,
    },
    Opt,
    /// Render the PVS of the camera's view cell (thesis 6.2.1).
    Pvs(std::sync::Arc<vislab_culling::pvs::file::PvsCells>),
    /// CHC++ processing only the objects in the PVS of the camera's view cell (6.2.1).
    ChcPlusPlusPvs(std::sync::Arc<vislab_culling::pvs::file::PvsCells>),
}

impl Algorithm {
    /// The names [`Algorithm::parse`] takes, in the order experiments run and report them.
    pub const NAMES: [&'static str; 6] = ["vfc", "sw", "chc", "chcpp", "nohc", "opt"];

    /// [`Algorithm::parse`] in the default configuration: every CHC++ component, a
    /// visible-pixel threshold of 0 and table 4.2's batch size.
    pub fn named(name: &str) -> Result<Algorithm> {
        Algorithm::parse(name, &[], 0, ChcPlusPlusParams::default().batch_size)
    }

    /// Parses `vfc`, `sw`, `chc`, `chcpp`, `nohc` or `opt`, with CHC++'s components
    /// switched off per `chcpp_off` and the visible-pixel `threshold`.
    pub fn parse(name: &str, chcpp_off: &[String], threshold: u64, batch: usize) -> Result<Algorithm> {
        Ok(match name {
            "vfc" => Algorithm::Vfc,
            "sw" => Algorithm::Sw { threshold },
            "chc" => Algorithm::Chc(ChcParams { threshold, ..ChcParams::default() }),
            "chcpp" => {
                let mut components = Components::ALL;
                for c in chcpp_off {
                    components = components.without(c).ok_or_else(|| {
                        Error::new(format!("--chcpp-off {c}"), "unknown component (expected B, R, TB, MQ, PFC or RQ)")
                    })?;
                }
                Algorithm::ChcPlusPlus(ChcPlusPlusParams {
                    threshold,
                    components,
                    batch_size: batch,
                    ..ChcPlusPlusParams::default()
                })
            }
            "nohc" => Algorithm::Nohc { threshold },
            "opt" => Algorithm::Opt,
            _ => {
                return Err(Error::new(
                    format!("--algorithms {name}"),
                    "unknown algorithm (expected vfc, sw, chc, chcpp, nohc or opt)",
                ))
            }
        })
    }

    fn culler(&self, setup: &Setup<'_>) -> Box<dyn Culler + Send> {
        match self {
            Algorithm::Vfc => Box::new(Vfc),
            Algorithm::Sw { threshold } => Box::new(StopAndWait { threshold: *threshold }),
            Algorithm::Chc(p) => Box::new(Chc::new(*p)),
            Algorithm::ChcPlusPlus(p) => Box::new(ChcPlusPlus::new(*p)),
            Algorithm::Nohc { threshold } => {
                Box::new(Nohc::new(setup.profile.clone(), setup.width, setup.height, *threshold))
            }
            Algorithm::Opt => Box::new(Opt),
            Algorithm::Pvs(cells) => Box::new(vislab_culling::pvs::culler::PvsCuller { cells: cells.clone() }),
            Algorithm::ChcPlusPlusPvs(cells) => Box::new(vislab_culling::pvs::restricted::PvsRestricted {
                cells: cells.clone(),
                inner: Box::new(ChcPlusPlus::new(ChcPlusPlusParams::default())),
            }),
        }
    }
}

/// Loads a view cell file for `scene`, refusing one made for another scene.
pub fn load_pvs(
    path: &std::path::Path,
    scene: &LoadedScene,
) -> Result<std::sync::Arc<vislab_culling::pvs::file::PvsCells>> {
    let text = crate::input::read_text(path)?;
    let cells = vislab_culling::pvs::file::PvsCells::parse(&text)
        .map_err(|(line, m)| Error::new(format!("{}:{line}", path.display()), m))?;
    let hash = scene.scene.geometry_hash();
    if cells.scene != scene.scene.name || cells.hash != hash {
        return Err(Error::new(
            path.display().to_string(),
            format!(
                "view cells of scene {} (hash {:016x}), not of {} (hash {hash:016x}) at this scale, seed and rotation",
                cells.scene, cells.hash, scene.scene.name
            ),
        ));
    }
    // The hash matches, so an object the scene lacks means the file was edited.
    let objects = scene.scene.objects.len() as u32;
    if let Some((cell, &o)) =
        cells.pvs.iter().enumerate().find_map(|(c, p)| p.iter().find(|&&o| o >= objects).map(|o| (c, o)))
    {
        return Err(Error::new(
            path.display().to_string(),
            format!("cell {cell}'s PVS names object {o}, but the scene has objects 0..{objects}"),
        ));
    }
    Ok(std::sync::Arc::new(cells))
}

/// What an experiment runs on.
pub struct Setup<'a> {
    pub scene: &'a LoadedScene,
    pub path: CameraPath,
    pub profile: CostProfile,
    pub width: u32,
    pub height: u32,
    /// Frames to run (the whole path when larger).
    pub frames: u32,
    pub shader_mode: ShaderMode,
    pub hierarchy: HierarchyParams,
}

/// One algorithm's figures for one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameRow {
    pub stats: FrameStats,
    pub wasted_queries: u64,
    pub rendered_leaves: u64,
    pub visible_leaves: u64,
    pub false_negative_leaves: u64,
    pub false_positive_leaves: u64,
    pub wrong_pixels: u64,
}

/// What a run gives besides the rows: per algorithm the report of the kept frame (for
/// classification images) and the final p_keep history (CHC++ only).
#[derive(Default)]
pub struct Extras {
    pub reports: Vec<FrameReport>,
    pub p_keep: Vec<Option<vislab_culling::pkeep::PKeep>>,
}

/// Runs `algorithms` over the walkthrough; returns per algorithm its frame rows, and the
/// extras (reports of frame `keep_frame`).
pub fn run(
    setup: &Setup<'_>,
    algorithms: &[Algorithm],
    keep_frame: Option<u32>,
    progress: &indicatif::ProgressBar,
) -> Result<(Vec<Vec<FrameRow>>, Extras)> {
    run_on(setup, algorithms, keep_frame, progress, &Backend::Sim)
}

/// Which device the algorithms run on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Backend {
    /// The simulated device with the setup's cost profile (virtual clocks).
    Sim,
    /// wgpu on the first adapter whose name contains `adapter` (wall-clock times).
    Wgpu { adapter: Option<String> },
}

impl Backend {
    /// `sim` or `wgpu`.
    pub fn parse(name: &str, adapter: Option<String>) -> Result<Backend> {
        match name {
            "sim" => Ok(Backend::Sim),
            "wgpu" => Ok(Backend::Wgpu { adapter }),
            _ => Err(Error::new(format!("--backend {name}"), "unknown backend (expected sim or wgpu)")),
        }
    }
}

/// A device whose depth buffer the frame loop reads back for ground truth checks.
trait FrameDevice: Device + Send {
    fn depth(&mut self) -> Vec<f32>;
}

impl FrameDevice for SimDevice<'_> {
    fn depth(&mut self) -> Vec<f32> {
        self.frame_buffers().depth
    }
}

impl FrameDevice for vislab_raster::device::gpu::GpuDevice<'_> {
    fn depth(&mut self) -> Vec<f32> {
        self.read_frame().depth
    }
}

/// [`run`] on a chosen backend. On wgpu the algorithms run one after the other, so
/// their wall-clock times do not disturb each other.
pub fn run_on(
    setup: &Setup<'_>,
    algorithms: &[Algorithm],
    keep_frame: Option<u32>,
    progress: &indicatif::ProgressBar,
    backend: &Backend,
) -> Result<(Vec<Vec<FrameRow>>, Extras)> {
    let scene = &setup.scene.scene;
    let frames = setup.frames.min(setup.path.frames);
    if frames == 0 {
        return Err(Error::new("--frames", "no frames to run"));
    }
    let mut hierarchy = crate::build_hierarchy(scene, 0, setup.hierarchy);
    let mut cullers: Vec<(Box<dyn Culler + Send>, Box<dyn FrameDevice + '_>)> = algorithms
        .iter()
        .map(|a| -> Result<(Box<dyn Culler + Send>, Box<dyn FrameDevice + '_>)> {
            let device: Box<dyn FrameDevice + '_> = match backend {
                Backend::Sim => {
                    let mut d =
                        SimDevice::new(scene, setup.profile.clone(), setup.width, setup.height, Channels::default());
                    d.shader_mode = setup.shader_mode;
                    Box::new(d)
                }
                Backend::Wgpu { adapter } => Box::new(
                    vislab_raster::device::gpu::GpuDevice::new(scene, setup.width, setup.height, adapter.as_deref())
                        .map_err(|e| Error::new("--backend wgpu", e))?,
                ),
            };
            Ok((a.culler(setup), device))
        })
        .collect::<Result<_>>()?;
    let parallel = *backend == Backend::Sim;
    let materials: Vec<u32> = scene.objects.iter().map(|o| o.material).collect();
    let mut truth = Rasterizer::new(setup.width, setup.height, Channels { ids: true, gbuffer: false });
    let mut rows = vec![Vec::with_capacity(frames as usize); algorithms.len()];
    let mut extras = Extras::default();
    let aspect = setup.width as f32 / setup.height as f32;
    progress.set_length(frames as u64);
    for frame in 0..frames {
        let bounds: Vec<_> = scene.objects.iter().map(|o| o.bounds(frame)).collect();
        hierarchy.rebuild_dynamic(&bounds);
        let camera = setup.path.camera(frame);
        let frustum = Frustum::from_view_projection(&camera.view_projection(aspect));
        let gt = crate::render::render_visible_set(&mut truth, setup.scene, &camera, frame, &frustum);
        let visible = ground_truth::visible_leaves(&hierarchy, &gt.ids);
        let visible_count = visible.iter().filter(|&&v| v).count() as u64;
        let leaf_of = ground_truth::leaf_of_objects(&hierarchy);
        let input = FrameInput {
            hierarchy: &hierarchy,
            camera: &camera,
            frustum,
            frame,
            visible_leaves: &visible,
            materials: &materials,
            potentially_visible: None,
        };
        let one = |(culler, device): &mut (Box<dyn Culler + Send>, Box<dyn FrameDevice + '_>)| {
            device.begin_frame(&camera, frame);
            let report = culler.render_frame(&input, device.as_mut());
            let stats = device.end_frame();
            let depth = device.depth();
            let row = FrameRow {
                stats,
                wasted_queries: wasted(&report, &hierarchy, &setup.profile),
                rendered_leaves: report.rendered_leaves.len() as u64,
                visible_leaves: visible_count,
                false_negative_leaves: ground_truth::false_negatives(
                    &hierarchy,
                    &leaf_of,
                    &report.rendered_leaves,
                    &gt.ids,
                    &depth,
                    &gt.depth,
                ),
                false_positive_leaves: ground_truth::false_positives(&visible, &report.rendered_leaves),
                wrong_pixels: ground_truth::wrong_pixels(&depth, &gt.depth),
            };
            (row, report)
        };
        let results: Vec<(FrameRow, FrameReport)> =
            if parallel { cullers.par_iter_mut().map(one).collect() } else { cullers.iter_mut().map(one).collect() };
        for (k, (row, report)) in results.into_iter().enumerate() {
            rows[k].push(row);
            if keep_frame == Some(frame) {
                extras.reports.push(report);
            }
        }
        progress.inc(1);
    }
    extras.p_keep = cullers.iter().map(|(c, _)| c.p_keep().cloned()).collect();
    Ok((rows, extras))
}

/// Queries that said visible, or whose fixed cost exceeds drawing their nodes'.
fn wasted(report: &FrameReport, h: &ObjectHierarchy, p: &CostProfile) -> u64 {
    let query = p.cpu_query_us + p.gpu_query_us;
    report
        .queries
        .iter()
        .filter(|q| {
            q.visible || {
                let render: f64 = q
                    .nodes
                    .iter()
                    .map(|&n| {
                        h.objects_of(n).len() as f64 * (p.cpu_draw_us + p.gpu_draw_us)
                            + h.node(n).triangles as f64 * p.gpu_triangle_ns * 1e-3
                    })
                    .sum();
                query > render
            }
        })
        .count() as u64
}

/// Runs one algorithm from frame 0 to `frame` (so it has its coherence) and returns the
/// last frame's statistics, timeline and report: what `vislab trace --algorithm` shows.
pub fn trace_algorithm(
    setup: &Setup<'_>,
    algorithm: &Algorithm,
    frame: u32,
) -> Result<(FrameStats, vislab_raster::device::Timeline, FrameReport)> {
    let scene = &setup.scene.scene;
    if frame >= setup.path.frames {
        return Err(Error::new(
            format!("--frame {frame}"),
            format!("path {} has frames 0..{}", setup.path.name, setup.path.frames),
        ));
    }
    let materials: Vec<u32> = scene.objects.iter().map(|o| o.material).collect();
    let mut hierarchy = crate::build_hierarchy(scene, 0, setup.hierarchy);
    let mut device = SimDevice::new(scene, setup.profile.clone(), setup.width, setup.height, Channels::default());
    device.shader_mode = setup.shader_mode;
    let mut culler = algorithm.culler(setup);
    let mut truth = Rasterizer::new(setup.width, setup.height, Channels { ids: true, gbuffer: false });
    let aspect = setup.width as f32 / setup.height as f32;
    let mut last = None;
    for f in 0..=frame {
        let bounds: Vec<_> = scene.objects.iter().map(|o| o.bounds(f)).collect();
        hierarchy.rebuild_dynamic(&bounds);
        let camera = setup.path.camera(f);
        let frustum = Frustum::from_view_projection(&camera.view_projection(aspect));
        let visible = if matches!(algorithm, Algorithm::Opt) {
            let gt = crate::render::render_visible_set(&mut truth, setup.scene, &camera, f, &frustum);
            ground_truth::visible_leaves(&hierarchy, &gt.ids)
        } else {
            vec![]
        };
        device.record_timeline(f == frame);
        let input = FrameInput {
            hierarchy: &hierarchy,
            camera: &camera,
            frustum,
            frame: f,
            visible_leaves: &visible,
            materials: &materials,
            potentially_visible: None,
        };
        device.begin_frame(&camera, f);
        let report = culler.render_frame(&input, &mut device);
        let stats = device.end_frame();
        last = Some((stats, report));
    }
    let (stats, report) = last.ok_or_else(|| Error::new("--frame", "no frame ran"))?;
    Ok((stats, device.timeline().clone(), report))
}
