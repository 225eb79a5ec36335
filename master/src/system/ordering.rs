//! The feedthrough ordering of a resolved system ([`Ordering`]): the
//! propagation order of direct feedthrough, its algebraic loops, which units
//! are read once after their inputs, the Gauss-Seidel order, and the
//! propagation's levels (units that can be propagated concurrently).
//!
//! Must never: fail (every scenario has an order; a cycle is broken
//! deterministically), or touch an FMU.

use super::{Ordering, UnitPlan};

impl Ordering {
    /// The unit order for `units` (connections and feedthrough resolved).
    pub(super) fn plan(units: &[UnitPlan]) -> Ordering {
        let n = units.len();
        // Feedthrough edges: src -> dst when the source output feeds through from the source's inputs.
        let mut ft_edges = Vec::new();
        let mut all_edges = Vec::new();
        for (d, p) in units.iter().enumerate() {
            for i in &p.inputs {
                all_edges.push((i.src_unit, d));
                if units[i.src_unit].output_feedthrough[i.src_out] {
                    ft_edges.push((i.src_unit, d));
                }
            }
        }
        let (order_ft, has_loops) = order(n, &ft_edges, |_| false);
        // Without algebraic loops, a unit with inputs and feedthrough whose every
        // connected output feeds through is read after its inputs are set, before
        // any unit that uses those outputs (the order follows the feedthrough
        // edges): reading it before as well would cost a film unit a second
        // evaluation per step, with the old inputs. A unit with a connected state
        // output (the crank train's kinematics) must be read first.
        let read_after_inputs: Vec<bool> = (0..n)
            .map(|u| {
                let p = &units[u];
                !has_loops
                    && p.has_feedthrough()
                    && !p.inputs.is_empty()
                    && units.iter().all(|d| {
                        d.inputs
                            .iter()
                            .all(|i| i.src_unit != u || p.output_feedthrough[i.src_out])
                    })
            })
            .collect();
        let propagation: Vec<usize> = order_ft
            .into_iter()
            .filter(|&u| !units[u].inputs.is_empty())
            .collect();
        let (gauss_seidel, _) = order(n, &all_edges, |u| !units[u].has_feedthrough());
        // A unit's outputs change in the propagation only when it is read again there.
        let rereads = |u: usize| units[u].has_feedthrough() || units[u].reads_connected_input;
        let levels = levels(n, &propagation, &all_edges, rereads);
        Ordering {
            levels,
            propagation,
            has_loops,
            loops: cycles(n, &ft_edges),
            read_after_inputs,
            gauss_seidel,
        }
    }
}

/// Topological order of `n` nodes over `edges` (a -> b); when a cycle blocks,
/// take the remaining node preferred by `prefer` (then the lowest index).
/// Returns the order and whether a cycle was broken.
fn order(n: usize, edges: &[(usize, usize)], prefer: impl Fn(usize) -> bool) -> (Vec<usize>, bool) {
    let mut indeg = vec![0usize; n];
    for &(_, b) in edges {
        indeg[b] += 1;
    }
    let mut done = vec![false; n];
    let mut out = Vec::with_capacity(n);
    let mut cyclic = false;
    while out.len() < n {
        let next = (0..n)
            .find(|&i| !done[i] && indeg[i] == 0)
            .unwrap_or_else(|| {
                cyclic = true;
                (0..n)
                    .find(|&i| !done[i] && prefer(i))
                    .or_else(|| (0..n).find(|&i| !done[i]))
                    .unwrap_or(0)
            });
        done[next] = true;
        out.push(next);
        for &(a, b) in edges {
            if a == next && !done[b] {
                indeg[b] = indeg[b].saturating_sub(1);
            }
        }
    }
    (out, cyclic)
}

/// The propagation `order` in levels: a unit goes one level above every
/// earlier unit (in `order`) it conflicts with over `edges` (a -> b: b reads
/// an output of a): an earlier unit whose output it reads and that `rereads`
/// (its outputs change when the propagation reads it again), or an earlier
/// unit that reads one of its outputs when it itself `rereads`. Units of one
/// level thus neither read what another of them rewrites nor rewrite what
/// another reads, and running each level at once, level after level, gives
/// the values of the serial order. When a unit reads its own output every
/// unit gets a level of its own (the serial order: the concurrent
/// propagation lends each unit of a level its own outputs only). Each level
/// lists its units in `order`'s order.
fn levels(n: usize, order: &[usize], edges: &[(usize, usize)], rereads: impl Fn(usize) -> bool) -> Vec<Vec<usize>> {
    if order.iter().any(|&u| self_reading(edges, u)) {
        return order.iter().map(|&u| vec![u]).collect();
    }
    let mut pos = vec![usize::MAX; n];
    for (k, &u) in order.iter().enumerate() {
        pos[u] = k;
    }
    let mut level = vec![0usize; n];
    let mut out: Vec<Vec<usize>> = Vec::new();
    for (k, &u) in order.iter().enumerate() {
        let mut l = 0;
        for &(a, b) in edges {
            let other = if b == u && pos[a] < k && rereads(a) {
                a
            } else if a == u && pos[b] < k && rereads(u) {
                b
            } else {
                continue;
            };
            l = l.max(level[other] + 1);
        }
        level[u] = l;
        if out.len() <= l {
            out.resize(l + 1, Vec::new());
        }
        out[l].push(u);
    }
    out
}

/// Whether unit `u` reads one of its own outputs.
fn self_reading(edges: &[(usize, usize)], u: usize) -> bool {
    edges.iter().any(|&(a, b)| a == u && b == u)
}

/// The cycles of the graph of `n` nodes over `edges`: its strongly connected
/// components that contain a cycle (two or more nodes, or one with an edge to
/// itself), each in ascending node order, ordered by their first node.
fn cycles(n: usize, edges: &[(usize, usize)]) -> Vec<Vec<usize>> {
    // reach[a][b]: a path of one or more edges from a to b (transitive closure).
    let mut reach = vec![vec![false; n]; n];
    for &(a, b) in edges {
        reach[a][b] = true;
    }
    for k in 0..n {
        for a in 0..n {
            if reach[a][k] {
                for b in 0..n {
                    reach[a][b] |= reach[k][b];
                }
            }
        }
    }
    let mut seen = vec![false; n];
    let mut out = Vec::new();
    for a in 0..n {
        if seen[a] || !reach[a][a] {
            continue;
        }
        let c: Vec<usize> = (0..n).filter(|&b| b == a || (reach[a][b] && reach[b][a])).collect();
        for &b in &c {
            seen[b] = true;
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn order_breaks_cycles_deterministically() {
        // 0 -> 1 -> 2 -> 0 (a cycle) and 3 independent: the first free node is 3;
        // then the cycle is broken at the preferred node 1.
        let (o, cyclic) = super::order(4, &[(0, 1), (1, 2), (2, 0)], |u| u == 1);
        assert!(cyclic);
        assert_eq!(o, vec![3, 1, 2, 0]);
        let (o, cyclic) = super::order(3, &[(2, 1), (1, 0)], |_| false);
        assert!(!cyclic);
        assert_eq!(o, vec![2, 1, 0]);
    }

    #[test]
    fn levels_separate_readers_from_the_units_they_read() {
        // Hand-drawn: 0 is a motion unit (not re-read), 1 and 2 force units fed
        // by 0, 3 reads 1 (a film fed by a force unit), 0 reads 1, 2 and 3.
        // Order 1, 2, 3, 0: 1 and 2 share level 0; 3 reads 1 (re-read): level 1;
        // 0 reads 3: level 2.
        let edges = [(0, 1), (0, 2), (1, 3), (1, 0), (2, 0), (3, 0)];
        let rereads = |u: usize| u != 0;
        assert_eq!(super::levels(4, &[1, 2, 3, 0], &edges, rereads), vec![vec![1, 2], vec![3], vec![0]]);
        // A re-read unit is also kept above an earlier unit that reads it: 2
        // reads 1's output, 1 comes later and rewrites it.
        assert_eq!(super::levels(3, &[2, 1], &[(1, 2)], |_| true), vec![vec![2], vec![1]]);
        // ... but not when 1 is not re-read (its outputs stay as they are).
        assert_eq!(super::levels(3, &[2, 1], &[(1, 2)], |u| u != 1), vec![vec![2, 1]]);
        // A unit reading its own output: every unit alone, in order.
        assert_eq!(super::levels(3, &[0, 1, 2], &[(1, 1)], |_| true), vec![vec![0], vec![1], vec![2]]);
    }

    #[test]
    fn cycles_are_the_strongly_connected_parts_with_a_loop() {
        // 0 <-> 1, 1 -> 2 (not in a loop), 3 -> 3 (a unit feeding itself), 4 -> 5 -> 6 -> 4.
        let edges = [(0, 1), (1, 0), (1, 2), (3, 3), (4, 5), (5, 6), (6, 4)];
        assert_eq!(super::cycles(7, &edges), vec![vec![0, 1], vec![3], vec![4, 5, 6]]);
        assert!(super::cycles(3, &[(0, 1), (1, 2)]).is_empty());
    }
}
