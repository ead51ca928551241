//! Every CLI error: one line on stderr naming the input and the problem, exit code 2.
//! One table, one row per case.

mod common;

use common::TempDir;
use std::process::Command;

/// A case's command line: a command on a tiny scene, the case's options, `--out`.
fn on<'a>(command: &[&'a str], options: &[&'a str], out: &'a str) -> Vec<&'a str> {
    [command, options, &["--out", out]].concat()
}

#[test]
fn every_bad_input_gets_one_line_naming_it_and_exit_code_2() {
    let dir = TempDir::new("errors");
    let write = |name: &str, text: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let bad_obj = write("bad.obj", b"v 0 0 0\nv 1 0 0\nf 1 2 9\n");
    let bad_profile = write("bad.toml", b"cpu_draw_us = lots\n");
    let short_profile = write("short.toml", b"cpu_draw_us = 1\n");
    let bad_path = write("bad.path", b"frames 10\nkey 0 0 0 1 1\n");
    let script = write("s.script", b"draw 0\n");
    let bad_script = write("bad.script", b"teleport\n");
    let office_cells =
        write("office.cells", b"scene office\nhash 00000000000000ff\ncells 1\nbox 0 0 0 0 1 1 1\npvs 0 1 2\n");
    let bad_cells = write("bad.cells", b"scene city\nhash 00ff\ncells 1\nbox 0 0 0 0 1 1\n");
    let folder_obj = dir.join("folder.obj");
    std::fs::create_dir_all(&folder_obj).unwrap();
    let folder_obj = folder_obj.to_str().unwrap().to_string();
    let taken = dir.join("taken");
    std::fs::create_dir_all(&taken).unwrap();
    std::fs::write(taken.join("mine.txt"), "keep").unwrap();
    let out = dir.join("out").to_str().unwrap().to_string();
    let missing_folder = dir.join("missing").join("p.toml").to_str().unwrap().to_string();
    let taken = taken.to_str().unwrap().to_string();
    let city = ["--scene", "city", "--scale", "tiny"];
    let cath = ["--scene", "cathedral", "--scale", "tiny"];
    let ao = ["ao", cath[0], cath[1], cath[2], cath[3], "--path", "orbit"];
    let viewcells = ["viewcells", cath[0], cath[1], cath[2], cath[3]];
    let subdivide = ["subdivide", cath[0], cath[1], cath[2], cath[3]];
    let cull = ["cull", city[0], city[1], city[2], city[3], "--path", "street"];
    let render = ["render", city[0], city[1], city[2], city[3], "--path", "street"];
    let trace = ["trace", city[0], city[1], city[2], city[3], "--path", "street"];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["scene-info", "--scene", "atlantis"], "--scene atlantis: unknown scene"),
        (vec!["scene-info", "--scene", "city", "--scale", "gigantic"], "--scale gigantic: unknown scale"),
        (vec!["scene-info", "--scene", &bad_obj], "bad.obj:3: face: vertex index 9 out of range"),
        (vec!["scene-info", "--scene", &folder_obj], "folder.obj: not a regular file"),
        (on(&trace, &["--script", "/dev/zero"], &out), "/dev/zero: not a regular file"),
        (on(&cull, &["--pvs", "/dev/zero"], &out), "/dev/zero: not a regular file"),
        (
            vec!["render", city[0], city[1], city[2], city[3], "--path", "moon", "--out", &out],
            "--path moon: unknown path",
        ),
        (
            vec!["render", city[0], city[1], city[2], city[3], "--path", &bad_path, "--out", &out],
            "bad.path:2: key takes six finite numbers",
        ),
        (on(&render, &["--frame", "999"], &out), "--frame 999: path city/street has frames 0..48"),
        (on(&render, &["--width", "0"], &out), "width and height must be at least 1"),
        (
            on(&render, &["--width", "16384", "--height", "16384", "--max-memory-mb", "64"], &out),
            "over the limit of 64 MiB",
        ),
        (
            vec!["render", city[0], city[1], city[2], city[3], "--path", "street", "--out", &taken],
            "not empty and was not written by vislab",
        ),
        (
            on(&trace, &["--script", &script, "--profile", &bad_profile], &out),
            "bad.toml:1: field 'cpu_draw_us': 'lots' is not a number",
        ),
        (on(&trace, &["--script", &script, "--profile", &short_profile], &out), "field 'cpu_query_us' is missing"),
        (on(&trace, &["--script", &bad_script], &out), "bad.script:1: cannot read 'teleport'"),
        (on(&trace, &[], &out), "give exactly one of --script FILE and --algorithm NAME"),
        (on(&trace, &["--algorithm", "magic"], &out), "--algorithm magic: unknown algorithm"),
        (on(&cull, &["--batch", "0"], &out), "--batch 0: batch size must be at least 1"),
        (on(&cull, &["--threshold", "-5"], &out), "unexpected argument '-5'"),
        (on(&cull, &["--algorithms", "chc,magic"], &out), "--algorithms magic: unknown algorithm"),
        (on(&cull, &["--chcpp-off", "ZZ"], &out), "--chcpp-off ZZ: unknown component"),
        (on(&cull, &["--algorithms", "vfc,chc,vfc"], &out), "--algorithms vfc,chc,vfc: vfc is named twice"),
        (on(&ao, &["--methods", "tssao,hbao,tssao"], &out), "--methods tssao,hbao,tssao: tssao is named twice"),
        (on(&viewcells, &["--methods", "avs,avs"], &out), "--methods avs,avs: avs is named twice"),
        (on(&subdivide, &["--methods", "int,int"], &out), "--methods int,int: int is named twice"),
        (on(&ao, &["--methods", "ssao,tssao"], &out), "--methods ssao: unknown method"),
        (on(&ao, &["--blur", "fuzzy"], &out), "--blur fuzzy: unknown blur"),
        (on(&ao, &["--samples", "0"], &out), "--samples 0: must be at least 1"),
        (on(&ao, &["--c-rot", "2"], &out), "c_rot must be in [0, 1], got 2"),
        (on(&ao, &["--c-adaptive", "-0.5"], &out), "c_adaptive must be in [0, 1], got -0.5"),
        (on(&ao, &["--radius=-1"], &out), "--radius -1: must be a positive number"),
        (on(&ao, &["--guard-band", "0.9"], &out), "--guard-band 0.9: must be in [0, 0.5]"),
        (on(&ao, &["--estimator", "vray"], &out), "--estimator vray: unknown estimator"),
        (on(&ao, &["--timing", "guess"], &out), "--timing guess: expected measured or modeled"),
        (on(&ao, &["--k2", "0"], &out), "k1 and k2 must be at least 1"),
        (on(&ao, &["--raytrace-spp", "4000000000"], &out), "--raytrace-spp 4000000000: at most 65536 per pixel"),
        (
            on(&ao, &["--converged-samples", "8193"], &out),
            "--converged-samples 8193: at most 8192 per pixel (the sample table's size)",
        ),
        (on(&ao, &["--n-max", "10000"], &out), "k1 (32), k2 (8) and n_max (10000) must be at most 8192"),
        (
            on(&viewcells, &["--samples", "4000000000"], &out),
            "--samples 4000000000 --eval-samples 1000000: their visibility segments alone would take",
        ),
        (
            on(&viewcells, &["--samples", "900", "--cells", "901"], &out),
            "--elementary 5000: more view cells than construction samples (900)",
        ),
        (
            on(&viewcells, &["--samples", "9000", "--cells", "9001"], &out),
            "--cells 9001: more view cells than construction samples (9000)",
        ),
        (on(&subdivide, &["--samples", "4000000000"], &out), "(raise it with --max-memory-mb)"),
        (on(&cull, &["--studies", "--study-frames", "0"], &out), "--study-frames 0: frame count must be at least 1"),
        (on(&viewcells, &["--samples", "0"], &out), "--samples 0: need at least one"),
        (on(&viewcells, &["--rotate", "NaN"], &out), "--rotate NaN: the angle must be a finite number of degrees"),
        (on(&viewcells, &["--cells", "0"], &out), "--cells 0: need at least one view cell"),
        (on(&viewcells, &["--methods", "avs,voronoi"], &out), "--methods voronoi: unknown method"),
        (on(&viewcells, &["--distribution", "sideways"], &out), "--distribution sideways: unknown distribution"),
        (on(&subdivide, &["--memory-mb", "0"], &out), "--memory-mb 0: expected a size in (0, 65536] MiB"),
        (on(&subdivide, &["--methods", "int,seq-x"], &out), "--methods seq-x: unknown method"),
        (on(&subdivide, &["--n-min", "0"], &out), "--n-min 0 --n-max 900: expected 1 ≤ n_min ≤ n_max"),
        (on(&subdivide, &["--samples", "0"], &out), "--samples/--eval-samples: must be at least 1"),
        (
            on(&cull, &["--pvs", &office_cells], &out),
            "office.cells: view cells of scene office (hash 00000000000000ff), not of city",
        ),
        (on(&cull, &["--pvs", &bad_cells], &out), "bad.cells:4: box takes a cell id and six finite numbers"),
        (on(&render, &["--backend", "metal"], &out), "--backend metal: unknown backend (expected sim or wgpu)"),
        (on(&cull, &["--studies", "--backend", "wgpu"], &out), "--studies: the studies run on the simulated device"),
        (vec!["calibrate", "--backend", "sim", "--out", &out], "--backend sim: only wgpu can be calibrated"),
        (vec!["calibrate", "--backend", "wgpu", "--out", &missing_folder], "missing/p.toml: folder"),
        (vec!["bench", "teapot"], "bench teapot: unknown benchmark"),
        (vec!["bench", "raster", "--threads", "0"], "--threads 0: thread count must be at least 1"),
        (vec!["bench", "device", "--threads", "0"], "--threads 0: thread count must be at least 1"),
        (vec!["bench", "ao", "--threads", "0"], "--threads 0: thread count must be at least 1"),
        (vec!["bench", "raster", "--threads", "4294967296"], "--threads 4294967296: thread count must be at most 1024"),
        (vec!["bench", "raster", "--kernels", "sse9"], "--kernels sse9: not a set of block kernels this CPU runs"),
        (vec!["bench", "ao", "--kernels", "scalar"], "--kernels scalar: only `bench raster` chooses block kernels"),
        (vec!["bench", "device", "--only", "city"], "--only city: only `bench raster` selects workloads"),
        (vec!["bench", "raster", "--only", "city_frames"], "--only city_frames: no workload's name contains it"),
        (vec!["launch"], "unrecognized subcommand 'launch'"),
    ];
    for (args, expect) in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_vislab")).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err}");
        assert!(err.starts_with("vislab: error: ") && err.contains(expect), "{args:?}: expected '{expect}' in: {err}");
    }
    assert_eq!(
        std::fs::read_to_string(dir.join("taken").join("mine.txt")).unwrap(),
        "keep",
        "a refused folder was touched"
    );
}
