//! The SSAO estimators behind one interface: AO_n(p) = 1/n Σ C(p, s_i) (eq. 5.3).

use crate::gbuffer::GBuffer;
use crate::kernel::{Kernel, Request, Samples};
use crate::{crytek, fox_compton, hbao, ritschel};

/// A screen-space AO estimator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Estimator {
    Crytek,
    FoxCompton,
    Ritschel,
    Hbao,
}

impl Estimator {
    pub const ALL: [Estimator; 4] = [Estimator::Crytek, Estimator::FoxCompton, Estimator::Ritschel, Estimator::Hbao];

    pub fn name(self) -> &'static str {
        match self {
            Estimator::Crytek => "crytek",
            Estimator::FoxCompton => "fc",
            Estimator::Ritschel => "ritschel",
            Estimator::Hbao => "hbao",
        }
    }

    pub fn parse(s: &str) -> Option<Estimator> {
        Estimator::ALL.into_iter().find(|e| e.name() == s)
    }

    /// Depth fetches one contribution costs.
    pub fn fetches_per_contribution(self) -> u32 {
        match self {
            Estimator::Hbao => hbao::STEPS,
            _ => 1,
        }
    }

    /// How many contributions a budget of `fetches` depth fetches buys (at least one).
    pub fn contributions_for(self, fetches: u32) -> u32 {
        fetches.div_ceil(self.fetches_per_contribution()).max(1)
    }

    /// Σ C(p, s_i) over the contributions of `r`; `front` sees the pixel of each sample in
    /// front of the tangent plane (the neighbourhood test of eq. 5.9 uses them).
    #[inline]
    pub fn contribution_sum<F: FnMut(usize)>(
        self,
        g: &GBuffer,
        k: &Kernel,
        s: &Samples,
        r: Request,
        front: &mut F,
    ) -> f32 {
        match self {
            Estimator::Crytek => crytek::contribution_sum(g, k, s, r, front),
            Estimator::FoxCompton => fox_compton::contribution_sum(g, k, s, r, front),
            Estimator::Ritschel => ritschel::contribution_sum(g, k, s, r, front),
            Estimator::Hbao => hbao::contribution_sum(g, k, s, r, front),
        }
    }
}
