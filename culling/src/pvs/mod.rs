//! Visibility preprocessing (thesis 3.2–3.4): global visibility sampling, the render cost
//! model and adaptive view cell construction.
//!
//! - [`sampling`] — visibility segments from forward and backward rays (3.2), with empty
//!   view space detection (fig. 3.2) and the sample distributions of 3.2.1;
//! - [`render_cost`] — the render cost model c_r = Σ p(V)·r(PVS_V) (eq. 3.1, 3.3.1);
//! - [`bsp`] — the view space partition (a BSP tree; box cells, or convex [`polytope`]s
//!   where geometry-aligned planes cut them) and c_r evaluation;
//! - [`avs`] — AV-S, the priority-driven BSP subdivision of view space (3.4.3.1), with
//!   optional [`geometry_planes`];
//! - [`avm`] — AV-M, greedy merging with the merge history tree (3.4.3.2, 3.4.4.1);
//! - [`file`](mod@file) and [`culler`] — the view cell file and rendering from its PVSs (6.2.1);
//!   [`restricted`] an online algorithm (CHC++) restricted to the PVS (6.2.1);
//! - [`subset`] — the candidate subsets above a limit;
//! - [`kd`] and [`auto_bsp`] — the baselines KD-CASM, KD-LASM, KD-VT and the
//!   auto-partition BSP (3.4.5.3);
//! - [`interleaved`] — INT, the interleaved view space ([`view_space`]) and object space
//!   ([`object_space`]) subdivision of 3.5 with its candidates ([`int_candidates`]) and
//!   memory cost ([`memory`]); [`seq`] the sequential baseline and [`partition_eval`] the
//!   evaluation of both with separate samples.

pub mod auto_bsp;
pub mod avm;
pub mod avs;
pub mod bsp;
pub mod culler;
pub mod file;
pub mod geometry_planes;
pub mod int_candidates;
pub mod interleaved;
pub mod kd;
pub mod memory;
pub mod object_space;
pub mod partition_eval;
pub mod polytope;
pub mod ranked;
pub mod render_cost;
pub mod restricted;
pub mod sampling;
pub mod seq;
pub mod subset;
pub mod view_space;

/// The unit tests' pseudo-random numbers in [0, 1): a seeded xorshift, so each test's
/// synthetic instance is the same on every run.
#[cfg(test)]
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f32 {
    let mut h = seed;
    move || {
        h ^= h << 13;
        h ^= h >> 7;
        h ^= h << 17;
        (h >> 40) as f32 / (1u64 << 24) as f32
    }
}
