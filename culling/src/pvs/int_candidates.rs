//! Split candidates of the interleaved subdivision (thesis 3.5.5.1): for a view cell,
//! planes at the end points of its clipped segments; for an object, planes at its
//! triangles' centroids; on three axes, each evaluated by a sweep that counts what is seen
//! on either side incrementally. A candidate's priority is p = dR/dM (eq. 3.5) with the
//! render cost reduction of eq. 3.7 (view) or eq. 3.9 (object), both corrected for
//! undersampling (3.5.4.1).
//!
//! Within a sweep, a view cell's objects keep their cost r̄(O, V) in the cell being split
//! (as AV-S does); an object's parts are costed exactly over the cells that see them,
//! Σ p(V)·max(a, b·t, c·pixels), with a part's pixels estimated from the whole object's
//! by the ratio of squared bounding-sphere radii. The costs kept for the partition are
//! exact; only the choice of plane uses these estimates.

use super::memory::MemoryModel;
use super::render_cost::RenderCostModel;
use super::subset::evenly;
use glam::Vec3;
use vislab_raster::Aabb;

/// A leaf's best split and its priority.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    pub axis: usize,
    pub position: f32,
    /// dR: the expected render cost saved (µs, p(V) as a fraction of the view space).
    pub reduction: f64,
    /// dM: the bytes added.
    pub memory: f64,
}

impl Candidate {
    /// p = dR/dM (eq. 3.5).
    pub fn priority(&self) -> f64 {
        self.reduction / self.memory
    }
}

/// What the sweeps share.
#[derive(Clone, Copy, Debug)]
pub struct SweepSettings {
    pub max_candidates: usize,
    /// Rays per PVS entry from which a node's own estimates are fully trusted.
    pub trust_ratio: f64,
    pub memory: MemoryModel,
}

impl SweepSettings {
    /// The credibility of estimates from `rays` rays seeing `pvs` entries (3.5.4.1): 0
    /// when every ray sees something different, 1 from `trust_ratio` rays per entry.
    pub fn credibility(&self, rays: u32, pvs: u32) -> f64 {
        if pvs == 0 || self.trust_ratio <= 1.0 {
            return 1.0;
        }
        ((rays as f64 / pvs as f64 - 1.0) / (self.trust_ratio - 1.0)).clamp(0.0, 1.0)
    }

    /// Blends a child's estimate with its parent's (3.5.4.1).
    fn corrected(&self, rays: u32, pvs: u32, own: (f64, f64), parent: (f64, f64)) -> (f64, f64) {
        let w = self.credibility(rays, pvs);
        (w * own.0 + (1.0 - w) * parent.0, w * own.1 + (1.0 - w) * parent.1)
    }
}

/// A view cell to split: its box, its share of the view space and its clipped segments
/// as (end points, local object indices seen at the ends); `costs[o]` is r̄(O, V).
pub struct ViewInput<'a> {
    pub bounds: Aabb,
    /// p(V): the cell's share of the view space.
    pub p: f64,
    pub segments: &'a [(Vec3, Vec3, [Option<u32>; 2])],
    pub costs: &'a [f64],
}

/// The best split of a view cell on one axis (eq. 3.6–3.7).
pub fn view_axis(input: &ViewInput, axis: usize, s: &SweepSettings) -> Option<Candidate> {
    let (lo, hi) = (input.bounds.min[axis], input.bounds.max[axis]);
    if hi - lo <= 1e-5 * (1.0 + hi.abs()) || input.costs.is_empty() {
        return None;
    }
    let segs = input.segments;
    let mut candidates: Vec<f32> =
        segs.iter().flat_map(|(a, b, _)| [a[axis], b[axis]]).filter(|&x| x > lo && x < hi).collect();
    candidates.sort_by(f32::total_cmp);
    candidates.dedup();
    let candidates = evenly(&candidates, s.max_candidates);
    let parent_cost: f64 = input.costs.iter().sum();
    let parent_pvs = input.costs.len() as u32;
    let n = input.costs.len();
    let (mut back, mut front) = (vec![0u32; n], vec![0u32; n]);
    let (mut back_cost, mut front_cost) = (0.0f64, 0.0f64);
    let (mut back_pvs, mut front_pvs) = (0u32, 0u32);
    let mut starts: Vec<(f32, usize)> = Vec::with_capacity(segs.len());
    let mut ends: Vec<(f32, usize)> = Vec::with_capacity(segs.len());
    for (k, (a, b, objs)) in segs.iter().enumerate() {
        starts.push((a[axis].min(b[axis]), k));
        ends.push((a[axis].max(b[axis]), k));
        for &o in objs.iter().flatten() {
            if front[o as usize] == 0 {
                front_cost += input.costs[o as usize];
                front_pvs += 1;
            }
            front[o as usize] += 1;
        }
    }
    starts.sort_by(|x, y| x.0.total_cmp(&y.0));
    ends.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (mut si, mut ei) = (0usize, 0usize);
    let mut best: Option<Candidate> = None;
    for &x in &candidates {
        while si < starts.len() && starts[si].0 < x {
            for &o in segs[starts[si].1].2.iter().flatten() {
                if back[o as usize] == 0 {
                    back_cost += input.costs[o as usize];
                    back_pvs += 1;
                }
                back[o as usize] += 1;
            }
            si += 1;
        }
        while ei < ends.len() && ends[ei].0 <= x {
            for &o in segs[ends[ei].1].2.iter().flatten() {
                front[o as usize] -= 1;
                if front[o as usize] == 0 {
                    front_cost -= input.costs[o as usize];
                    front_pvs -= 1;
                }
            }
            ei += 1;
        }
        let f = ((x - lo) / (hi - lo)) as f64;
        let (p_back, p_front) = (input.p * f, input.p * (1.0 - f));
        let parent = (parent_cost, parent_pvs as f64);
        let (rays_back, rays_front) = (si as u32, (segs.len() - ei) as u32);
        let b = s.corrected(rays_back, back_pvs, (back_cost, back_pvs as f64), parent);
        let fr = s.corrected(rays_front, front_pvs, (front_cost.max(0.0), front_pvs as f64), parent);
        let reduction = input.p * parent_cost - (p_back * b.0 + p_front * fr.0);
        let memory = s.memory.view_cell as f64 + s.memory.entry as f64 * (b.1 + fr.1 - parent_pvs as f64);
        let c = Candidate { axis, position: x, reduction, memory: memory.max(1.0) };
        if reduction > 0.0 && best.is_none_or(|b| c.priority() > b.priority()) {
            best = Some(c);
        }
    }
    best
}

/// An object to split: its triangles as (centroid, bounds, local cells seen by the rays
/// ending on it), and per local cell p(V) and c·pixels(O, V) (µs).
pub struct ObjectInput<'a> {
    pub triangles: &'a [(Vec3, Aabb, Vec<u32>)],
    pub p: &'a [f64],
    pub q: &'a [f64],
    pub model: &'a RenderCostModel,
}

/// Sums of p(V) and p(V)·q(V) over a set of cells, by rank of q (a Fenwick tree), so
/// that Σ p(V)·max(m, α·q(V)) over the set is two prefix sums.
struct CostTree {
    sums: Vec<(f64, f64)>,
}

impl CostTree {
    fn new(n: usize) -> CostTree {
        CostTree { sums: vec![(0.0, 0.0); n + 1] }
    }

    fn add(&mut self, rank: usize, p: f64, pq: f64) {
        let mut i = rank + 1;
        while i < self.sums.len() {
            self.sums[i].0 += p;
            self.sums[i].1 += pq;
            i += i & i.wrapping_neg();
        }
    }

    /// Sums over ranks `0..k`.
    fn prefix(&self, k: usize) -> (f64, f64) {
        let (mut i, mut acc) = (k, (0.0, 0.0));
        while i > 0 {
            acc.0 += self.sums[i].0;
            acc.1 += self.sums[i].1;
            i -= i & i.wrapping_neg();
        }
        acc
    }
}

/// Σ p(V)·max(m, α·q(V)) over a set with sums `prefix` by rank and `total`: the cells
/// whose q is at most m/α pay m, the others α·q.
fn part_cost(sorted_q: &[f64], m: f64, alpha: f64, prefix: impl Fn(usize) -> (f64, f64), total: (f64, f64)) -> f64 {
    let k = if alpha > 0.0 { sorted_q.partition_point(|&q| q * alpha <= m) } else { sorted_q.len() };
    let below = prefix(k);
    m * below.0 + alpha * (total.1 - below.1)
}

/// The best split of an object on one axis (eq. 3.8–3.9). A part's pixels are the
/// object's scaled by its squared bounding-sphere radius, as the cost model projects
/// bounding spheres.
pub fn object_axis(input: &ObjectInput, axis: usize, s: &SweepSettings) -> Option<Candidate> {
    let tris = input.triangles;
    let n = input.p.len();
    if tris.len() < 2 || n == 0 {
        return None;
    }
    let m = input.model;
    let mut sorted: Vec<usize> = (0..tris.len()).collect();
    sorted.sort_by(|&i, &j| tris[i].0[axis].total_cmp(&tris[j].0[axis]).then(i.cmp(&j)));
    // Cut k puts sorted[..k] below the plane at sorted[k]'s centroid.
    let cuts: Vec<usize> = (1..tris.len()).filter(|&k| tris[sorted[k - 1]].0[axis] < tris[sorted[k]].0[axis]).collect();
    let cuts = evenly(&cuts, s.max_candidates);
    // Bounds of every prefix and suffix of the sorted triangles.
    let mut suffix = vec![Aabb::EMPTY; tris.len() + 1];
    for k in (0..tris.len()).rev() {
        suffix[k] = suffix[k + 1].union(&tris[sorted[k]].1);
    }
    let radius2 = |b: &Aabb| (b.max - b.min).length_squared() as f64;
    let whole = radius2(&suffix[0]).max(f64::MIN_POSITIVE);
    // Cells by rank of q, with prefix sums for the parent's set.
    let mut by_q: Vec<usize> = (0..n).collect();
    by_q.sort_by(|&i, &j| input.q[i].total_cmp(&input.q[j]).then(i.cmp(&j)));
    let mut rank = vec![0usize; n];
    for (r, &c) in by_q.iter().enumerate() {
        rank[c] = r;
    }
    let sorted_q: Vec<f64> = by_q.iter().map(|&c| input.q[c]).collect();
    let mut all_prefix = vec![(0.0f64, 0.0f64); n + 1];
    for (r, &c) in by_q.iter().enumerate() {
        all_prefix[r + 1] = (all_prefix[r].0 + input.p[c], all_prefix[r].1 + input.p[c] * input.q[c]);
    }
    let all_total = all_prefix[n];
    let total_t = tris.len() as f64;
    let parent = part_cost(&sorted_q, m.a.max(m.b * total_t), 1.0, |k| all_prefix[k], all_total);
    let (mut below, mut above) = (vec![0u32; n], vec![0u32; n]);
    let (mut tree_below, mut tree_above) = (CostTree::new(n), CostTree::new(n));
    let (mut total_below, mut total_above) = ((0.0f64, 0.0f64), (0.0f64, 0.0f64));
    let (mut pvs_below, mut pvs_above, mut rays_below, mut rays_above) = (0u32, 0u32, 0u32, 0u32);
    for (_, _, cells) in tris {
        for &c in cells {
            let c = c as usize;
            if above[c] == 0 {
                tree_above.add(rank[c], input.p[c], input.p[c] * input.q[c]);
                total_above = (total_above.0 + input.p[c], total_above.1 + input.p[c] * input.q[c]);
                pvs_above += 1;
            }
            above[c] += 1;
        }
        rays_above += cells.len() as u32;
    }
    let (mut bounds_below, mut moved) = (Aabb::EMPTY, 0usize);
    let mut best: Option<Candidate> = None;
    for &k in &cuts {
        while moved < k {
            let (_, bounds, cells) = &tris[sorted[moved]];
            for &c in cells {
                let c = c as usize;
                let (p, pq) = (input.p[c], input.p[c] * input.q[c]);
                if below[c] == 0 {
                    tree_below.add(rank[c], p, pq);
                    total_below = (total_below.0 + p, total_below.1 + pq);
                    pvs_below += 1;
                }
                below[c] += 1;
                above[c] -= 1;
                if above[c] == 0 {
                    tree_above.add(rank[c], -p, -pq);
                    total_above = (total_above.0 - p, total_above.1 - pq);
                    pvs_above -= 1;
                }
            }
            rays_below += cells.len() as u32;
            rays_above -= cells.len() as u32;
            bounds_below = bounds_below.union(bounds);
            moved += 1;
        }
        let side = |t: f64, b: &Aabb, tree: &CostTree, total: (f64, f64), pvs: u32, rays: u32| {
            let (floor, alpha) = (m.a.max(m.b * t), radius2(b) / whole);
            let own = (part_cost(&sorted_q, floor, alpha, |k| tree.prefix(k), total), pvs as f64);
            let as_parent = (part_cost(&sorted_q, floor, alpha, |k| all_prefix[k], all_total), n as f64);
            s.corrected(rays, pvs, own, as_parent)
        };
        let lo = side(k as f64, &bounds_below, &tree_below, total_below, pvs_below, rays_below);
        let hi = side(total_t - k as f64, &suffix[k], &tree_above, total_above, pvs_above, rays_above);
        let reduction = parent - (lo.0 + hi.0);
        let memory = s.memory.object as f64 + s.memory.entry as f64 * (lo.1 + hi.1 - n as f64);
        let position = tris[sorted[k]].0[axis];
        let c = Candidate { axis, position, reduction, memory: memory.max(1.0) };
        if reduction > 0.0 && best.is_none_or(|b| c.priority() > b.priority()) {
            best = Some(c);
        }
    }
    best
}

/// The better of per-axis candidates (the first axis wins ties).
pub fn best_of(per_axis: impl IntoIterator<Item = Option<Candidate>>) -> Option<Candidate> {
    per_axis.into_iter().flatten().fold(None, |best: Option<Candidate>, c| match best {
        Some(b) if b.priority() >= c.priority() => Some(b),
        _ => Some(c),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(trust_ratio: f64) -> SweepSettings {
        SweepSettings { max_candidates: 1000, trust_ratio, memory: MemoryModel::default() }
    }

    #[test]
    fn credibility_goes_from_the_parent_to_the_node_with_rays_per_entry() {
        let s = settings(4.0);
        assert_eq!(s.credibility(10, 10), 0.0);
        assert_eq!(s.credibility(5, 10), 0.0);
        assert_eq!(s.credibility(40, 10), 1.0);
        assert!((s.credibility(25, 10) - 0.5).abs() < 1e-12);
        assert_eq!(settings(1.0).credibility(1, 10), 1.0, "a ratio of 1 turns the correction off");
    }

    /// Brute force of the object sweep: every cut, explicit cell sets, r̄ per cell.
    #[test]
    fn the_object_sweep_finds_the_brute_force_best_cut() {
        let m = RenderCostModel { a: 4.0, b: 0.5, c: 0.001, width: 640, height: 480, fov_y: 1.0 };
        let mut next = crate::pvs::uniform(0x9e37_79b9u64);
        let cells = 9;
        let p: Vec<f64> = (0..cells).map(|_| 0.05 + next() as f64 * 0.1).collect();
        let q: Vec<f64> = (0..cells).map(|_| next() as f64 * 30.0).collect();
        // Every cell sees some triangle, as an object's cells do.
        let tris: Vec<(Vec3, Aabb, Vec<u32>)> = (0..14)
            .map(|i| {
                let c = Vec3::new(next(), next(), next()) * 4.0;
                let seen: Vec<u32> = (0..cells as u32).filter(|&k| next() < 0.3 || k as usize == i % cells).collect();
                (c, Aabb { min: c - 0.2, max: c + 0.2 }, seen)
            })
            .collect();
        let input = ObjectInput { triangles: &tris, p: &p, q: &q, model: &m };
        let best = object_axis(&input, 0, &settings(1.0)).unwrap();
        let whole = tris.iter().fold(Aabb::EMPTY, |b, t| b.union(&t.1));
        let r2 = |b: &Aabb| (b.max - b.min).length_squared() as f64;
        let cost = |part: &[&(Vec3, Aabb, Vec<u32>)]| {
            let mut seen: Vec<u32> = part.iter().flat_map(|t| t.2.iter().copied()).collect();
            seen.sort_unstable();
            seen.dedup();
            let b = part.iter().fold(Aabb::EMPTY, |b, t| b.union(&t.1));
            let alpha = r2(&b) / r2(&whole);
            let floor = m.a.max(m.b * part.len() as f64);
            seen.iter().map(|&c| p[c as usize] * floor.max(alpha * q[c as usize])).sum::<f64>()
        };
        let all: Vec<_> = tris.iter().collect();
        let parent = cost(&all);
        let mut brute = f64::NEG_INFINITY;
        for t in &tris {
            let x = t.0.x;
            let (lo, hi): (Vec<_>, Vec<_>) = tris.iter().partition(|u| u.0.x < x);
            if lo.is_empty() || hi.is_empty() {
                continue;
            }
            let n = |v: &[&(Vec3, Aabb, Vec<u32>)]| {
                let mut s: Vec<u32> = v.iter().flat_map(|t| t.2.iter().copied()).collect();
                s.sort_unstable();
                s.dedup();
                s.len() as f64
            };
            let all_cells = n(&all);
            let dr = parent - cost(&lo) - cost(&hi);
            let dm = 40.0 + 4.0 * (n(&lo) + n(&hi) - all_cells);
            if dr > 0.0 {
                brute = brute.max(dr / dm);
            }
        }
        assert!((best.priority() - brute).abs() < 1e-9 * brute.abs().max(1.0), "{} vs {brute}", best.priority());
    }

    #[test]
    fn the_view_sweep_finds_the_brute_force_best_plane() {
        let mut next = crate::pvs::uniform(0x51_7cc1_b727_220au64);
        let bounds = Aabb { min: Vec3::ZERO, max: Vec3::splat(10.0) };
        let costs: Vec<f64> = (0..8).map(|k| 4.0 + k as f64).collect();
        let segments: Vec<(Vec3, Vec3, [Option<u32>; 2])> = (0..30)
            .map(|_| {
                let a = Vec3::new(next(), next(), next()) * 10.0;
                let b = Vec3::new(next(), next(), next()) * 10.0;
                (a, b, [Some((next() * 8.0) as u32 % 8), (next() < 0.5).then_some((next() * 8.0) as u32 % 8)])
            })
            .collect();
        let input = ViewInput { bounds, p: 0.5, segments: &segments, costs: &costs };
        let axis = 1;
        let best = view_axis(&input, axis, &settings(1.0)).unwrap();
        let mut seen: Vec<u32> = segments.iter().flat_map(|s| s.2.into_iter().flatten()).collect();
        seen.sort_unstable();
        seen.dedup();
        let parent: f64 = seen.iter().map(|&o| costs[o as usize]).sum();
        let mut brute = f64::NEG_INFINITY;
        for s in &segments {
            for x in [s.0[axis], s.1[axis]] {
                let side = |below: bool| {
                    let mut pvs: Vec<u32> = segments
                        .iter()
                        .filter(|t| if below { t.0[axis].min(t.1[axis]) < x } else { t.0[axis].max(t.1[axis]) > x })
                        .flat_map(|t| t.2.into_iter().flatten())
                        .collect();
                    pvs.sort_unstable();
                    pvs.dedup();
                    (pvs.iter().map(|&o| costs[o as usize]).sum::<f64>(), pvs.len() as f64)
                };
                let (f, (b, nb), (a, na)) = (x as f64 / 10.0, side(true), side(false));
                let dr = 0.5 * parent - 0.5 * (f * b + (1.0 - f) * a);
                let dm = 40.0 + 4.0 * (nb + na - seen.len() as f64);
                if dr > 0.0 {
                    brute = brute.max(dr / dm);
                }
            }
        }
        // The sweep measures volume shares in f32.
        assert!((best.priority() - brute).abs() < 1e-6 * brute.abs().max(1.0), "{} vs {brute}", best.priority());
    }
}
