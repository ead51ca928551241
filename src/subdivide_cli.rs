//! `vislab subdivide`: its options and the run.

use crate::cli::{OutArgs, SceneArgs};
use crate::error::{Error, Result};
use crate::subdivide::{default_seq, Method, SubdivideSetup};
use clap::Args;
use vislab_culling::pvs::interleaved::IntParams;

/// Options of `vislab subdivide`.
#[derive(Args, Debug, Clone)]
pub struct SubdivideArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Construction samples (visibility segments are cast from them).
    #[arg(long, default_value_t = 1_000_000)]
    pub samples: u32,
    /// Evaluation samples, separate from the construction samples.
    #[arg(long, default_value_t = 2_000_000)]
    pub eval_samples: u32,
    /// Memory budget of view cells, objects and PVSs (eq. 3.3), in MiB.
    #[arg(long, default_value_t = 8.0, allow_negative_numbers = true)]
    pub memory_mb: f64,
    /// Comma-separated: int and seq-K (K objects by SAH, e.g. seq-10k); default: int and
    /// SEQ with one object per 100 and per ~17 triangles (the reference's 10k and 60k
    /// objects for 1M triangles).
    #[arg(long, value_delimiter = ',')]
    pub methods: Vec<String>,
    /// Sample distribution: point-direction, two-point, object-surface or mixture.
    #[arg(long, default_value = "mixture")]
    pub distribution: String,
    /// Cost profile whose draw, triangle and fragment costs give r̄'s constants.
    #[arg(long, default_value = "gf8800")]
    pub profile: String,
    /// Splits taken from one domain before switching is considered (3.5.5.2).
    #[arg(long, default_value_t = 100)]
    pub n_min: usize,
    /// Splits after which the other domain is re-evaluated in any case (3.5.5.2).
    #[arg(long, default_value_t = 900)]
    pub n_max: usize,
    /// Affected candidates re-evaluated per batch (3.5.5.2).
    #[arg(long, default_value_t = 2000)]
    pub repair: usize,
    /// Depth of the initial spatial median view space subdivision (3.5.5.4).
    #[arg(long, default_value_t = 6)]
    pub initial_view_depth: u32,
    /// Objects of the initial SAH object space subdivision (3.5.5.4).
    #[arg(long, default_value_t = 256)]
    pub initial_objects: usize,
    /// Rays per PVS entry from which a node's estimates need no undersampling correction
    /// (3.5.4.1); 1 turns the correction off.
    #[arg(long, default_value_t = 4.0, allow_negative_numbers = true)]
    pub trust_ratio: f64,
    /// States evaluated along each construction (points of the render cost/memory curve).
    #[arg(long, default_value_t = 24)]
    pub checkpoints: usize,
    #[command(flatten)]
    pub output: OutArgs,
}

/// Parses the options, runs the experiment and writes its outputs.
pub fn run(a: &SubdivideArgs, memory_limit: u64) -> Result<()> {
    crate::viewcells::check_sample_memory(a.samples, a.eval_samples, memory_limit)?;
    crate::experiment::named_once("--methods", &a.methods)?;
    let distribution = crate::viewcells::distribution(&a.distribution)?;
    if !(a.memory_mb.is_finite() && a.memory_mb > 0.0 && a.memory_mb <= 65536.0) {
        return Err(Error::new(format!("--memory-mb {}", a.memory_mb), "expected a size in (0, 65536] MiB"));
    }
    if a.n_min == 0 || a.n_max < a.n_min {
        return Err(Error::new(format!("--n-min {} --n-max {}", a.n_min, a.n_max), "expected 1 ≤ n_min ≤ n_max"));
    }
    if a.checkpoints == 0 || a.checkpoints > 1000 {
        return Err(Error::new(format!("--checkpoints {}", a.checkpoints), "expected 1 to 1000"));
    }
    if !(a.trust_ratio.is_finite() && a.trust_ratio >= 1.0) {
        return Err(Error::new(format!("--trust-ratio {}", a.trust_ratio), "expected a number ≥ 1"));
    }
    if a.initial_view_depth > 20 {
        return Err(Error::new(format!("--initial-view-depth {}", a.initial_view_depth), "expected at most 20"));
    }
    let profile = crate::profiles::load(&a.profile)?;
    let s = a.scene.load()?;
    let model = crate::viewcells::cost_model(&profile);
    let budget = (a.memory_mb * (1u64 << 20) as f64) as u64;
    let methods = if a.methods.is_empty() {
        let [k1, k2] = default_seq(&s);
        vec![Method::Int, Method::Seq(k1), Method::Seq(k2)]
    } else {
        a.methods
            .iter()
            .map(|m| {
                Method::parse(m).ok_or_else(|| {
                    Error::new(format!("--methods {m}"), "unknown method (expected int or seq-K, e.g. seq-10k)")
                })
            })
            .collect::<Result<Vec<_>>>()?
    };
    let base = SubdivideSetup::new(&s, a.samples, a.eval_samples, budget, model);
    let setup = SubdivideSetup {
        methods,
        distribution,
        checkpoints: a.checkpoints,
        params: IntParams {
            n_min: a.n_min,
            n_max: a.n_max,
            repair: a.repair,
            initial_view_depth: a.initial_view_depth,
            initial_objects: a.initial_objects.max(1),
            trust_ratio: a.trust_ratio,
            ..base.params
        },
        ..base
    };
    crate::subdivide::validate(&setup)?;
    let dir = a.output.create()?;
    let bar = crate::experiment::progress(0, "subdivide");
    let run = crate::subdivide::run(&setup, &|step| bar.set_message(step.to_string()))?;
    bar.finish_and_clear();
    crate::subdivide_output::write_outputs(&dir, &setup, &run)?;
    crate::say!("sampling {:.2} s ({} + {} samples)", run.sampling_s, a.samples, a.eval_samples);
    for m in &run.methods {
        let r = m.result();
        if r.eval.memory_bytes > budget {
            crate::say!(
                "note: {} needs {} bytes in its first state already, over the budget of {budget}",
                m.method.name(),
                r.eval.memory_bytes
            );
        }
        crate::say!(
            "{:>9}: {:>6} view cells {:>7} objects  memory {:>10} bytes  render cost {:10.2} µs  build {:7.2} s",
            m.method.name(),
            r.eval.view_cells,
            r.eval.objects,
            r.eval.memory_bytes,
            r.eval.render_cost,
            m.build_s
        );
    }
    crate::say!(
        "wrote summary.json, curves.csv, table.md, charts, pictures and viewcells_int.txt to {}",
        dir.root().display()
    );
    Ok(())
}
