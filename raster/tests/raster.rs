//! Correctness of the tile rasterizer: watertightness, exact depth, clipping, exact
//! query counts against a deliberately simple per-pixel reference, thread independence.

use glam::{Mat4, Vec3, Vec4};
use vislab_raster::block::Kernels;
use vislab_raster::clip::{clip_triangle, guard, ClipVertex};
use vislab_raster::rasterizer::{CLEAR_DEPTH, NO_OBJECT, TILE};
use vislab_raster::setup::setup;
use vislab_raster::{Aabb, Camera, Channels, Counts, DrawCall, Mesh, QueryMode, RasterStats, Rasterizer};

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// A grid of `n`×`n` quads over NDC [-1, 1]², interior vertices jittered, at depth z.
fn screen_grid(n: u32, jitter: f32, rng: &mut Rng) -> Mesh {
    let mut m = Mesh::default();
    for j in 0..=n {
        for i in 0..=n {
            let inner = i > 0 && i < n && j > 0 && j < n;
            let d = if inner { jitter / n as f32 } else { 0.0 };
            let x = -1.0 + 2.0 * i as f32 / n as f32 + d * (rng.f() - 0.5);
            let y = -1.0 + 2.0 * j as f32 / n as f32 + d * (rng.f() - 0.5);
            m.positions.push(Vec3::new(x, y, 0.5 + 0.1 * rng.f()));
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            let (b, c, d) = (a + 1, a + n + 1, a + n + 2);
            if (i + j) % 2 == 0 {
                m.triangles.extend([[a, b, d], [a, d, c]]);
            } else {
                m.triangles.extend([[a, b, c], [b, d, c]]);
            }
        }
    }
    m
}

#[test]
fn a_mesh_tiling_the_screen_covers_every_pixel_exactly_once() {
    let mut rng = Rng(5);
    for (w, h, n) in [(320, 240, 17), (257, 131, 40), (64, 64, 3)] {
        let mesh = screen_grid(n, 0.8, &mut rng);
        let mut r = Rasterizer::new(w, h, Channels { ids: true, gbuffer: false });
        r.begin_frame(Mat4::IDENTITY, Mat4::IDENTITY);
        r.draw(&mesh, &Mat4::IDENTITY, None, 1, 0, false);
        let f = r.frame();
        let s = r.stats();
        assert_eq!(s.fragments, (w * h) as u64, "{w}x{h}: samples covered twice or missed");
        assert!(f.ids.iter().all(|&i| i == 1), "{w}x{h}: a hole");
    }
}

#[test]
fn samples_on_an_edge_belong_to_the_triangle_whose_top_or_left_edge_it_is() {
    // Two triangles splitting the square of pixel centres (4.5, 4.5)–(12.5, 12.5) along
    // its anti-diagonal, each edge through pixel centres: the upper-left one keeps its
    // left and top edges and gives up the diagonal, which is the lower-right one's left
    // edge; that one gives up its right and bottom edges.
    let (w, h) = (32u32, 16u32);
    let ndc = |x: f32, y: f32, dx: f32| Vec3::new(2.0 * (x + dx) / w as f32 - 1.0, 1.0 - 2.0 * y / h as f32, 0.5);
    let upper_left = |dx| [ndc(4.5, 4.5, dx), ndc(4.5, 12.5, dx), ndc(12.5, 4.5, dx)];
    let lower_right = |dx| [ndc(12.5, 4.5, dx), ndc(4.5, 12.5, dx), ndc(12.5, 12.5, dx)];
    let owner = |k: u32, m: u32| {
        let k = k % 16;
        if (4..12).contains(&k) && (4..12).contains(&m) {
            Some(if k + m < 16 { 1 } else { 2 })
        } else {
            None
        }
    };
    // One draw of four triangles (set up four at a time) and four draws of one.
    let tris = [upper_left(0.0), lower_right(0.0), upper_left(16.0), lower_right(16.0)];
    let mut one = Mesh::default();
    for t in &tris {
        let b = one.positions.len() as u32;
        one.positions.extend(t);
        one.triangles.push([b, b + 1, b + 2]);
    }
    for batched in [true, false] {
        let mut r = Rasterizer::new(w, h, Channels { ids: true, gbuffer: false });
        r.begin_frame(Mat4::IDENTITY, Mat4::IDENTITY);
        if batched {
            // One object: only the squares' outer edges tell.
            r.draw(&one, &Mat4::IDENTITY, None, 1, 0, false);
        } else {
            for (i, t) in tris.iter().enumerate() {
                let mesh = Mesh { positions: t.to_vec(), triangles: vec![[0, 1, 2]] };
                r.draw(&mesh, &Mat4::IDENTITY, None, 1 + i as u32 % 2, 0, false);
            }
        }
        let f = r.frame();
        for m in 0..h {
            for k in 0..w {
                let got = f.ids[(m * w + k) as usize];
                let want = owner(k, m).map_or(NO_OBJECT, |o| if batched { 1 } else { o });
                assert_eq!(got, want, "pixel ({k}, {m}), batched {batched}");
            }
        }
        assert_eq!(r.stats().fragments, 2 * 64, "batched {batched}: each sample once");
    }
}

/// A closed box made of `n`×`n` quads per face, wound outward.
fn subdivided_box(lo: Vec3, hi: Vec3, n: u32) -> Mesh {
    let mut m = Mesh::default();
    let faces = [
        (0usize, 1usize, 2usize, false),
        (0, 1, 2, true),
        (1, 2, 0, false),
        (1, 2, 0, true),
        (2, 0, 1, false),
        (2, 0, 1, true),
    ];
    for (u, v, w, high) in faces {
        let base = m.positions.len() as u32;
        for j in 0..=n {
            for i in 0..=n {
                let mut p = Vec3::ZERO;
                p[u] = lo[u] + (hi[u] - lo[u]) * i as f32 / n as f32;
                p[v] = lo[v] + (hi[v] - lo[v]) * j as f32 / n as f32;
                p[w] = if high { hi[w] } else { lo[w] };
                m.positions.push(p);
            }
        }
        for j in 0..n {
            for i in 0..n {
                let a = base + j * (n + 1) + i;
                let (b, c, d) = (a + 1, a + n + 1, a + n + 2);
                if high {
                    m.triangles.extend([[a, b, d], [a, d, c]]);
                } else {
                    m.triangles.extend([[a, d, b], [a, c, d]]);
                }
            }
        }
    }
    m
}

#[test]
fn camera_inside_a_closed_box_sees_no_background() {
    let mesh = subdivided_box(Vec3::splat(-3.0), Vec3::splat(3.0), 7);
    for (k, dir) in [Vec3::NEG_Z, Vec3::new(1.0, 0.3, -0.2), Vec3::new(-0.4, -0.9, 0.1)].into_iter().enumerate() {
        let cam = Camera::look_at(Vec3::new(0.3, -0.2, 0.1), Vec3::new(0.3, -0.2, 0.1) + dir, 1.2, 0.05, 50.0);
        let mut r = Rasterizer::new(200, 150, Channels { ids: true, gbuffer: false });
        r.begin_frame(cam.view(), cam.projection(200.0 / 150.0));
        r.draw(&mesh, &Mat4::IDENTITY, None, 3, 0, false);
        let f = r.frame();
        assert!(f.ids.iter().all(|&i| i == 3), "view {k}: background visible through a closed mesh");
        assert!(f.depth.iter().all(|d| d.is_finite() && (0.0..=1.0).contains(d)), "view {k}");
    }
}

#[test]
fn back_face_culling_keeps_front_faces_of_outward_meshes() {
    let mesh = subdivided_box(Vec3::new(-1.0, -1.0, -6.0), Vec3::new(1.0, 1.0, -4.0), 2);
    let cam = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, 1.0, 0.1, 100.0);
    let mut drawn = [0u64; 2];
    for (k, cull) in [false, true].into_iter().enumerate() {
        let mut r = Rasterizer::new(128, 128, Channels::default());
        r.begin_frame(cam.view(), cam.projection(1.0));
        r.draw(&mesh, &Mat4::IDENTITY, None, 0, 0, cull);
        let f = r.frame();
        drawn[k] = f.depth.iter().filter(|&&d| d < 1.0).count() as u64;
    }
    assert!(drawn[0] > 1000);
    assert_eq!(drawn[0], drawn[1], "culling removed visible front faces");
}

#[test]
fn depth_matches_the_analytic_plane() {
    let cam = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, 1.0, 0.5, 200.0);
    let (w, h) = (320u32, 240u32);
    let proj = cam.projection(w as f32 / h as f32);
    // A tilted plane through (0, 0, -10) with normal n.
    let n = Vec3::new(0.3, 0.2, 1.0).normalize();
    let p0 = Vec3::new(0.0, 0.0, -10.0);
    let t1 = n.cross(Vec3::Y).normalize();
    let t2 = n.cross(t1);
    let quad = Mesh {
        positions: vec![
            p0 - 30.0 * t1 - 30.0 * t2,
            p0 + 30.0 * t1 - 30.0 * t2,
            p0 + 30.0 * t1 + 30.0 * t2,
            p0 - 30.0 * t1 + 30.0 * t2,
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    };
    let mut r = Rasterizer::new(w, h, Channels { ids: false, gbuffer: true });
    r.begin_frame(cam.view(), proj);
    r.draw(&quad, &Mat4::IDENTITY, None, 0, 0, false);
    let f = r.frame();
    let inv = proj.inverse();
    let mut checked = 0;
    for py in (3..h).step_by(17) {
        for px in (5..w).step_by(23) {
            let ndc =
                Vec3::new((px as f32 + 0.5) / w as f32 * 2.0 - 1.0, 1.0 - (py as f32 + 0.5) / h as f32 * 2.0, 0.0);
            let far = inv * Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
            let dir = (far.truncate() / far.w).normalize();
            let t = n.dot(p0) / n.dot(dir);
            let hit = dir * t;
            let clip = proj * hit.extend(1.0);
            let expect = clip.z / clip.w;
            let got = f.depth[(py * w + px) as usize];
            assert!(((got - expect) / expect).abs() < 1e-6, "pixel {px},{py}: {got} vs {expect}");
            let linear = f.linear_depth[(py * w + px) as usize];
            assert!(((linear + hit.z) / hit.z).abs() < 1e-5, "linear depth {linear} vs {}", -hit.z);
            checked += 1;
        }
    }
    assert!(checked > 100);
}

#[test]
fn a_triangle_crossing_the_near_plane_inside_the_frustum_is_cut_there() {
    // One corner lies between the eye and the near plane (0.1), inside the frustum's
    // sides: only the near plane sends the triangle to the clipper.
    let cam = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, std::f32::consts::FRAC_PI_2, 0.1, 100.0);
    let mesh = Mesh {
        positions: vec![Vec3::new(0.0, 0.0, -0.05), Vec3::new(-0.5, -0.3, -1.0), Vec3::new(0.5, -0.3, -1.0)],
        triangles: vec![[0, 1, 2]],
    };
    let mut r = Rasterizer::new(100, 100, Channels::default());
    r.begin_frame(cam.view(), cam.projection(1.0));
    r.draw(&mesh, &Mat4::IDENTITY, None, 0, 0, false);
    let f = r.frame();
    let at = |x: f32, y: f32| f.depth[((0.5 - 0.5 * y) * 100.0) as usize * 100 + ((0.5 + 0.5 * x) * 100.0) as usize];
    // The sides reach z = −0.1 at 0.05/0.95 of their length, at y = −0.3·(0.05/0.95):
    // NDC y = −0.158. Above that the triangle is nearer than the near plane.
    assert_eq!(at(0.0, -0.1), 1.0, "the part nearer than the near plane is cut");
    assert!(at(0.0, -0.25) < 1.0, "the rest is drawn");
}

#[test]
fn a_query_box_crossing_the_near_plane_is_clipped_there() {
    // The eye looks down the box's axis: of its faces only the front one faces it, and
    // that face is nearer than the near plane (0.1), so clipped away it leaves nothing.
    let cam = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, std::f32::consts::FRAC_PI_2, 0.1, 100.0);
    let mut r = Rasterizer::new(100, 100, Channels::default());
    r.begin_frame(cam.view(), cam.projection(1.0));
    let wall = Mesh {
        positions: vec![Vec3::new(-5.0, -5.0, -1.0), Vec3::new(5.0, -5.0, -1.0), Vec3::new(0.0, 5.0, -1.0)],
        triangles: vec![[0, 1, 2]],
    };
    r.draw(&wall, &Mat4::IDENTITY, None, 0, 0, false);
    let crossing = r.query(&[Aabb::new(Vec3::new(-0.02, -0.02, -0.5), Vec3::new(0.02, 0.02, -0.05))], QueryMode::Count);
    let beyond = r.query(&[Aabb::new(Vec3::new(-0.02, -0.02, -0.6), Vec3::new(0.02, 0.02, -0.15))], QueryMode::Count);
    assert_eq!(r.result(crossing), 0, "the front face lies before the near plane");
    assert!(r.result(beyond) > 0, "moved past the near plane, its front face is seen");
}

#[test]
fn the_rectangle_test_rejects_a_box_just_behind_a_wall_and_leaves_a_box_the_clipper_cuts_to_the_tiles() {
    // Behind the wall by 2 mm at 5 m: a gap in depth (about 8·10⁻⁶) below the bound for
    // the thinnest face setup could draw over a box of this size, so the rectangle test
    // rejects it only with the thinnest face it has. Rejected there it counts one
    // rejection; set up and binned, one in each of the four tiles it touches.
    let cam = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, 1.0, 0.1, 100.0);
    let wall = Mesh {
        positions: vec![Vec3::new(-50.0, -50.0, -5.0), Vec3::new(50.0, -50.0, -5.0), Vec3::new(0.0, 50.0, -5.0)],
        triangles: vec![[0, 1, 2]],
    };
    let rejects = |b: Aabb| {
        let mut r = Rasterizer::new(320, 240, Channels::default());
        r.begin_frame(cam.view(), cam.projection(320.0 / 240.0));
        r.draw(&wall, &Mat4::IDENTITY, None, 0, 0, false);
        let before = r.stats().hiz_rejects;
        let q = r.query(&[b], QueryMode::Count);
        assert_eq!(r.result(q), 0, "{b:?} is hidden");
        r.stats().hiz_rejects - before
    };
    assert_eq!(rejects(Aabb::new(Vec3::new(-1.0, -1.0, -6.0), Vec3::new(1.0, 1.0, -5.002))), 1);
    // Reaching beyond the far plane (100), its faces would be clipped: the tiles decide.
    assert_eq!(rejects(Aabb::new(Vec3::new(-1.0, -1.0, -200.0), Vec3::new(1.0, 1.0, -5.002))), 4);
}

#[test]
fn degenerate_huge_behind_and_nan_triangles_do_not_break_anything() {
    let cam = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, 1.0, 0.1, 100.0);
    let mut mesh = Mesh::default();
    let mut add = |p: [Vec3; 3]| {
        let b = mesh.positions.len() as u32;
        mesh.positions.extend(p);
        mesh.triangles.push([b, b + 1, b + 2]);
    };
    add([Vec3::new(0.0, 0.0, -5.0); 3]);
    add([Vec3::new(-1.0, 0.0, -5.0), Vec3::new(1.0, 0.0, -5.0), Vec3::new(3.0, 0.0, -5.0)]);
    add([Vec3::new(-1.0, 0.0, -5.0), Vec3::new(1.0, 1e-6, -5.0), Vec3::new(3.0, 0.0, -5.0)]);
    add([Vec3::new(-1e30, -1e30, -5.0), Vec3::new(1e30, -1e30, -5.0), Vec3::new(0.0, 1e30, -5.0)]);
    add([Vec3::new(-1e6, -1e6, -50.0), Vec3::new(1e6, -1e6, -50.0), Vec3::new(0.0, 1e6, -50.0)]);
    add([Vec3::new(0.0, 0.0, 5.0), Vec3::new(1.0, 0.0, 5.0), Vec3::new(0.0, 1.0, 5.0)]);
    add([Vec3::new(-1.0, -1.0, 3.0), Vec3::new(1.0, -1.0, -3.0), Vec3::new(0.0, 1.0, -3.0)]);
    add([Vec3::new(f32::NAN, 0.0, -5.0), Vec3::new(1.0, 0.0, -5.0), Vec3::new(0.0, 1.0, -5.0)]);
    add([Vec3::new(f32::INFINITY, 0.0, -5.0), Vec3::new(1.0, 0.0, -5.0), Vec3::new(0.0, 1.0, -5.0)]);
    mesh.triangles.push([0, 1, 999]);
    let mut r = Rasterizer::new(160, 120, Channels { ids: true, gbuffer: true });
    r.begin_frame(cam.view(), cam.projection(160.0 / 120.0));
    r.draw(&mesh, &Mat4::IDENTITY, None, 0, 0, false);
    let f = r.frame();
    let s = r.stats();
    assert_eq!(s.nan_triangles, 3, "NaN, infinite and out-of-range triangles are skipped and counted");
    assert!(f.depth.iter().all(|d| d.is_finite() && (0.0..=1.0).contains(d)));
    assert!(f.linear_depth.iter().all(|d| !d.is_nan()));
    assert!(f.depth.iter().any(|&d| d < 1.0), "the huge triangles should cover the screen");
}

/// The reference: every triangle of the stream set up like the rasterizer does, then
/// every pixel of the screen tested one by one, in stream order.
struct Reference {
    w: u32,
    h: u32,
    depth: Vec<f32>,
    vp: Mat4,
}

impl Reference {
    fn each_sample(&self, v: [Vec4; 3], cull: bool, mut f: impl FnMut(usize, f32)) {
        let mut poly = vec![];
        let tri = v.map(|pos| ClipVertex { pos, attr: [0.0; 3] });
        clip_triangle(tri, guard(self.w, self.h), &mut poly);
        for k in 1..poly.len().saturating_sub(1) {
            let Ok(t) = setup([&poly[0], &poly[k], &poly[k + 1]], self.w, self.h, cull) else {
                continue;
            };
            for py in 0..self.h as i32 {
                for px in 0..self.w as i32 {
                    if t.edges.iter().all(|e| e.at(px, py) >= 0) {
                        f((py as u32 * self.w + px as u32) as usize, t.z.at(px, py) as f32);
                    }
                }
            }
        }
    }
    fn draw(&mut self, v: [Vec3; 3]) {
        let clip = v.map(|p| self.vp * p.extend(1.0));
        let mut depth = std::mem::take(&mut self.depth);
        self.each_sample(clip, false, |i, z| {
            if z < depth[i] {
                depth[i] = z;
            }
        });
        self.depth = depth;
    }
    fn query(&self, boxes: &[Aabb]) -> u64 {
        const QUADS: [[usize; 4]; 6] =
            [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]];
        let mut n = 0;
        for b in boxes {
            let c = b.corners().map(|p| self.vp * p.extend(1.0));
            for q in QUADS {
                for t in [[c[q[0]], c[q[1]], c[q[2]]], [c[q[0]], c[q[2]], c[q[3]]]] {
                    self.each_sample(t, true, |i, z| n += (z < self.depth[i]) as u64);
                }
            }
        }
        n
    }
}

/// A random stream of draws and queries on `threads` threads with block kernels `k`: the
/// queries' counts, the reference's, and the final depth (checked against the reference).
fn random_stream(seed: u64, threads: usize, k: Kernels) -> (Vec<u64>, Vec<u64>, Vec<f32>) {
    let (w, h) = (150u32, 110u32);
    let cam = Camera::look_at(Vec3::new(0.0, 2.0, 8.0), Vec3::ZERO, 1.1, 0.3, 60.0);
    let vp = cam.view_projection(w as f32 / h as f32);
    let mut rng = Rng(seed);
    let mut reference = Reference { w, h, depth: vec![1.0; (w * h) as usize], vp };
    let mut r = Rasterizer::new(w, h, Channels::default());
    r.set_block_kernels(k);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let (mut got, mut expect) = (vec![], vec![]);
    pool.install(|| {
        r.begin_frame(cam.view(), cam.projection(w as f32 / h as f32));
        let mut pending = vec![];
        for step in 0..160 {
            let p = |rng: &mut Rng| Vec3::new(rng.f() * 12.0 - 6.0, rng.f() * 8.0 - 3.0, rng.f() * 14.0 - 10.0);
            if rng.f() < 0.7 {
                let a = p(&mut rng);
                // Large triangles take the spans, small ones the block kernels.
                let size = if rng.f() < 0.5 { 1.2 } else { 0.1 };
                let tri = [a, a + (p(&mut rng) - a) * size, a + (p(&mut rng) - a) * size];
                let mesh = Mesh { positions: tri.to_vec(), triangles: vec![[0, 1, 2]] };
                r.draw(&mesh, &Mat4::IDENTITY, None, step, 0, false);
                reference.draw(tri);
            } else {
                let boxes: Vec<Aabb> = (0..1 + (rng.f() * 3.0) as usize)
                    .map(|_| {
                        let c = p(&mut rng) - Vec3::new(0.0, 0.0, 4.0 * rng.f());
                        let e = Vec3::new(rng.f(), rng.f(), rng.f()) * 0.8 + 0.05;
                        Aabb::new(c - e, c + e)
                    })
                    .collect();
                pending.push(r.query(&boxes, QueryMode::Count));
                expect.push(reference.query(&boxes));
                // Sometimes ask at once (forces a flush mid-stream), sometimes later.
                if rng.f() < 0.3 {
                    got.extend(pending.drain(..).map(|q| r.result(q)));
                }
            }
        }
        got.extend(pending.drain(..).map(|q| r.result(q)));
    });
    let f = r.frame();
    assert_eq!(f.depth, reference.depth, "final depth differs from the reference");
    (got, expect, f.depth)
}

#[test]
fn query_counts_equal_the_simple_reference_on_random_streams() {
    let mut all = vec![];
    for seed in 1..=6 {
        // Every set of block kernels this CPU runs gives the reference's counts and depth
        // (the reference's own counts are the same for every set).
        for k in Kernels::available() {
            let (got, expect, _) = random_stream(seed, 2, k);
            assert_eq!(got, expect, "seed {seed}, {k:?}");
            if k == Kernels::detect() {
                all.extend(expect);
            }
        }
    }
    let hidden = all.iter().filter(|&&n| n == 0).count();
    assert!(hidden > 5 && hidden + 5 < all.len(), "streams do not exercise both outcomes: {hidden} of {}", all.len());
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    for seed in [11, 12] {
        assert_eq!(random_stream(seed, 1, Kernels::detect()), random_stream(seed, 2, Kernels::detect()));
    }
}

#[test]
fn any_mode_agrees_with_count_mode() {
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 1.0, 0.1, 50.0);
    let wall = Mesh {
        positions: vec![
            Vec3::new(-4.0, -4.0, 0.0),
            Vec3::new(4.0, -4.0, 0.0),
            Vec3::new(4.0, 4.0, 0.0),
            Vec3::new(-4.0, 4.0, 0.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    };
    let mut r = Rasterizer::new(128, 128, Channels::default());
    r.begin_frame(cam.view(), cam.projection(1.0));
    r.draw(&wall, &Mat4::IDENTITY, None, 0, 0, false);
    let hidden = Aabb::new(Vec3::new(-1.0, -1.0, -3.0), Vec3::new(1.0, 1.0, -1.0));
    let visible = Aabb::new(Vec3::new(-1.0, -1.0, 0.5), Vec3::new(1.0, 1.0, 1.5));
    let q = [
        r.query(&[hidden], QueryMode::Count),
        r.query(&[hidden], QueryMode::Any),
        r.query(&[visible], QueryMode::Count),
        r.query(&[visible], QueryMode::Any),
        r.query(&[hidden, visible], QueryMode::Count),
    ];
    let res: Vec<u64> = q.iter().map(|&q| r.result(q)).collect();
    assert_eq!(res[0], 0);
    assert_eq!(res[1], 0);
    assert!(res[2] > 100);
    assert_eq!(res[3], 1);
    assert_eq!(res[4], res[2], "a multi-query counts its boxes together");
    assert!(r.stats().hiz_rejects > 0, "the hidden box should be rejected by hierarchical z");
}

/// A frame that draws only in some tiles reads as cleared everywhere else, and a query in
/// a tile the new frame has not drawn in counts against the clear depth, not against the
/// frame before (the tiles clear their buffers lazily).
#[test]
fn a_new_frame_keeps_nothing_of_the_one_before() {
    let mut rng = Rng(9);
    let (w, h) = (320, 240);
    let mut r = Rasterizer::new(w, h, Channels { ids: true, gbuffer: false });
    r.begin_frame(Mat4::IDENTITY, Mat4::IDENTITY);
    r.draw(&screen_grid(8, 0.5, &mut rng), &Mat4::IDENTITY, None, 1, 0, false);
    assert!(r.frame().ids.iter().all(|&i| i == 1));
    let corner = Mesh {
        positions: vec![Vec3::new(-1.0, -1.0, 0.5), Vec3::new(-0.9, -1.0, 0.5), Vec3::new(-1.0, -0.9, 0.5)],
        triangles: vec![[0, 1, 2]],
    };
    let far_side = Aabb::new(Vec3::new(0.2, 0.2, 0.9), Vec3::new(0.8, 0.8, 0.95));
    for _ in 0..2 {
        r.begin_frame(Mat4::IDENTITY, Mat4::IDENTITY);
        r.draw(&corner, &Mat4::IDENTITY, None, 2, 0, false);
        let q = r.query(&[far_side], QueryMode::Count);
        let n = r.query_counts(q);
        assert!(n.covered > 1000);
        assert_eq!(n.passed, n.covered, "the box is in front of the clear depth only");
        let f = r.frame();
        let drawn = r.stats().written;
        assert!(drawn > 0);
        assert_eq!(f.ids.iter().filter(|&&i| i == 2).count() as u64, drawn);
        assert!(f.ids.iter().all(|&i| i == 2 || i == NO_OBJECT), "ids of the frame before");
        let cleared = f.depth.iter().filter(|&&z| z == CLEAR_DEPTH).count() as u64;
        assert_eq!(cleared + drawn, (w * h) as u64, "depths of the frame before");
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 24, ..Default::default() })]

    /// Property: on any random stream of draws and queries, every query count and the
    /// final depth equal the per-pixel reference's.
    #[test]
    fn query_counts_match_the_reference_on_any_stream(seed in 1000u64..u64::MAX) {
        let (got, expect, _) = random_stream(seed, 2, Kernels::detect());
        proptest::prop_assert_eq!(got, expect);
    }
}

/// What a frame of `meshes` (each drawn as its own call, with queries between parts of
/// the stream) gave: depth, ids, query results, each call's counts and the statistics;
/// with `many`, the calls are recorded through `draw_many`.
fn draw_calls_frame(
    meshes: &[Mesh],
    many: bool,
    threads: usize,
) -> (Vec<f32>, Vec<u32>, Vec<u64>, Vec<Counts>, RasterStats) {
    let (w, h) = (300u32, 200u32);
    let cam = Camera::look_at(Vec3::new(0.0, 2.0, 8.0), Vec3::ZERO, 1.1, 0.3, 60.0);
    let mut r = Rasterizer::new(w, h, Channels { ids: true, gbuffer: false });
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        r.begin_frame(cam.view(), cam.projection(w as f32 / h as f32));
        let boxes = [Aabb::new(Vec3::new(-2.0, -1.0, -3.0), Vec3::new(2.0, 1.5, -1.0))];
        let (mut draws, mut queries) = (vec![], vec![]);
        // Three parts, so `draw_many` runs more than once before a flush.
        for part in meshes.chunks(meshes.len().div_ceil(3)) {
            let first = draws.len() as u32;
            let calls: Vec<DrawCall> = part
                .iter()
                .enumerate()
                .map(|(i, m)| DrawCall {
                    mesh: m,
                    model: Mat4::IDENTITY,
                    previous: None,
                    object: first + i as u32,
                    material: 0,
                })
                .collect();
            if many {
                draws.extend(r.draw_many(&calls, true));
            } else {
                draws.extend(calls.iter().map(|c| r.draw(c.mesh, &c.model, None, c.object, 0, true)));
            }
            queries.push(r.query(&boxes, QueryMode::Count));
        }
        let results = queries.iter().map(|&q| r.result(q)).collect();
        let counts = draws.iter().map(|&d| r.draw_counts(d)).collect();
        let stats = r.stats();
        let f = r.frame();
        (f.depth, f.ids, results, counts, stats)
    })
}

#[test]
fn draw_many_gives_what_drawing_one_call_after_the_other_gives() {
    let mut rng = Rng(11);
    // More calls than one parallel chunk takes (32), of random triangles over several
    // tiles, some crossing the near plane.
    let meshes: Vec<Mesh> = (0..150)
        .map(|_| {
            // Up to z = 10, beyond the eye at z = 8.
            let p = |rng: &mut Rng| Vec3::new(rng.f() * 16.0 - 8.0, rng.f() * 10.0 - 4.0, rng.f() * 22.0 - 12.0);
            let d = |rng: &mut Rng| Vec3::new(rng.f(), rng.f(), rng.f()) * 3.0 - 1.5;
            let positions: Vec<Vec3> = (0..10)
                .flat_map(|_| {
                    let a = p(&mut rng);
                    [a, a + d(&mut rng), a + d(&mut rng)]
                })
                .collect();
            Mesh { positions, triangles: (0..10).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect() }
        })
        .collect();
    let view = Camera::look_at(Vec3::new(0.0, 2.0, 8.0), Vec3::ZERO, 1.1, 0.3, 60.0).view();
    let crosses_near = |m: &Mesh| {
        m.triangles.iter().any(|t| {
            let d = t.map(|i| -view.transform_point3(m.positions[i as usize]).z);
            d.iter().any(|&d| d < 0.3) && d.iter().any(|&d| d > 0.3)
        })
    };
    assert!(meshes.iter().filter(|m| crosses_near(m)).count() >= 10, "some triangles cross the near plane");
    let one_by_one = draw_calls_frame(&meshes, false, 1);
    assert!(one_by_one.4.written > 0 && one_by_one.2.iter().any(|&n| n > 0), "the scene draws and a query sees");
    for threads in [1, 2] {
        assert!(draw_calls_frame(&meshes, true, threads) == one_by_one, "draw_many on {threads} threads");
    }
}

#[test]
fn more_draw_calls_between_flushes_than_the_arena_has_slabs_give_what_drawing_one_by_one_gives() {
    // Each `draw_many` hands every chunk of its calls to a slab of the arena, and single
    // draws fill a slab of their own: past 2^11 slabs without a flush, both must copy into
    // slabs with room. Three times that many one-triangle calls, then a large draw (on one
    // thread, where `draw` does not go through `draw_many`).
    let mut rng = Rng(5);
    let tri = |rng: &mut Rng| {
        let a = Vec3::new(rng.f() * 8.0 - 4.0, rng.f() * 6.0 - 3.0, rng.f() * 6.0 - 4.0);
        let d = |rng: &mut Rng| Vec3::new(rng.f(), rng.f(), rng.f()) * 0.6 - 0.3;
        [a, a + d(rng), a + d(rng)]
    };
    let meshes: Vec<Mesh> =
        (0..3 << 11).map(|_| Mesh { positions: tri(&mut rng).to_vec(), triangles: vec![[0, 1, 2]] }).collect();
    let large = Mesh {
        positions: (0..20_000).flat_map(|_| tri(&mut rng)).collect(),
        triangles: (0..20_000).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect(),
    };
    let (w, h) = (160u32, 120u32);
    let cam = Camera::look_at(Vec3::new(0.0, 2.0, 8.0), Vec3::ZERO, 1.1, 0.3, 60.0);
    let frame = |many: bool| {
        let mut r = Rasterizer::new(w, h, Channels { ids: true, gbuffer: false });
        rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| {
            r.begin_frame(cam.view(), cam.projection(w as f32 / h as f32));
            let mut draws: Vec<_> = meshes
                .iter()
                .enumerate()
                .map(|(i, m)| {
                    let call =
                        DrawCall { mesh: m, model: Mat4::IDENTITY, previous: None, object: i as u32, material: 0 };
                    if many {
                        r.draw_many(&[call], false)[0]
                    } else {
                        r.draw(m, &Mat4::IDENTITY, None, i as u32, 0, false)
                    }
                })
                .collect();
            draws.push(r.draw(&large, &Mat4::IDENTITY, None, 3 << 11, 0, false));
            let counts: Vec<Counts> = draws.iter().map(|&d| r.draw_counts(d)).collect();
            let f = r.frame();
            (f.depth, f.ids, counts)
        })
    };
    let one_by_one = frame(false);
    assert!(one_by_one.2.iter().filter(|c| c.passed > 0).count() > 1000, "many calls write");
    assert!(one_by_one.2.last().unwrap().passed > 0, "the large draw writes");
    assert!(frame(true) == one_by_one);
}

#[test]
fn a_large_draw_set_up_in_parts_on_two_threads_gives_what_one_thread_gives() {
    let mut rng = Rng(23);
    // Meshes of many parts (the rasterizer cuts at 4,096 triangles) whose triangles share
    // vertices out of order, so a part's least vertex is not where it starts; a few
    // indices are out of range and a few vertices NaN.
    let meshes: Vec<Mesh> = (0..3)
        .map(|_| {
            let n = 9_000usize;
            let centre = |rng: &mut Rng| Vec3::new(rng.f() * 16.0 - 8.0, rng.f() * 10.0 - 4.0, rng.f() * 22.0 - 12.0);
            let mut positions: Vec<Vec3> = Vec::with_capacity(3 * n);
            for k in 0..n {
                let c = if k % 4 == 0 { centre(&mut rng) } else { *positions.last().unwrap() };
                positions.push(c + Vec3::new(rng.f(), rng.f(), rng.f()) * 0.8);
            }
            for _ in 0..5 {
                let i = (rng.f() * n as f32) as usize;
                positions[i] = Vec3::NAN;
            }
            let triangles = (0..2 * n)
                .map(|t| {
                    let near =
                        |rng: &mut Rng| ((t / 2) as f32 + rng.f() * 60.0 - 30.0).clamp(0.0, n as f32 - 1.0) as u32;
                    let out = if rng.f() < 0.001 { n as u32 + 7 } else { near(&mut rng) };
                    [near(&mut rng), out, near(&mut rng)]
                })
                .collect();
            Mesh { positions, triangles }
        })
        .collect();
    let one = draw_calls_frame(&meshes, false, 1);
    assert!(one.4.nan_triangles > 0 && one.4.written > 0, "the meshes draw, and some triangles are skipped");
    assert!(draw_calls_frame(&meshes, false, 2) == one, "draw on 2 threads");
    assert!(draw_calls_frame(&meshes, true, 2) == one, "draw_many on 2 threads");
    // The G-buffer's normals and motion read the parts' vertices too.
    let gbuffer = |threads: usize| {
        let (w, h) = (300u32, 200u32);
        let cam = Camera::look_at(Vec3::new(0.0, 2.0, 8.0), Vec3::ZERO, 1.1, 0.3, 60.0);
        let mut r = Rasterizer::new(w, h, Channels { ids: true, gbuffer: true });
        let previous = Mat4::from_translation(Vec3::new(0.1, 0.0, 0.0));
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            r.begin_frame(cam.view(), cam.projection(w as f32 / h as f32));
            for (i, m) in meshes.iter().enumerate() {
                r.draw(m, &Mat4::IDENTITY, Some(&previous), i as u32, 0, true);
            }
            r.frame()
        })
    };
    let g = gbuffer(1);
    assert!(g.normal.iter().any(|n| *n != Vec3::ZERO) && g.motion.iter().any(|m| *m != Vec3::ZERO));
    assert!(gbuffer(2) == g, "G-buffer on 2 threads");
}

#[test]
fn a_box_face_rounding_below_its_corners_is_counted_though_the_tiles_are_nearer_than_they_are() {
    // A box face seen edge on, one fixed-point unit wide, its near edge on the column of
    // pixel centres next to the screen's centre and just beyond the near plane (depth
    // 1.5·10⁻⁷): its plane rises about 2 a pixel, so at x ≈ 960 its terms are near 1919
    // and the samples on that edge round to a grid of 2.3·10⁻¹³, 16 f32 steps there,
    // some below the corners' depth. Around them a wall, nearer, and in a slot along
    // the column a triangle a few f32 steps below the corners: every depth in the tile
    // is nearer than every corner, and a rectangle test trusting the corners would take
    // the box as hidden (the last stop's did: it fails this test).
    let (w, h) = (1920u32, 1080u32);
    let cam = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, 1.0, 0.1, 100.0);
    let (view, proj) = (cam.view(), cam.projection(w as f32 / h as f32));
    let vp = proj * view;
    // The point at pixel position (x, y) and distance d in front of the eye.
    let at = |x: f32, y: f32, d: f32| {
        Vec3::new((2.0 * x / w as f32 - 1.0) * d / proj.x_axis.x, (1.0 - 2.0 * y / h as f32) * d / proj.y_axis.y, -d)
    };
    let (wall_d, near) = (0.1f32.next_up(), 0.1f32.next_up().next_up());
    let quad = |m: &mut Mesh, [x0, y0, x1, y1]: [f32; 4]| {
        let b = m.positions.len() as u32;
        m.positions.extend([at(x0, y0, wall_d), at(x1, y0, wall_d), at(x1, y1, wall_d), at(x0, y1, wall_d)]);
        m.triangles.extend([[b, b + 1, b + 2], [b, b + 2, b + 3]]);
    };
    let (column, rows) = (959, 140..241);
    let (x, y0, y1) = (column as f32, rows.start as f32, rows.end as f32);
    let mut wall = Mesh::default();
    for r in [
        [-100.0, -100.0, x, 1200.0],
        [x + 1.0, -100.0, 2100.0, 1200.0],
        [x, -100.0, x + 1.0, y0],
        [x, y1, x + 1.0, 1200.0],
    ] {
        quad(&mut wall, r);
    }
    // From the corners' depth one fixed-point unit left of the slot's samples down to the
    // wall's 4000 pixels to the right.
    let slot = Mesh {
        positions: vec![
            at(x + 0.5 - 1.0 / 256.0, -100.0, near),
            at(x + 0.5 - 1.0 / 256.0, 1200.0, near),
            at(x + 4000.5, 240.0, wall_d),
        ],
        triangles: vec![[0, 1, 2]],
    };
    let (tx, ty) = (column / TILE as usize, rows.start / TILE as usize);
    let tile = |x: usize, y: usize| x / TILE as usize == tx && y / TILE as usize == ty;
    let mut fooled = 0;
    for k in 0..8 {
        // The far edge one fixed-point unit to the right of the near one, and beyond.
        let far = near / (1.0 - 1.0 / 128.0) * (1.0 + k as f32 * 1e-3);
        let (top, bottom) = (at(x + 0.5, y0, near), at(x + 0.5, y1, near));
        let b = Aabb::new(Vec3::new(top.x - 1e-6, bottom.y, -far), Vec3::new(top.x, top.y, -near));
        let mut r = Rasterizer::new(w, h, Channels::default());
        r.begin_frame(view, proj);
        r.draw(&wall, &Mat4::IDENTITY, None, 0, 0, false);
        r.draw(&slot, &Mat4::IDENTITY, None, 0, 0, false);
        let depth = r.frame().depth;
        let q = r.query(&[b], QueryMode::Count);
        let expect = Reference { w, h, depth: depth.clone(), vp }.query(&[b]);
        assert_eq!(r.result(q), expect, "far {far}");
        let corners = b.clip_corners(&vp).iter().map(|p| p.z / p.w).fold(f32::INFINITY, f32::min);
        let farthest = (0..(w * h) as usize)
            .filter(|i| tile(i % w as usize, i / w as usize))
            .map(|i| depth[i])
            .fold(0.0, f32::max);
        fooled += (corners > farthest && expect > 0) as u32;
    }
    assert!(fooled > 0, "no box has samples in front of a tile its corners lie behind");
}
