//! The probability that a node keeps its visibility classification, as a function of its
//! visibility persistence i (thesis 4.3.3.1): measured from the walkthrough's history
//! (eq. 4.1) or the analytic approximation (eq. 4.2).

/// Persistence values tracked; longer persistence counts as the last.
pub const MAX_PERSISTENCE: usize = 64;

/// How p_keep is estimated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PKeepModel {
    /// Eq. 4.1: p_keep(i) ≈ n_i^keep / n_i^all over all previous tests, values missing
    /// for some i propagated piecewise constant from the nearest lower i.
    Measured,
    /// Eq. 4.2: p_keep(i) ≈ 0.99 − 0.7·e^(−i).
    Analytic,
}

/// The counters of eq. 4.1.
#[derive(Clone, Debug)]
pub struct PKeep {
    pub model: PKeepModel,
    pub keep: [u64; MAX_PERSISTENCE],
    pub all: [u64; MAX_PERSISTENCE],
}

impl PKeep {
    pub fn new(model: PKeepModel) -> Self {
        PKeep { model, keep: [0; MAX_PERSISTENCE], all: [0; MAX_PERSISTENCE] }
    }

    /// Eq. 4.2.
    pub fn analytic(i: u32) -> f64 {
        0.99 - 0.7 * libm::exp(-(i as f64))
    }

    /// Counts a test of a node with persistence `i` that kept (or changed) its state.
    pub fn record(&mut self, i: u32, kept: bool) {
        let k = (i as usize).min(MAX_PERSISTENCE - 1);
        self.all[k] += 1;
        self.keep[k] += kept as u64;
    }

    /// Eq. 4.1 with piecewise-constant propagation; `None` where no lower i has data.
    pub fn measured(&self, i: u32) -> Option<f64> {
        let k = (i as usize).min(MAX_PERSISTENCE - 1);
        (0..=k).rev().find(|&j| self.all[j] > 0).map(|j| self.keep[j] as f64 / self.all[j] as f64)
    }

    /// p_keep(i) under the chosen model (the analytic value until there is data).
    pub fn p(&self, i: u32) -> f64 {
        match self.model {
            PKeepModel::Analytic => Self::analytic(i),
            PKeepModel::Measured => self.measured(i).unwrap_or_else(|| Self::analytic(i)),
        }
    }
}

/// Eq. 4.4: p_fail(M) = 1 − Π p_keep(i_N).
pub fn p_fail(p_keeps: &[f64]) -> f64 {
    1.0 - p_keeps.iter().product::<f64>()
}

/// Eq. 4.3 and 4.5: the value V = B / C = |M| / (1 + p_fail(M)·|M|) of a multi-query.
pub fn value(p_keeps: &[f64]) -> f64 {
    let m = p_keeps.len() as f64;
    m / (1.0 + p_fail(p_keeps) * m)
}

/// The greedy grouping of thesis 4.3.3.1 for p_keep values sorted in descending order:
/// the size j ≥ 2 of the next multi-query where V(M_j) reaches its maximum — or 1 when
/// no multi-query beats querying the first node alone. A single query never has to be
/// repeated, so its value is exactly 1; eq. 4.3 would charge it 1 + p_fail, and for nodes
/// likely to turn visible V(M_j) then grows towards 1 from below without a maximum.
pub fn next_group_size(sorted_p_keeps: &[f64]) -> usize {
    if sorted_p_keeps.len() < 2 {
        return sorted_p_keeps.len();
    }
    let (mut best, mut best_value) = (1, 1.0);
    let mut product = sorted_p_keeps[0];
    for (j, p) in sorted_p_keeps.iter().enumerate().skip(1) {
        product *= p;
        let m = (j + 1) as f64;
        let v = m / (1.0 + (1.0 - product) * m);
        if v > best_value {
            (best, best_value) = (j + 1, v);
        } else if best > 1 {
            break;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_curve_matches_eq_4_2() {
        assert!((PKeep::analytic(0) - 0.29).abs() < 1e-12);
        assert!(PKeep::analytic(10) > 0.989);
    }

    #[test]
    fn measured_values_propagate_upward() {
        let mut p = PKeep::new(PKeepModel::Measured);
        assert_eq!(p.measured(3), None);
        p.record(1, true);
        p.record(1, false);
        p.record(4, true);
        assert_eq!(p.measured(0), None);
        assert_eq!(p.measured(1), Some(0.5));
        assert_eq!(p.measured(3), Some(0.5), "propagated from i = 1");
        assert_eq!(p.measured(9), Some(1.0), "propagated from i = 4");
        assert_eq!(p.p(0), PKeep::analytic(0), "no data: analytic");
    }

    #[test]
    fn greedy_group_size_maximises_the_value() {
        // Very likely to stay invisible: large groups pay.
        let sure = vec![0.999; 40];
        let j = next_group_size(&sure);
        assert!(j > 10, "{j}");
        for k in 1..=sure.len() {
            assert!(value(&sure[..k]) <= value(&sure[..j]) + 1e-12 || k > j);
        }
        // Likely to turn visible: single queries.
        assert_eq!(next_group_size(&[0.3, 0.3, 0.3]), 1);
        assert_eq!(next_group_size(&[]), 0);
    }
}
