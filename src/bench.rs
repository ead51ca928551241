//! `vislab bench raster`: fixed rasterizer workloads, timed with the wall clock (a
//! benchmark, never a test). Each figure is the median of several runs, the thread
//! counts taking turns run by run.

use crate::scenes::{self, Scale};
use glam::{Mat4, Vec3};
use serde_json::{json, Value};
use std::time::{Duration, Instant};
use vislab_raster::block::Kernels;
use vislab_raster::{Aabb, Camera, Channels, Mesh, QueryMode, Rasterizer};

const RUNS: usize = 11;

/// The block kernels named by `--kernels`, or the fastest this CPU runs.
pub fn block_kernels(name: Option<&str>) -> crate::Result<Kernels> {
    let Some(name) = name else { return Ok(Kernels::detect()) };
    Kernels::named(name).ok_or_else(|| {
        let have: Vec<_> = Kernels::available().iter().map(|k| k.name()).collect();
        crate::Error::new(
            format!("--kernels {name}"),
            format!("not a set of block kernels this CPU runs (it runs {})", have.join(", ")),
        )
    })
}

/// The most threads a benchmark takes: far beyond any machine's cores it measures only
/// the scheduler, and a mistyped count would spawn threads until the system refuses.
const MAX_THREADS: usize = 1024;

/// A pool of `n` threads for a benchmark's `--threads`.
pub fn thread_pool(n: usize) -> crate::Result<rayon::ThreadPool> {
    if n == 0 {
        return Err(crate::Error::new("--threads 0", "thread count must be at least 1"));
    }
    if n > MAX_THREADS {
        return Err(crate::Error::new(format!("--threads {n}"), format!("thread count must be at most {MAX_THREADS}")));
    }
    rayon::ThreadPoolBuilder::new().num_threads(n).build().map_err(|e| crate::Error::new("--threads", e.to_string()))
}

/// The random-triangle workloads: name, leg length in pixels, front to back (also the
/// criterion benches').
pub const RANDOM: [(&str, f32, bool); 4] = [
    ("random10_b2f", 10.0, false),
    ("random10_f2b", 10.0, true),
    ("random50_b2f", 50.0, false),
    ("random50_f2b", 50.0, true),
];

/// The box-query workloads: name, and whether the buffer is fully covered (also the
/// criterion benches').
pub const QUERIES: [(&str, bool); 2] = [("query_hiz_reject", true), ("query_partial", false)];

/// The city frame's workload (also the criterion benches').
pub const CITY: &str = "city_frame";

/// The names of all workloads, in the order they run.
fn workload_names() -> impl Iterator<Item = &'static str> {
    RANDOM.iter().map(|w| w.0).chain([CITY]).chain(QUERIES.iter().map(|w| w.0))
}

/// Runs the workloads whose name contains `only` on each thread count, drawing with the
/// block kernels `k`, and returns the JSON report.
pub fn raster(threads: &[usize], only: &str, k: Kernels) -> crate::Result<Value> {
    if !workload_names().any(|w| w.contains(only)) {
        let names: Vec<_> = workload_names().collect();
        return Err(crate::Error::new(
            format!("--only {only}"),
            format!("no workload's name contains it (workloads: {})", names.join(", ")),
        ));
    }
    let pools = threads.iter().map(|&n| Ok((n, thread_pool(n)?))).collect::<crate::Result<Vec<_>>>()?;
    // Each pool's entries, in the order the workloads run.
    let mut entries: Vec<Vec<Value>> = vec![vec![]; pools.len()];
    let mut add = |runs: Vec<(f64, u64)>, entry: &dyn Fn(usize, f64, u64) -> Value| {
        for (((n, _), out), (secs, count)) in pools.iter().zip(&mut entries).zip(runs) {
            out.push(entry(*n, secs, count));
        }
    };
    for (name, legs, front_to_back) in RANDOM.into_iter().filter(|w| w.0.contains(only)) {
        let mesh = random_triangles(100_000, legs, front_to_back);
        let mut r = rasterizer(1920, 1080, Channels::default(), k);
        let runs = medians(&pools, || {
            timed(|| {
                r.begin_frame(Mat4::IDENTITY, Mat4::IDENTITY);
                r.draw(&mesh, &Mat4::IDENTITY, None, 0, 0, false);
                r.stats().fragments
            })
        });
        add(runs, &|n, secs, fragments| {
            entry(name, n, Some(1e-6 * 100_000.0 / secs), Some(1e-9 * fragments as f64 / secs), None)
        });
    }
    // Only for the city frame: generating the city takes longer than the other workloads.
    if CITY.contains(only) {
        let city = scenes::load("city", Scale::Default, 1)?;
        let cam = city.path("city/street")?.camera(0);
        let mut r = rasterizer(1024, 768, Channels { ids: true, gbuffer: false }, k);
        let runs = medians(&pools, || {
            timed(|| {
                crate::render::render_all(&mut r, &city, &cam, 0);
                r.stats().fragments
            })
        });
        let tris = city.scene.triangle_count() as f64;
        add(runs, &|n, secs, fragments| {
            entry(CITY, n, Some(1e-6 * tris / secs), Some(1e-9 * fragments as f64 / secs), None)
        });
    }
    for (name, covered) in QUERIES.into_iter().filter(|w| w.0.contains(only)) {
        let scene = QueryScene::new(covered);
        let (w, h) = QUERY_SCREEN;
        let mut r = rasterizer(w, h, Channels::default(), k);
        let runs = medians(&pools, || (scene.time_queries(&mut r, &scene.boxes).as_secs_f64(), 0));
        let per_query = 1e9 / scene.boxes.len() as f64;
        add(runs, &|n, secs, _| entry(name, n, None, None, Some(secs * per_query)));
    }
    let workloads: Vec<Value> = entries.into_iter().flatten().collect();
    Ok(json!({"machine": format!("{}, block kernels {}", machine(), k.name()), "workloads": workloads}))
}

fn rasterizer(width: u32, height: u32, channels: Channels, k: Kernels) -> Rasterizer {
    let mut r = Rasterizer::new(width, height, channels);
    r.set_block_kernels(k);
    r
}

fn entry(name: &str, threads: usize, mtri: Option<f64>, gpix: Option<f64>, ns: Option<f64>) -> Value {
    json!({"name": name, "threads": threads, "mtri_per_s": mtri, "gpix_per_s": gpix, "ns_per_query": ns})
}

/// The time in seconds of `f`, with the count it returns.
fn timed(f: impl FnOnce() -> u64) -> (f64, u64) {
    let t = Instant::now();
    let count = f();
    (t.elapsed().as_secs_f64(), count)
}

/// Times `run` (which returns a time in seconds and a count) [`RUNS`] times on each pool,
/// the pools taking turns, and returns each pool's median time with the count of its
/// last run. Taking turns, a change in the machine's speed (a shared machine's moves
/// between levels within seconds) falls on every thread count alike; each timed run
/// comes right after an untimed one on the same pool, so no pool is timed on threads
/// (and virtual CPUs) just woken from idling through another pool's run.
fn medians(pools: &[(usize, rayon::ThreadPool)], mut run: impl FnMut() -> (f64, u64) + Send) -> Vec<(f64, u64)> {
    let mut samples = vec![(Vec::with_capacity(RUNS), 0); pools.len()];
    for _ in 0..RUNS {
        for ((_, pool), (times, count)) in pools.iter().zip(&mut samples) {
            let (secs, c) = pool.install(|| {
                run();
                run()
            });
            *count = c;
            times.push(secs);
        }
    }
    samples
        .into_iter()
        .map(|(mut times, count)| {
            times.sort_by(f64::total_cmp);
            (times[RUNS / 2], count)
        })
        .collect()
}

/// `n` triangles in NDC at 1920×1080 with two legs of `legs` pixels at right angles,
/// sorted by depth.
pub fn random_triangles(n: usize, legs: f32, front_to_back: bool) -> Mesh {
    let mut rng = crate::rng::Rng::new(42);
    let (sx, sy) = (2.0 / 1920.0, 2.0 / 1080.0);
    let mut tris: Vec<(f32, [Vec3; 3])> = (0..n)
        .map(|_| {
            let (x, y, z) = (rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(0.05, 0.95));
            let a = rng.range(0.0, std::f32::consts::TAU);
            let (c, s) = (libm::cosf(a) * legs, libm::sinf(a) * legs);
            let p = Vec3::new(x, y, z);
            (z, [p, p + Vec3::new(c * sx, s * sy, 0.0), p + Vec3::new(-s * sx, c * sy, 0.0)])
        })
        .collect();
    tris.sort_by(|a, b| if front_to_back { a.0.total_cmp(&b.0) } else { b.0.total_cmp(&a.0) });
    Mesh {
        positions: tris.iter().flat_map(|t| t.1).collect(),
        triangles: (0..n as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect(),
    }
}

/// A query workload's scene at 1920×1080: an occluder over the whole screen (`covered`,
/// so hierarchical z rejects every box) or over its left half, and 2,000 boxes of 96×54
/// pixels behind it.
pub struct QueryScene {
    camera: Camera,
    wall: Mesh,
    pub boxes: Vec<Aabb>,
}

/// The screen the query workloads run on.
pub const QUERY_SCREEN: (u32, u32) = (1920, 1080);

impl QueryScene {
    /// The scene of the workload with the buffer fully `covered` or half covered.
    pub fn new(covered: bool) -> QueryScene {
        let (_, h) = QUERY_SCREEN;
        let camera = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, 1.0, 0.1, 100.0);
        let pixel = 2.0 * 10.0 * libm::tanf(0.5) / h as f32; // world size of a pixel at distance 10
        let occluder_right = if covered { 100.0 } else { 0.0 };
        let wall = Mesh {
            positions: vec![
                Vec3::new(-100.0, -100.0, -2.0),
                Vec3::new(occluder_right, -100.0, -2.0),
                Vec3::new(occluder_right, 100.0, -2.0),
                Vec3::new(-100.0, 100.0, -2.0),
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        };
        let mut rng = crate::rng::Rng::new(7);
        let boxes = (0..2000)
            .map(|_| {
                let c = Vec3::new(rng.range(-8.0, 8.0), rng.range(-4.0, 4.0), -10.0);
                let e = Vec3::new(48.0 * pixel, 27.0 * pixel, 0.5);
                Aabb::new(c - e, c + e)
            })
            .collect();
        QueryScene { camera, wall, boxes }
    }

    /// Starts a frame on `r` (of [`QUERY_SCREEN`]'s size) and draws the occluder, then
    /// issues one query per box of `boxes` and resolves them: the time of the queries alone.
    pub fn time_queries(&self, r: &mut Rasterizer, boxes: &[Aabb]) -> Duration {
        let (w, h) = QUERY_SCREEN;
        r.begin_frame(self.camera.view(), self.camera.projection(w as f32 / h as f32));
        r.draw(&self.wall, &Mat4::IDENTITY, None, 0, 0, false);
        r.flush();
        let t = Instant::now();
        let ids: Vec<_> = boxes.iter().map(|b| r.query(std::slice::from_ref(b), QueryMode::Count)).collect();
        let n: u64 = ids.iter().map(|&q| r.result(q)).sum();
        std::hint::black_box(n);
        t.elapsed()
    }
}

/// The CPU model and core count, from /proc/cpuinfo where there is one.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo").map_or_else(|_| "unknown CPU".into(), |s| describe_cpu(&s));
    format!("{cpu}, {} cores", std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The CPU's name from `/proc/cpuinfo`, with its family and model numbers: CPUs of one
/// name ("AMD EPYC" in a virtual machine) span generations whose vector units differ
/// (Zen 1 splits each AVX2 operation in two, Zen 3 does not), so figures are comparable
/// only where these match.
fn describe_cpu(cpuinfo: &str) -> String {
    let field = |name: &str| {
        cpuinfo.lines().find_map(|l| l.split_once(':').filter(|(k, _)| k.trim() == name).map(|(_, v)| v.trim()))
    };
    let name = field("model name").unwrap_or("unknown CPU");
    match (field("cpu family"), field("model")) {
        (Some(family), Some(model)) => format!("{name} (family {family}, model {model})"),
        _ => name.to_string(),
    }
}

/// `vislab bench device`: the simulated device's own bookkeeping on a default city frame
/// (every object drawn through the device) against the same draws straight on the
/// rasterizer, on the current thread pool.
pub fn device() -> crate::Result<Value> {
    use vislab_raster::device::{CostProfile, Device, SimDevice};
    let city = scenes::load("city", Scale::Default, 1)?;
    let cam = city.path("city/street")?.camera(0);
    let mut r = Rasterizer::new(1024, 768, Channels { ids: true, gbuffer: false });
    let mut d =
        SimDevice::new(&city.scene, CostProfile::zero("bench"), 1024, 768, Channels { ids: true, gbuffer: false });
    // Alternate the two, so a noisy neighbour slows both alike; medians of 11 pairs.
    let (mut raster, mut device) = (vec![], vec![]);
    for _ in 0..12 {
        let t = Instant::now();
        r.begin_frame(cam.view(), cam.projection(1024.0 / 768.0));
        for (id, o) in city.scene.objects.iter().enumerate() {
            r.draw(&o.mesh, &o.transform(0), None, id as u32, o.material, true);
        }
        std::hint::black_box(r.stats().written);
        raster.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        d.begin_frame(&cam, 0);
        for o in 0..city.scene.objects.len() as u32 {
            d.draw(o);
        }
        std::hint::black_box(d.end_frame().draw_calls);
        device.push(t.elapsed().as_secs_f64());
    }
    let med = |v: &mut Vec<f64>| {
        v.remove(0);
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (raster_s, device_s) = (med(&mut raster), med(&mut device));
    Ok(json!({
        "machine": machine(),
        "threads": rayon::current_num_threads(),
        "raster_ms": raster_s * 1e3,
        "device_ms": device_s * 1e3,
        "overhead_percent": 100.0 * (device_s - raster_s) / raster_s,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thread_counts_take_turns_and_each_gets_the_median_of_its_own_timed_runs() {
        let pools: Vec<_> = [1, 2, 3].map(|n| (n, thread_pool(n).unwrap())).into();
        let mut seen = vec![];
        // Run k of a pool of n threads (counted from 0) takes 10n + k seconds: the timed
        // ones are the odd k, each right after an untimed one on the same pool.
        let runs = medians(&pools, || {
            let n = rayon::current_num_threads();
            seen.push(n);
            let k = seen.iter().filter(|&&m| m == n).count() - 1;
            (10.0 * n as f64 + k as f64, seen.len() as u64)
        });
        let turns: Vec<usize> = (0..RUNS).flat_map(|_| [1, 1, 2, 2, 3, 3]).collect();
        assert_eq!(seen, turns);
        let middle = RUNS as f64; // the odd k of 1..2·RUNS, their median
        let last = seen.len() as u64;
        assert_eq!(runs, [(10.0 + middle, last - 4), (20.0 + middle, last - 2), (30.0 + middle, last)]);
    }

    #[test]
    fn the_cpu_is_named_with_its_family_and_model() {
        let info = "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 23\nmodel\t\t: 1\nmodel name\t: AMD EPYC\nstepping\t: 2\n";
        assert_eq!(describe_cpu(info), "AMD EPYC (family 23, model 1)");
        assert_eq!(describe_cpu("model name : Some CPU\n"), "Some CPU");
        assert_eq!(describe_cpu(""), "unknown CPU");
    }
}
