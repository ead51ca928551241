//! The command line as a user meets it: exit codes, one-line errors, determinism.

mod common;

use common::TempDir;
use std::process::{Command, Output};

fn vislab(args: &[&str], threads: Option<&str>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_vislab"));
    c.args(args);
    if let Some(t) = threads {
        c.env("RAYON_NUM_THREADS", t);
    }
    c.output().expect("vislab runs")
}

/// The words of `line`, then `paths` (which may hold spaces).
fn words<'a>(line: &'a str, paths: &[&'a str]) -> Vec<&'a str> {
    line.split_whitespace().chain(paths.iter().copied()).collect()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn temp(name: &str) -> TempDir {
    TempDir::new(&format!("cli-{name}"))
}

#[test]
fn malformed_obj_files_give_one_line_errors_with_exit_code_2() {
    let dir = temp("obj");
    let cases: &[(&str, &[u8], &str)] = &[
        ("empty.obj", b"", "empty file"),
        ("comments.obj", b"# nothing here\nv 0 0 0\n", "no faces"),
        ("binary.obj", b"v 0 0 0\n\x00\x01\x02\xff", ":2: binary data"),
        ("latin1.obj", b"v 0 0 0\nv 1 0 0\n\xe9\n", ":3: binary data"),
        ("truncated.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2", ":4: face needs at least 3 vertices"),
        ("shortv.obj", b"v 0 0 0\nv 1 0\n", ":2: 'v' needs 3 coordinates"),
        ("word.obj", b"v 0 zero 0\n", ":1: 'v': 'zero' is not a number"),
        ("nan.obj", b"v 0 0 0\nv NaN 0 0\nv 0 1 0\nf 1 2 3\n", ":2: 'v': coordinate 'NaN' is NaN or infinite"),
        ("inf.obj", b"v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n", ":3: 'v': coordinate 'inf'"),
        ("huge.obj", b"v 0 0 0\nv 1e20 0 0\nv 0 1 0\nf 1 2 3\n", ":2: 'v': coordinate '1e20' is beyond ±1e15"),
        ("range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", ":4: face: vertex index 4 out of range"),
        ("zero.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", ":4: face: vertex index 0 out of range"),
        ("negative.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", ":4: face: vertex index -4 out of range"),
        (
            "normal.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//2\n",
            ":5: face: normal index 2 out of range",
        ),
    ];
    for (name, bytes, expect) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let out = vislab(&["scene-info", "--scene", path.to_str().unwrap()], None);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert_eq!(err.lines().count(), 1, "{name}: not one line: {err}");
        assert!(err.starts_with("vislab: error: "), "{name}: {err}");
        assert!(err.contains(name), "{name}: error does not name the file: {err}");
        assert!(err.contains(expect), "{name}: expected '{expect}' in: {err}");
    }
}

#[test]
fn a_valid_obj_loads_with_groups_as_objects() {
    let dir = temp("ok");
    let path = dir.join("two.obj");
    std::fs::write(&path, "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\no b\nf 2 4 3\nf -1 -2 -3\n").unwrap();
    let out = vislab(&["scene-info", "--scene", path.to_str().unwrap()], None);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["triangles"], 3);
    assert_eq!(v["objects"], 2);
}

/// At the coordinate bound the ray tracer's and the visibility sampler's BVHs still build
/// (at 1e20, refused above, the ray tracer's build panicked inside obvhs).
#[test]
fn an_obj_at_the_coordinate_bound_runs_the_ray_traced_and_sampled_experiments() {
    let dir = temp("bound");
    let path = dir.join("bound.obj");
    std::fs::write(&path, "v 0 0 0\nv 1e15 0 0\nv 0 1e15 0\nv 0 0 -1e15\nf 1 2 3\nf 1 3 4\nf 2 3 4\n").unwrap();
    let scene = path.to_str().unwrap();
    let ao = dir.join("ao");
    let ao_args = ["ao", "--scene", scene, "--path", "orbit", "--frames", "2", "--width", "32", "--height", "24"];
    let out = vislab(&[&ao_args[..], &["--out", ao.to_str().unwrap()]].concat(), None);
    assert!(out.status.success(), "ao: {}", stderr(&out));
    let cells = dir.join("cells");
    let vc = ["viewcells", "--scene", scene, "--samples", "500", "--eval-samples", "500", "--cells", "4"];
    let out = vislab(&[&vc[..], &["--elementary", "8", "--out", cells.to_str().unwrap()]].concat(), None);
    assert!(out.status.success(), "viewcells: {}", stderr(&out));
}

#[test]
fn negative_rotations_parse_as_numbers() {
    let out = vislab(&["scene-info", "--scene", "office", "--scale", "tiny", "--rotate", "-30"], None);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let unrotated = vislab(&["scene-info", "--scene", "office", "--scale", "tiny"], None);
    let u: serde_json::Value = serde_json::from_slice(&unrotated.stdout).unwrap();
    assert_ne!(v["hash"], u["hash"], "the rotation was applied");
}

#[test]
fn bad_arguments_exit_with_code_2() {
    for args in [
        &["scene-info", "--scene", "atlantis"][..],
        &["scene-info", "--scene", "city", "--scale", "huge"],
        &["scene-info", "--scene", "city", "--seed", "-3"],
        &["scene-info", "--scene", "/no/such/file.obj"],
        &["frobnicate"],
    ] {
        let out = vislab(args, None);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert_eq!(stderr(&out).lines().count(), 1, "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn a_missing_argument_is_named_in_the_one_line_error() {
    let out = vislab(&["render", "--scene", "city", "--out", "unused"], None);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("--path"), "the missing argument is not named: {err}");
}

#[test]
fn scene_info_is_deterministic_across_runs_and_thread_counts() {
    for scene in ["city", "powerplant", "office", "cathedral"] {
        let args = ["scene-info", "--scene", scene, "--scale", "tiny", "--seed", "7"];
        let runs: Vec<Output> = [None, None, Some("1"), Some("2")].iter().map(|t| vislab(&args, *t)).collect();
        assert!(runs[0].status.success());
        let v: serde_json::Value = serde_json::from_slice(&runs[0].stdout).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        assert_eq!(keys, ["scene", "scale", "seed", "triangles", "objects", "bvh_nodes", "bounds", "hash"]);
        for r in &runs[1..] {
            assert_eq!(r.stdout, runs[0].stdout, "{scene}: output differs between runs");
        }
    }
    // A different seed changes a seeded scene.
    let a = vislab(&["scene-info", "--scene", "city", "--scale", "tiny", "--seed", "1"], None);
    let b = vislab(&["scene-info", "--scene", "city", "--scale", "tiny", "--seed", "2"], None);
    assert_ne!(a.stdout, b.stdout);
}

#[test]
fn paths_round_trip_through_files() {
    let dir = temp("paths");
    let out = vislab(&["paths", "--scene", "city", "--scale", "tiny", "--out", dir.to_str().unwrap(), "--force"], None);
    assert!(out.status.success(), "{}", stderr(&out));
    let listing = String::from_utf8_lossy(&out.stdout);
    for name in ["city/street", "city/rooftop", "city/turns", "auto/orbit", "auto/fly"] {
        assert!(listing.contains(name), "{name} missing from {listing}");
    }
    let text = std::fs::read_to_string(dir.join("city_street.path")).unwrap();
    assert!(text.starts_with("# vislab camera path"));
}

#[test]
fn cull_summary_is_identical_across_thread_counts_and_has_the_documented_keys() {
    let mut outputs = vec![];
    for threads in ["1", "2"] {
        let dir = temp(&format!("cull{threads}"));
        let out = vislab(
            &words(
                "cull --scene cathedral --scale tiny --path orbit --frames 20 --width 160 --height 120 --out",
                &[dir.to_str().unwrap(), "--force"],
            ),
            Some(threads),
        );
        assert!(out.status.success(), "{}", stderr(&out));
        outputs.push(std::fs::read(dir.join("summary.json")).unwrap());
    }
    assert_eq!(outputs[0], outputs[1], "summary.json differs between 1 and 2 threads");
    let v: serde_json::Value = serde_json::from_slice(&outputs[0]).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(keys, ["scene", "path", "profile", "frames", "width", "height", "algorithms"]);
    let algos: Vec<&str> = v["algorithms"].as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(algos, ["vfc", "sw", "chc", "chcpp", "nohc", "opt"]);
    let fields: Vec<&str> = v["algorithms"]["chcpp"].as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(
        fields,
        [
            "mean_frame_ms",
            "p95_frame_ms",
            "max_frame_ms",
            "queries_per_frame",
            "wasted_queries_per_frame",
            "state_changes_per_frame",
            "triangles_per_frame",
            "stall_ms_per_frame",
            "gpu_idle_ms_per_frame",
            "false_negative_leaves",
            "wrong_pixels"
        ]
    );
}

#[test]
fn ao_summary_is_identical_across_thread_counts_and_has_the_documented_keys() {
    let mut outputs = vec![];
    for threads in ["1", "2"] {
        let dir = temp(&format!("ao{threads}"));
        let line = concat!(
            "ao --scene cathedral --scale tiny --path orbit --frames 9 --width 80 --height 60 ",
            "--reference-every 4 --raytrace-spp 32 --converged-samples 128 --timing modeled --out"
        );
        let out = vislab(&words(line, &[dir.to_str().unwrap(), "--force"]), Some(threads));
        assert!(out.status.success(), "{}", stderr(&out));
        for f in
            ["frames.csv", "sweep.csv", "side_by_side_0004.png", "tssao_age_0004.png", "speed_accuracy_raytraced.svg"]
        {
            assert!(dir.join(f).is_file(), "{f} missing");
        }
        outputs.push(std::fs::read(dir.join("summary.json")).unwrap());
    }
    assert_eq!(outputs[0], outputs[1], "summary.json differs between 1 and 2 threads");
    let v: serde_json::Value = serde_json::from_slice(&outputs[0]).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(keys, ["scene", "path", "width", "height", "frames", "methods"]);
    let methods: Vec<&str> = v["methods"].as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(methods, ["ssao-crytek", "ssao-fc", "ssao-ritschel", "hbao", "tssao"]);
    for m in &methods {
        let fields: Vec<&str> = v["methods"][m].as_object().unwrap().keys().map(|k| k.as_str()).collect();
        assert_eq!(
            fields,
            ["ms_per_frame", "rmse_vs_raytraced", "rmse_vs_converged", "ssim_vs_raytraced", "flicker", "ghost_frames"]
        );
        let rmse = v["methods"][m]["rmse_vs_raytraced"].as_f64().unwrap();
        assert!(rmse > 0.0 && rmse < 0.5, "{m}: {rmse}");
    }
}

/// Half-resolution TSSAO (thesis 5.3) at an odd size through a picture frame: its maps are
/// written at the displayed size (they were cropped at half size and panicked).
#[test]
fn half_resolution_tssao_writes_its_maps_at_the_displayed_size() {
    let dir = temp("ao-half");
    let line = "ao --scene cathedral --scale tiny --path orbit --frames 9 --methods tssao --half-resolution \
                --width 33 --height 25 --out";
    let out = vislab(&words(line, &[dir.to_str().unwrap()]), None);
    assert!(out.status.success(), "{}", stderr(&out));
    for map in ["tssao_age_0004.png", "tssao_convergence_0004.png", "ao_0004_tssao.png"] {
        let png = std::fs::read(dir.join(map)).unwrap();
        let size = |at: usize| u32::from_be_bytes(png[at..at + 4].try_into().unwrap());
        assert_eq!((size(16), size(20)), (33, 25), "{map}");
    }
}

#[test]
fn viewcells_writes_the_documented_summary_and_avm_beats_the_kd_baselines() {
    let dir = temp("viewcells");
    let out = viewcells_tiny_office(&dir, ["30000", "60000", "60", "240"], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    for f in ["render_cost.csv", "render_cost.svg", "render_cost_ratio.png", "cut_avm.png"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(keys, ["scene", "samples", "eval_samples", "methods"]);
    let methods: Vec<&str> = v["methods"].as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(methods, ["avs", "avm", "kd-casm", "kd-lasm", "kd-vt", "bsp"]);
    let fields: Vec<&str> = v["methods"]["avm"].as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(fields, ["cells", "render_cost", "build_s", "memory_bytes"]);
    let cost = |m: &str| v["methods"][m]["render_cost"].as_f64().unwrap();
    assert_eq!(v["methods"]["avm"]["cells"], 60);
    assert!(cost("avm") < cost("kd-casm") && cost("avm") < cost("kd-lasm"), "{v}");
    // The cells drive PVS rendering in the culling experiment.
    let cull_dir = temp("viewcells-cull");
    let o = cull_office_with_pvs(
        &dir.join("viewcells.txt"),
        &["--frames", "6", "--width", "96", "--height", "72"],
        &cull_dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(cull_dir.join("summary.json")).unwrap()).unwrap();
    let (pvs, vfc) = (&s["algorithms"]["pvs"], &s["algorithms"]["vfc"]);
    assert!(pvs["triangles_per_frame"].as_f64().unwrap() <= vfc["triangles_per_frame"].as_f64().unwrap(), "{s}");
    assert_eq!(vfc["wrong_pixels"], 0);
    // CHC++ restricted to the PVS draws a subset of what PVS rendering draws.
    let restricted = &s["algorithms"]["chcpp-pvs"];
    assert!(restricted["triangles_per_frame"].as_f64().unwrap() <= pvs["triangles_per_frame"].as_f64().unwrap(), "{s}");
    // The same file with an object the scene lacks added to a PVS: refused, naming it.
    let text = std::fs::read_to_string(dir.join("viewcells.txt")).unwrap();
    let edited = dir.join("edited.txt");
    std::fs::write(&edited, text.replacen("\npvs 0 ", "\npvs 0 999999 ", 1)).unwrap();
    let o = cull_office_with_pvs(&edited, &["--frames", "1"], &temp("viewcells-edited"));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("cell 0's PVS names object 999999"), "{}", stderr(&o));
}

#[test]
fn cull_rejects_bad_parameters() {
    for (args, expect) in [
        (&["--algorithms", "magic"][..], "unknown algorithm"),
        (&["--chcpp-off", "XY"], "unknown component"),
        (&["--batch", "0"], "batch size must be at least 1"),
        (&["--width", "0"], "width and height must be at least 1"),
        (&["--profile", "voodoo2"], "unknown profile"),
        (&["--frames", "0"], "frame count must be at least 1"),
    ] {
        let dir = temp("cullbad");
        let mut all =
            vec!["cull", "--scene", "city", "--scale", "tiny", "--path", "street", "--out", dir.to_str().unwrap()];
        all.extend_from_slice(args);
        let out = vislab(&all, None);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect) && err.lines().count() == 1, "{args:?}: {err}");
    }
}

#[test]
fn explain_writes_the_teaching_views_with_captions() {
    for (view, files) in [
        ("classification", &["classification_chc.png", "classification_chcpp.png", "multiqueries_chcpp.png"][..]),
        ("timelines", &["timeline_chc.png", "timeline_chcpp.png", "trace_sw.json"]),
        ("tssao", &["tssao_age.png", "tssao_convergence.png", "tssao_ao.png"]),
        ("viewcells", &["viewcells.png"]),
    ] {
        let dir = temp(&format!("explain-{view}"));
        let out = vislab(
            &[
                "explain",
                view,
                "--scene",
                "city",
                "--scale",
                "tiny",
                "--path",
                "street",
                "--frame",
                "10",
                "--width",
                "160",
                "--height",
                "120",
                "--out",
                dir.to_str().unwrap(),
                "--force",
            ],
            None,
        );
        assert!(out.status.success(), "{}", stderr(&out));
        for f in files {
            let bytes = std::fs::read(dir.join(f)).unwrap_or_else(|_| panic!("{view}: {f} missing"));
            assert!(bytes.len() > 100, "{view}: {f} is empty");
        }
        let captions = std::fs::read_to_string(dir.join("captions.txt")).unwrap();
        assert!(captions.lines().count() >= 2, "{view}: captions need two lines");
    }
    let out = vislab(
        &[
            "explain",
            "holograms",
            "--scene",
            "city",
            "--scale",
            "tiny",
            "--path",
            "street",
            "--out",
            "/tmp/never-written",
        ],
        None,
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("explain holograms: unknown view"));
    assert!(!std::path::Path::new("/tmp/never-written").exists(), "an error must not create the output folder");
}

#[test]
fn subdivide_writes_the_documented_summary_within_the_budget_whatever_the_thread_count() {
    let run = |threads: &str| {
        let dir = temp(&format!("subdivide-{threads}"));
        let line = concat!(
            "subdivide --scene office --scale tiny --samples 20000 --eval-samples 40000 ",
            "--memory-mb 0.25 --methods int,seq-200,seq-1k --checkpoints 5 --out"
        );
        let out = vislab(&words(line, &[dir.to_str().unwrap(), "--force"]), Some(threads));
        assert!(out.status.success(), "{}", stderr(&out));
        let mut v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
        for f in [
            "curves.csv",
            "table.md",
            "render_cost_memory.svg",
            "cells_per_object.png",
            "histogram.svg",
            "cut_int.png",
            "objects_int.png",
        ] {
            assert!(dir.join(f).is_file(), "{f} missing");
        }
        for m in ["int", "seq-200", "seq-1k"] {
            v["methods"][m]["build_s"] = serde_json::Value::Null;
        }
        (v, dir)
    };
    let (one, dir) = run("1");
    let (two, _) = run("2");
    assert_eq!(one, two, "results depend on the thread count");
    let keys: Vec<&str> = one.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(keys, ["scene", "samples", "memory_budget_bytes", "methods"]);
    let methods: Vec<&str> = one["methods"].as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(methods, ["int", "seq-200", "seq-1k"]);
    let fields: Vec<&str> = one["methods"]["int"].as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(fields, ["view_cells", "objects", "memory_bytes", "render_cost", "build_s"]);
    let budget = one["memory_budget_bytes"].as_u64().unwrap();
    assert_eq!(budget, 1 << 18);
    for m in methods {
        assert!(one["methods"][m]["memory_bytes"].as_u64().unwrap() <= budget, "{m} over the budget: {one}");
    }
    assert_eq!(one["methods"]["seq-1k"]["objects"], 1000);
    // INT's cells drive PVS rendering in the culling experiment.
    let (cells, o) = (dir.join("viewcells_int.txt"), temp("subdivide-cull"));
    let o = cull_office_with_pvs(&cells, &["--frames", "4", "--width", "96", "--height", "72"], &o);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Runs VFC and the view cell file's algorithms on the tiny office's orbit into `out`.
/// `vislab viewcells` on the tiny office with [samples, eval samples, cells, elementary]
/// and `extra` options, writing to `dir`.
fn viewcells_tiny_office(dir: &std::path::Path, sizes: [&str; 4], extra: &[&str]) -> Output {
    let [samples, eval, cells, elementary] = sizes;
    let mut args =
        vec!["viewcells", "--scene", "office", "--scale", "tiny", "--samples", samples, "--eval-samples", eval];
    args.extend(["--cells", cells, "--elementary", elementary, "--out", dir.to_str().unwrap(), "--force"]);
    args.extend(extra);
    vislab(&args, None)
}

/// `vislab cull` of VFC with the view cell file `cells` on the tiny office's orbit, with
/// `options` (frames, rotation), into `out`.
fn cull_office_with_pvs(cells: &std::path::Path, options: &[&str], out: &std::path::Path) -> Output {
    let line = "cull --scene office --scale tiny --path orbit --algorithms vfc --pvs";
    let paths = [cells.to_str().unwrap(), "--out", out.to_str().unwrap(), "--force"];
    vislab(&[&words(line, &paths)[..], options].concat(), None)
}

#[test]
fn geometry_aligned_planes_on_the_rotated_office_write_cut_cells_that_cull_loads() {
    let dir = temp("geometry");
    let extra = ["--rotate", "30", "--methods", "avs", "--geometry-planes", "20", "--geometry-study"];
    let out = viewcells_tiny_office(&dir, ["20000", "40000", "30", "60"], &extra);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = std::fs::read_to_string(dir.join("geometry_planes.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("cells,axis_aligned_us,geometry_aligned_us,ratio"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert!(rows.len() >= 3, "{csv}");
    for r in &rows {
        assert!((r[3] - r[1] / r[2]).abs() < 1e-3 * r[3], "{csv}");
    }
    let cells = dir.join("viewcells.txt");
    assert!(std::fs::read_to_string(&cells).unwrap().contains("\ncut "), "oblique cuts in the file");
    // The file belongs to the rotated office: cull loads it only with the same rotation.
    let cull = |rotate: &str| {
        let options = ["--rotate", rotate, "--frames", "3", "--width", "64", "--height", "48"];
        cull_office_with_pvs(&cells, &options, &temp("geometry-cull"))
    };
    let same = cull("30");
    assert!(same.status.success(), "{}", stderr(&same));
    let other = cull("0");
    assert_eq!(other.status.code(), Some(2), "{}", stderr(&other));
}

#[test]
fn bench_raster_prints_the_documented_json_with_its_block_kernels() {
    let out = vislab(&["bench", "raster", "--only", "query", "--threads", "1", "--kernels", "scalar"], None);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(keys, ["machine", "workloads"]);
    assert!(v["machine"].as_str().unwrap().ends_with(", block kernels scalar"), "{v}");
    let w = v["workloads"].as_array().unwrap();
    let names: Vec<&str> = w.iter().map(|w| w["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["query_hiz_reject", "query_partial"]);
    for w in w {
        let keys: Vec<&str> = w.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        assert_eq!(keys, ["name", "threads", "mtri_per_s", "gpix_per_s", "ns_per_query"]);
        assert_eq!(w["threads"], 1);
        assert!(w["mtri_per_s"].is_null() && w["gpix_per_s"].is_null(), "{w}");
        assert!(w["ns_per_query"].as_f64().unwrap() > 0.0, "{w}");
    }
}

#[test]
fn golden_names_a_moved_figure_and_exits_with_code_2() {
    let dir = temp("golden");
    let d = dir.to_str().unwrap();
    let blessed = vislab(&["golden", "--bless", "--dir", d], None);
    assert!(blessed.status.success(), "{}", stderr(&blessed));
    let file = dir.join("figures.json");
    let text = std::fs::read_to_string(&file).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["culling"]["office/walk"]["opt"]["triangles"] = 1.into();
    std::fs::write(&file, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    // Blessed on the default pool, compared on one thread: the moved figure is the only
    // one named, so the others do not depend on the thread count.
    let moved = vislab(&["golden", "--dir", d], Some("1"));
    assert_eq!(moved.status.code(), Some(2), "{}", stderr(&moved));
    let out = String::from_utf8_lossy(&moved.stdout);
    assert!(out.contains("culling/office/walk/opt/triangles: golden 1, now "), "{out}");
    assert_eq!(stderr(&moved).lines().count(), 1, "{}", stderr(&moved));
    assert!(stderr(&moved).contains("golden files differ: figures.json (1 moved)"), "{}", stderr(&moved));
}
