//! # vislab-ao
//!
//! Screen-space ambient occlusion (thesis chapter 5) on the G-buffers of `vislab-raster`:
//! four SSAO estimators of the form AO_n(p) = 1/n Σ C(p, s_i) (eq. 5.3) — Crytek-style
//! ([`crytek`]), Fox & Compton ([`fox_compton`]), Ritschel et al. ([`ritschel`]) and HBAO
//! ([`hbao`]) — the depth-aware blur of the non-temporal baselines ([`blur`]), temporal
//! SSAO ([`tssao`]) with its reprojection ([`reproject`]) and convergence-aware filter
//! ([`filter`]), half resolution ([`resolution`]) and the guard band ([`guard`]), the
//! ray-traced reference ([`raytraced`]) and the quality measures ([`metrics`]).
//!
//! AO values are accessibility: 1 is unoccluded, 0 fully occluded; background is 1.

pub mod blur;
pub mod crytek;
pub mod estimator;
pub mod filter;
pub mod fox_compton;
pub mod gbuffer;
pub mod guard;
pub mod halton;
pub mod hbao;
mod history;
pub mod kernel;
pub mod metrics;
pub mod motion_tiles;
pub mod raytraced;
pub mod reproject;
pub mod resolution;
pub mod ritschel;
pub mod ssao;
pub mod tssao;

pub use blur::Blur;
pub use estimator::Estimator;
pub use gbuffer::GBuffer;
pub use kernel::{Kernel, Samples};
pub use raytraced::RayTracer;
pub use ssao::{AoImage, Ssao};
pub use tssao::{Invalidation, Tssao, TssaoFrame, TssaoParams};
