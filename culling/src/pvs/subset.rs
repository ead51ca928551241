//! Candidate subsets for the split searches (thesis 3.4.3.1: above a limit, a subset of
//! the candidate planes is evaluated): a seeded random subset for AV-S, evenly spread
//! members for INT. Both are deterministic, so results do not depend on thread count.

/// At most `n` evenly spread members of a sorted list.
pub fn evenly<T: Copy>(sorted: &[T], n: usize) -> Vec<T> {
    if sorted.len() <= n || n == 0 {
        return sorted.to_vec();
    }
    (0..n).map(|k| sorted[(k * sorted.len()) / n + sorted.len() / (2 * n)]).collect()
}

/// At most `n` members of `items` drawn at random (a partial Fisher–Yates shuffle seeded
/// by `seed`), in their original order.
pub fn random<T: Copy>(items: &[T], n: usize, seed: u64) -> Vec<T> {
    if items.len() <= n {
        return items.to_vec();
    }
    let mut index: Vec<usize> = (0..items.len()).collect();
    let mut state = seed;
    for k in 0..n {
        let j = k + (splitmix(&mut state) % (items.len() - k) as u64) as usize;
        index.swap(k, j);
    }
    let mut chosen = index[..n].to_vec();
    chosen.sort_unstable();
    chosen.into_iter().map(|i| items[i]).collect()
}

/// A seed from the bits of some numbers (a cell's bounds, an axis).
pub fn seed_of(values: &[f32]) -> u64 {
    let mut state = 0x9e37_79b9_7f4a_7c15;
    for v in values {
        state ^= v.to_bits() as u64;
        splitmix(&mut state);
    }
    splitmix(&mut state)
}

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_subsets_are_distinct_ordered_reproducible_and_not_evenly_spread() {
        let items: Vec<u32> = (0..1000).collect();
        let a = random(&items, 64, 7);
        assert_eq!(a, random(&items, 64, 7));
        assert_ne!(a, random(&items, 64, 8));
        assert_eq!(a.len(), 64);
        assert!(a.windows(2).all(|w| w[0] < w[1]), "distinct and in order");
        assert_ne!(a, evenly(&items, 64));
        assert_eq!(random(&items[..10], 64, 7), items[..10].to_vec());
        assert_eq!(evenly(&items, 4), vec![125, 375, 625, 875]);
    }
}
