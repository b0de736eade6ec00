//! Multi-label MRF energy minimisation by α-expansion graph cuts.
//!
//! Minimises $E(l) = \sum_v D_v(l_v) + \sum_{(u,v)} w_{uv}\, V(l_u, l_v)$ for a metric label
//! cost `V` (zero on the diagonal, symmetric, triangle inequality), following Boykov, Veksler &
//! Zabih (2001), "Fast approximate energy minimization via graph cuts", §4 (expansion moves,
//! within a factor `2·max V / min V` of the optimum), with the binary-move graph of Kolmogorov
//! & Zabih (2004), "What energy functions can be minimized via graph cuts?", Theorem 4.1:
//! $E(x_u,x_v) = A + (C-A)x_u + (D-C)x_v + (B+C-A-D)(1-x_u)x_v$.
//! Deviations from the papers: none (cycles over labels in index order until no move lowers
//! the energy).

use crate::max_flow::FlowGraph;

/// A labelling problem on a graph of `n` nodes.
#[derive(Debug, Clone, Copy)]
pub struct MrfProblem<'a> {
    /// Number of labels `L`.
    pub labels: usize,
    /// `n × L` data costs, row-major (`unary[v·L + l]`).
    pub unary: &'a [f64],
    /// Undirected edges `(u, v, w_uv)` with `w_uv ≥ 0`.
    pub edges: &'a [(u32, u32, f64)],
    /// `L × L` label cost `V`, row-major; must be a metric.
    pub label_cost: &'a [f64],
}

impl MrfProblem<'_> {
    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.unary.len() / self.labels.max(1)
    }

    /// The energy of a labelling.
    ///
    /// # Panics
    /// If `labels` is shorter than the node count or holds a label `≥ L`.
    pub fn energy(&self, labels: &[usize]) -> f64 {
        let l = self.labels;
        let mut e: f64 = labels
            .iter()
            .enumerate()
            .map(|(v, &x)| self.unary[v * l + x])
            .sum();
        for &(a, b, w) in self.edges {
            e += w * self.label_cost[labels[a as usize] * l + labels[b as usize]];
        }
        e
    }
}

/// Run α-expansion from `init` for at most `max_cycles` passes over the labels; returns the
/// labelling and its energy. The energy never increases.
///
/// # Panics
/// If the sizes of `problem` and `init` disagree or `init` holds a label `≥ L`.
pub fn alpha_expansion(
    problem: &MrfProblem,
    init: &[usize],
    max_cycles: usize,
) -> (Vec<usize>, f64) {
    let n = problem.node_count();
    let nl = problem.labels;
    assert_eq!(init.len(), n, "initial labelling size");
    assert!(init.iter().all(|&x| x < nl), "initial label out of range");
    assert_eq!(problem.label_cost.len(), nl * nl, "label cost size");
    let mut labels = init.to_vec();
    let mut energy = problem.energy(&labels);
    let v = |a: usize, b: usize| problem.label_cost[a * nl + b];
    for _ in 0..max_cycles {
        let mut improved = false;
        for alpha in 0..nl {
            // x_v = 1: take alpha; x_v = 0: keep. Nodes already at alpha stay (x fixed to 0).
            let s = n;
            let t = n + 1;
            let mut g = FlowGraph::new(n + 2);
            let mut cost0 = vec![0.0f64; n];
            let mut cost1 = vec![0.0f64; n];
            for i in 0..n {
                cost0[i] = problem.unary[i * nl + labels[i]];
                cost1[i] = if labels[i] == alpha {
                    cost0[i]
                } else {
                    problem.unary[i * nl + alpha]
                };
            }
            for &(a, b, w) in problem.edges {
                let (a, b) = (a as usize, b as usize);
                let (la, lb) = (labels[a], labels[b]);
                let fa = la == alpha;
                let fb = lb == alpha;
                match (fa, fb) {
                    (true, true) => {}
                    (true, false) => {
                        // a is alpha: cost on b only.
                        cost0[b] += w * v(alpha, lb);
                    }
                    (false, true) => {
                        cost0[a] += w * v(la, alpha);
                    }
                    (false, false) => {
                        let ea = w * v(la, lb); // A = E(0,0)
                        let eb = w * v(la, alpha); // B = E(0,1)
                        let ec = w * v(alpha, lb); // C = E(1,0)
                        let ed = 0.0; // D = E(1,1)
                        cost0[a] += ea;
                        cost1[a] += ec;
                        cost1[b] += ed - ec;
                        let pair = eb + ec - ea - ed;
                        // (1 - x_a) x_b: arc a → b, cut when a keeps (source) and b takes alpha.
                        g.add_edge(a, b, pair.max(0.0), 0.0);
                    }
                }
            }
            for i in 0..n {
                if labels[i] == alpha {
                    // Already alpha: its edges became data costs of its neighbours, and either
                    // side of the cut gives it alpha.
                    continue;
                }
                let d = cost1[i] - cost0[i];
                if d > 0.0 {
                    g.add_edge(s, i, d, 0.0);
                } else {
                    g.add_edge(i, t, -d, 0.0);
                }
            }
            let (_, source_side) = g.max_flow(s, t);
            let mut proposal = labels.clone();
            for i in 0..n {
                if !source_side[i] {
                    proposal[i] = alpha;
                }
            }
            let e = problem.energy(&proposal);
            if e < energy - 1e-12 * energy.abs().max(1.0) {
                labels = proposal;
                energy = e;
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    (labels, energy)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    type Problem = (Vec<f64>, Vec<(u32, u32, f64)>, Vec<f64>);

    fn random_problem(rng: &mut ChaCha8Rng, n: usize, nl: usize) -> Problem {
        let unary: Vec<f64> = (0..n * nl).map(|_| rng.random_range(0.0..4.0)).collect();
        let mut edges = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                if rng.random::<f64>() < 0.4 {
                    edges.push((a as u32, b as u32, rng.random_range(0.0..2.0)));
                }
            }
        }
        // A metric: off-diagonal costs in [1, 2].
        let mut cost = vec![0.0; nl * nl];
        for a in 0..nl {
            for b in a + 1..nl {
                let c = rng.random_range(1.0..2.0);
                cost[a * nl + b] = c;
                cost[b * nl + a] = c;
            }
        }
        (unary, edges, cost)
    }

    fn brute_force(p: &MrfProblem) -> f64 {
        let n = p.node_count();
        let total = p.labels.pow(n as u32);
        let mut best = f64::INFINITY;
        let mut lab = vec![0usize; n];
        for code in 0..total {
            let mut c = code;
            for x in lab.iter_mut() {
                *x = c % p.labels;
                c /= p.labels;
            }
            best = best.min(p.energy(&lab));
        }
        best
    }

    #[test]
    fn binary_problems_are_solved_exactly() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..30 {
            let (u, e, c) = random_problem(&mut rng, 9, 2);
            let p = MrfProblem {
                labels: 2,
                unary: &u,
                edges: &e,
                label_cost: &c,
            };
            let init = vec![0; 9];
            let (lab, en) = alpha_expansion(&p, &init, 10);
            assert!((en - p.energy(&lab)).abs() < 1e-9);
            assert!((en - brute_force(&p)).abs() < 1e-9, "{en}");
        }
    }

    #[test]
    fn multi_label_within_the_bound_and_never_worse() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for _ in 0..20 {
            let (u, e, c) = random_problem(&mut rng, 7, 3);
            let p = MrfProblem {
                labels: 3,
                unary: &u,
                edges: &e,
                label_cost: &c,
            };
            let init: Vec<usize> = (0..7).map(|_| rng.random_range(0..3)).collect();
            let (lab, en) = alpha_expansion(&p, &init, 10);
            assert!(en <= p.energy(&init) + 1e-12);
            let opt = brute_force(&p);
            // Boykov et al.: E ≤ 2c·E*, c = max V / min V ≤ 2.
            assert!(en <= 4.0 * opt + 1e-9, "{en} vs {opt}");
            // A local minimum with respect to single-node changes, too.
            for v in 0..7 {
                for l in 0..3 {
                    let mut m = lab.clone();
                    m[v] = l;
                    assert!(p.energy(&m) >= en - 1e-9);
                }
            }
        }
    }
}
