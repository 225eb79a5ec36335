//! Node values of a uniform table, computed the first time a chunk of them is read.
//!
//! What it is for: the spline tables of [`crate::greenwood_tripp`] (`F_n` by
//! quadrature, 22k instructions a node) and of [`crate::reynolds`] (the rupture
//! angle by Brent's method) were built whole at their first use, although a run
//! reads only the part of their range its films and squeeze numbers reach.
//! [`LazyGrid`] computes node `i` as `node(i)` for the chunk of [`LazyGrid::CHUNK`]
//! nodes holding it, once, when that chunk is first read. Each node is the same
//! pure function of its index as in a whole build, so every value read, and
//! every interpolation made from them, is bit for bit what the whole build gives
//! (tested); only the cost moves, and shrinks to the chunks used.
//!
//! Must never: return a value other than `node(i)`, or compute a chunk twice
//! (a `OnceLock` per chunk: threads that race on a chunk wait for one fill).

use std::sync::OnceLock;

/// `len` nodes of `N` values each, `node(i)` computed by chunk on first read.
pub struct LazyGrid<const N: usize> {
    len: usize,
    node: Box<dyn Fn(usize) -> [f64; N] + Send + Sync>,
    chunks: Box<[OnceLock<Box<[[f64; N]]>>]>,
}

impl<const N: usize> LazyGrid<N> {
    /// Nodes per chunk (the cost of a chunk's fill: 32 node evaluations).
    pub const CHUNK: usize = 32;

    /// A grid of `len` nodes whose node `i` is `node(i)` (nothing computed yet).
    pub fn new(len: usize, node: impl Fn(usize) -> [f64; N] + Send + Sync + 'static) -> Self {
        let chunks = (0..len.div_ceil(Self::CHUNK)).map(|_| OnceLock::new()).collect();
        LazyGrid { len, node: Box::new(node), chunks }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the grid has no node.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The values of node `i < len` (filling its chunk if this is its first read).
    #[inline]
    pub fn get(&self, i: usize) -> [f64; N] {
        let c = i / Self::CHUNK;
        let chunk = match self.chunks[c].get() {
            Some(v) => v,
            None => self.fill(c),
        };
        chunk[i - c * Self::CHUNK]
    }

    /// The values of nodes `i` and `i + 1` (`i + 1 < len`), the two ends of a
    /// spline cell: one chunk read when both lie in it (31 cells of 32), the
    /// same values as two [`Self::get`].
    #[inline]
    pub fn get_pair(&self, i: usize) -> ([f64; N], [f64; N]) {
        let c = i / Self::CHUNK;
        let off = i - c * Self::CHUNK;
        if off + 1 < Self::CHUNK {
            let chunk = match self.chunks[c].get() {
                Some(v) => v,
                None => self.fill(c),
            };
            if let [a, b, ..] = chunk[off..] {
                return (a, b);
            }
        }
        (self.get(i), self.get(i + 1))
    }

    /// Chunk `c` computed (out of line: the hot path only reads).
    #[cold]
    #[inline(never)]
    fn fill(&self, c: usize) -> &[[f64; N]] {
        self.chunks[c].get_or_init(|| {
            let lo = c * Self::CHUNK;
            let hi = (lo + Self::CHUNK).min(self.len);
            (lo..hi).map(|i| (self.node)(i)).collect()
        })
    }

    /// Every chunk computed (for timing the whole build, and for tests).
    pub fn fill_all(&self) {
        for c in 0..self.chunks.len() {
            if self.chunks[c].get().is_none() {
                self.fill(c);
            }
        }
    }

    /// How many chunks have been computed (of `len / CHUNK` rounded up).
    pub fn chunks_filled(&self) -> usize {
        self.chunks.iter().filter(|c| c.get().is_some()).count()
    }
}

impl<const N: usize> std::fmt::Debug for LazyGrid<N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LazyGrid {{ nodes: {}, chunks filled: {} of {} }}", self.len, self.chunks_filled(), self.chunks.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Arc;

    #[test]
    fn every_node_is_its_function_and_each_chunk_is_computed_once() {
        // Reference: the node function itself, called directly (independent of the grid's indexing).
        let f = |i: usize| [(i as f64 * 0.37).sin(), i as f64 * i as f64];
        let calls = Arc::new(AtomicUsize::new(0));
        let counter = calls.clone();
        let g = LazyGrid::new(100, move |i| {
            counter.fetch_add(1, Ordering::Relaxed);
            f(i)
        });
        assert_eq!(g.chunks_filled(), 0);
        // Read out of order, across chunk ends, twice.
        let order: Vec<usize> = (0..100).rev().chain([31, 32, 63, 64, 0, 99]).collect();
        for &i in &order {
            assert_eq!(g.get(i).map(f64::to_bits), f(i).map(f64::to_bits), "node {i}");
        }
        // 100 nodes in chunks of 32: 4 chunks (the last one of 4 nodes), each computed once.
        assert_eq!(g.chunks_filled(), 4);
        assert_eq!(calls.load(Ordering::Relaxed), 100);
        g.fill_all();
        assert_eq!(calls.load(Ordering::Relaxed), 100);
        // Pairs of neighbours, inside a chunk and across its end (31/32, 63/64), and the last cell.
        for i in [0, 30, 31, 32, 63, 64, 97, 98] {
            let (a, b) = g.get_pair(i);
            assert_eq!((a.map(f64::to_bits), b.map(f64::to_bits)), (f(i).map(f64::to_bits), f(i + 1).map(f64::to_bits)), "cell {i}");
        }
    }

    #[test]
    fn a_read_fills_only_the_chunk_it_needs() {
        let g = LazyGrid::new(320, |i| [i as f64]);
        assert_eq!(g.get(200), [200.0]);
        assert_eq!(g.chunks_filled(), 1);
        assert_eq!(g.get(223), [223.0]);
        assert_eq!(g.chunks_filled(), 1, "node 223 lies in node 200's chunk (192..224)");
        assert_eq!(g.get(224), [224.0]);
        assert_eq!(g.chunks_filled(), 2);
    }
}
