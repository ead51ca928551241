//! Priority queue entries of the subdivisions: ordered by priority, ties going to the
//! older node, so `BinaryHeap` pops in the same order on every run.

use std::cmp::Ordering;

/// An `item` for leaf `node` with its priority.
#[derive(Clone, Copy, Debug)]
pub struct Ranked<T> {
    pub priority: f64,
    pub node: usize,
    pub item: T,
}

impl<T> PartialEq for Ranked<T> {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl<T> Eq for Ranked<T> {}
impl<T> PartialOrd for Ranked<T> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl<T> Ord for Ranked<T> {
    fn cmp(&self, other: &Self) -> Ordering {
        self.priority.total_cmp(&other.priority).then(other.node.cmp(&self.node))
    }
}
