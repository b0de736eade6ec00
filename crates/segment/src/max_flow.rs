//! Maximum flow / minimum s–t cut on a small directed graph with real capacities.
//!
//! Implements Dinic (1970), "Algorithm for solution of a problem of maximum flow in networks
//! with power estimation": breadth-first level graphs and blocking flows by depth-first search
//! with current-arc pointers, `O(V²E)`. Used by [`crate::alpha_expansion`] on the working mesh
//! (a few thousand nodes), where it takes milliseconds.

/// A flow network under construction. Nodes are `0..n`; the source and sink are given to
/// [`FlowGraph::max_flow`].
#[derive(Debug, Clone)]
pub struct FlowGraph {
    head: Vec<u32>,
    /// Arc list: (to, next arc of the same tail, residual capacity).
    to: Vec<u32>,
    next: Vec<u32>,
    cap: Vec<f64>,
}

const NONE: u32 = u32::MAX;

impl FlowGraph {
    /// An empty network on `n` nodes.
    pub fn new(n: usize) -> FlowGraph {
        FlowGraph {
            head: vec![NONE; n],
            to: Vec::new(),
            next: Vec::new(),
            cap: Vec::new(),
        }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.head.len()
    }

    fn push_arc(&mut self, a: usize, b: usize, c: f64) {
        self.to.push(b as u32);
        self.next.push(self.head[a]);
        self.cap.push(c);
        self.head[a] = (self.to.len() - 1) as u32;
    }

    /// Add arcs `a → b` with capacity `forward` and `b → a` with capacity `backward`
    /// (non-negative; negative values are treated as zero).
    ///
    /// # Panics
    /// If `a` or `b` is not a node.
    pub fn add_edge(&mut self, a: usize, b: usize, forward: f64, backward: f64) {
        assert!(
            a < self.head.len() && b < self.head.len(),
            "node out of range"
        );
        self.push_arc(a, b, forward.max(0.0));
        self.push_arc(b, a, backward.max(0.0));
    }

    /// Push the maximum flow from `s` to `t`; returns its value and, for every node, whether
    /// it is on the source side of a minimum cut (reachable from `s` in the residual graph).
    ///
    /// # Panics
    /// If `s` or `t` is not a node, or `s == t`.
    pub fn max_flow(&mut self, s: usize, t: usize) -> (f64, Vec<bool>) {
        let n = self.head.len();
        assert!(s < n && t < n && s != t, "bad terminals");
        let total_cap: f64 = self.cap.iter().sum();
        let eps = 1e-12 * total_cap.max(1e-300);
        let mut flow = 0.0;
        let mut level = vec![-1i32; n];
        let mut it = vec![NONE; n];
        let mut queue = Vec::with_capacity(n);
        loop {
            // Level graph.
            level.iter_mut().for_each(|l| *l = -1);
            level[s] = 0;
            queue.clear();
            queue.push(s as u32);
            let mut qi = 0;
            while qi < queue.len() {
                let v = queue[qi] as usize;
                qi += 1;
                let mut e = self.head[v];
                while e != NONE {
                    let w = self.to[e as usize] as usize;
                    if self.cap[e as usize] > eps && level[w] < 0 {
                        level[w] = level[v] + 1;
                        queue.push(w as u32);
                    }
                    e = self.next[e as usize];
                }
            }
            if level[t] < 0 {
                break;
            }
            it.copy_from_slice(&self.head);
            // Blocking flow by iterative DFS.
            loop {
                let pushed = self.augment(s, t, &level, &mut it, eps);
                if pushed <= 0.0 {
                    break;
                }
                flow += pushed;
            }
        }
        let side: Vec<bool> = level.iter().map(|&l| l >= 0).collect();
        (flow, side)
    }

    /// One augmenting path in the level graph (iterative DFS with current arcs).
    fn augment(&mut self, s: usize, t: usize, level: &[i32], it: &mut [u32], eps: f64) -> f64 {
        let mut path: Vec<u32> = Vec::new(); // arcs
        let mut v = s;
        loop {
            if v == t {
                let mut f = f64::INFINITY;
                for &e in &path {
                    f = f.min(self.cap[e as usize]);
                }
                for &e in &path {
                    self.cap[e as usize] -= f;
                    self.cap[(e ^ 1) as usize] += f;
                }
                return f;
            }
            let mut advanced = false;
            while it[v] != NONE {
                let e = it[v] as usize;
                let w = self.to[e] as usize;
                if self.cap[e] > eps && level[w] == level[v] + 1 {
                    path.push(e as u32);
                    v = w;
                    advanced = true;
                    break;
                }
                it[v] = self.next[e];
            }
            if !advanced {
                // Dead end: retreat and skip the arc that led here.
                match path.pop() {
                    None => return 0.0,
                    Some(e) => {
                        let tail = self.to[(e ^ 1) as usize] as usize;
                        it[tail] = self.next[e as usize];
                        v = tail;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn matches_brute_force_min_cut() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..40 {
            let n = 7;
            let mut caps = vec![vec![0.0f64; n]; n];
            for (a, row) in caps.iter_mut().enumerate() {
                for (b, c) in row.iter_mut().enumerate() {
                    if a != b && rng.random::<f64>() < 0.5 {
                        *c = rng.random_range(0.0..3.0);
                    }
                }
            }
            let mut g = FlowGraph::new(n);
            for a in 0..n {
                for b in a + 1..n {
                    g.add_edge(a, b, caps[a][b], caps[b][a]);
                }
            }
            let (s, t) = (0, n - 1);
            let (flow, side) = g.max_flow(s, t);
            // Brute-force minimum cut over all subsets containing s and not t.
            let mut best = f64::INFINITY;
            for mask in 0u32..(1 << n) {
                if mask & 1 == 0 || mask & (1 << t) != 0 {
                    continue;
                }
                let mut c = 0.0;
                for a in 0..n {
                    for b in 0..n {
                        if mask & (1 << a) != 0 && mask & (1 << b) == 0 {
                            c += caps[a][b];
                        }
                    }
                }
                best = best.min(c);
            }
            assert!((flow - best).abs() < 1e-9, "{flow} vs {best}");
            // The returned side is a minimum cut.
            let mut c = 0.0;
            for a in 0..n {
                for b in 0..n {
                    if side[a] && !side[b] {
                        c += caps[a][b];
                    }
                }
            }
            assert!((c - best).abs() < 1e-9);
            assert!(side[s] && !side[t]);
        }
    }
}
