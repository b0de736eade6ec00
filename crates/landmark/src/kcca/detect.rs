//! The constrained detection of paper 001 §6: candidates are taken in increasing distance of
//! their local descriptor from the regressed one, and the first that satisfies the geodesic,
//! descriptor-vector and symmetry constraints of Eq. (13) is the landmark.

/// The thresholds and weights of Eq. (13)–(14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constraints {
    /// `ε_geo`, on the weighted squared geodesic deviation (percent of the geodesic diameter).
    pub geo: f64,
    /// `ε_vec`, on the weighted squared deviation of the descriptor differences.
    pub vec: f64,
    /// `ε_sym`, on the squared deviation of the distance to the mirror landmark (percent).
    pub sym: f64,
    /// When no candidate satisfies them, the thresholds are multiplied by this factor…
    pub relax: f64,
    /// …at most this many times (then the nearest descriptor is taken).
    pub max_relax: usize,
}

/// A relation of the landmark sought to one landmark already found (Eq. (7)–(8)).
pub struct Relation<'a> {
    /// Weight `w` in Eq. (14) (renormalised over the relations present).
    pub weight: f64,
    /// The regressed geodesic distance between the two (percent of the diameter).
    pub geodesic: f64,
    /// The regressed descriptor difference `p_i − p_j`.
    pub difference: &'a [f64],
    /// The found landmark's own descriptor `p(x_j)`.
    pub found: &'a [f64],
    /// Geodesic distance from the found landmark to every vertex (percent of the diameter).
    pub field: &'a [f64],
}

/// The symmetry term: the regressed distance `u_i` to the mirror landmark, and the field of
/// distances from where the mirror was found.
pub struct Symmetry<'a> {
    /// The regressed `u_i` (percent of the diameter).
    pub distance: f64,
    /// Distances from the mirror landmark to every vertex (percent).
    pub field: &'a [f64],
}

/// What a search found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Found {
    /// The vertex.
    pub vertex: u32,
    /// `|p̂ − p(x)|²`.
    pub distance2: f64,
    /// How many times the thresholds were relaxed (`max_relax + 1`: none held).
    pub relaxations: usize,
}

/// Squared Euclidean distance.
pub fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The candidates in increasing `|p̂ − p(x)|²` (ties to the lower vertex).
pub fn by_descriptor<'a>(
    candidates: &[u32],
    p_hat: &[f64],
    desc: &dyn Fn(u32) -> &'a [f64],
) -> Vec<(u32, f64)> {
    let mut c: Vec<(u32, f64)> = candidates
        .iter()
        .map(|&v| (v, dist2(p_hat, desc(v))))
        .collect();
    c.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    c
}

/// The three deviations of Eq. (13) at vertex `v` with descriptor `p`: weighted geodesic,
/// weighted descriptor-vector and symmetry (0 where the term is absent).
fn deviations(
    v: u32,
    p: &[f64],
    relations: &[Relation<'_>],
    symmetry: Option<&Symmetry<'_>>,
) -> [f64; 3] {
    let mut out = [0.0; 3];
    let wsum: f64 = relations.iter().map(|r| r.weight).sum();
    if wsum > 0.0 {
        out[0] = relations
            .iter()
            .map(|r| r.weight * (r.geodesic - r.field[v as usize]).powi(2))
            .sum::<f64>()
            / wsum;
        out[1] = relations
            .iter()
            .map(|r| {
                let d: f64 = p
                    .iter()
                    .zip(r.found)
                    .zip(r.difference)
                    .map(|((a, b), e)| (a - b - e).powi(2))
                    .sum();
                r.weight * d
            })
            .sum::<f64>()
            / wsum;
    }
    if let Some(s) = symmetry {
        out[2] = (s.distance - s.field[v as usize]).powi(2);
    }
    out
}

/// Whether vertex `v` with descriptor `p` satisfies the constraints at threshold `scale`.
fn satisfies(
    v: u32,
    p: &[f64],
    relations: &[Relation<'_>],
    symmetry: Option<&Symmetry<'_>>,
    c: &Constraints,
    scale: f64,
) -> bool {
    let d = deviations(v, p, relations, symmetry);
    d[0] <= c.geo * scale && d[1] <= c.vec * scale && d[2] <= c.sym * scale
}

/// Beyond the paper: the constraints as soft terms. The candidate minimising
/// `|p̂ − p(x)|²/(2s²) + dev_geo/ε_geo + dev_vec/ε_vec + dev_sym/ε_sym` (`s`: the landmark's
/// training spread of descriptors), instead of the first that satisfies hard thresholds; its
/// `relaxations` are those the hard search would have needed to accept it.
pub fn search_cost<'a>(
    ranked: &[(u32, f64)],
    desc: &dyn Fn(u32) -> &'a [f64],
    relations: &[Relation<'_>],
    symmetry: Option<&Symmetry<'_>>,
    c: &Constraints,
    spread: f64,
) -> Option<Found> {
    let s2 = 2.0 * spread * spread;
    let mut best: Option<(f64, Found)> = None;
    for &(v, d2) in ranked {
        let d = deviations(v, desc(v), relations, symmetry);
        let cost = d2 / s2 + d[0] / c.geo + d[1] / c.vec + d[2] / c.sym;
        if best.as_ref().is_none_or(|b| cost < b.0 || b.0.is_nan()) {
            let ratio = (d[0] / c.geo).max(d[1] / c.vec).max(d[2] / c.sym);
            let relaxations = relaxations_for(ratio, c);
            best = Some((
                cost,
                Found {
                    vertex: v,
                    distance2: d2,
                    relaxations,
                },
            ));
        }
    }
    best.map(|b| b.1)
}

/// How many ×`relax` relaxations a deviation of `ratio` times its threshold needs
/// (`max_relax + 1`: more than allowed).
pub fn relaxations_for(ratio: f64, c: &Constraints) -> usize {
    let mut relaxations = 0;
    let mut scale = 1.0;
    while (ratio > scale || ratio.is_nan()) && relaxations <= c.max_relax {
        scale *= c.relax;
        relaxations += 1;
    }
    relaxations
}

/// Eq. (13): the first of the candidates (in increasing descriptor distance) that satisfies
/// the relations and the symmetry term, relaxing the thresholds when none does.
pub fn search<'a>(
    ranked: &[(u32, f64)],
    desc: &dyn Fn(u32) -> &'a [f64],
    relations: &[Relation<'_>],
    symmetry: Option<&Symmetry<'_>>,
    c: &Constraints,
) -> Option<Found> {
    let first = *ranked.first()?;
    if relations.is_empty() && symmetry.is_none() {
        return Some(Found {
            vertex: first.0,
            distance2: first.1,
            relaxations: 0,
        });
    }
    let mut scale = 1.0;
    for r in 0..=c.max_relax {
        if let Some(&(v, d)) = ranked
            .iter()
            .find(|(v, _)| satisfies(*v, desc(*v), relations, symmetry, c, scale))
        {
            return Some(Found {
                vertex: v,
                distance2: d,
                relaxations: r,
            });
        }
        scale *= c.relax;
    }
    Some(Found {
        vertex: first.0,
        distance2: first.1,
        relaxations: c.max_relax + 1,
    })
}

/// The first landmark pair of a sequence, by the symmetry term alone (paper 001 §6,
/// "Detecting the first landmark"): among the `top` best left candidates (the paper shows 30
/// to the user), the first with a right candidate at the regressed mirror distance `u`; the
/// right one is the first such in its own ranking. `field` gives the distance field from a
/// vertex. Fully automatic: the sides are the candidates' own (the caller gives left
/// candidates from the left side of the body frame and segments only).
#[allow(clippy::too_many_arguments)]
pub fn search_first_pair(
    left: &[(u32, f64)],
    right: &[(u32, f64)],
    u: f64,
    top: usize,
    field: &mut dyn FnMut(u32) -> Vec<f64>,
    c: &Constraints,
    use_symmetry: bool,
) -> Option<(Found, Found)> {
    let (l0, r0) = (*left.first()?, *right.first()?);
    let plain = |x: (u32, f64), relax| Found {
        vertex: x.0,
        distance2: x.1,
        relaxations: relax,
    };
    if !use_symmetry {
        return Some((plain(l0, 0), plain(r0, 0)));
    }
    let fields: Vec<(u32, f64, Vec<f64>)> = left
        .iter()
        .take(top.max(1))
        .map(|&(v, d)| (v, d, field(v)))
        .collect();
    let mut scale = 1.0;
    for relax in 0..=c.max_relax {
        for (v, d, f) in &fields {
            if let Some(&r) = right
                .iter()
                .find(|(w, _)| (u - f[*w as usize]).powi(2) <= c.sym * scale)
            {
                return Some((plain((*v, *d), relax), plain(r, relax)));
            }
        }
        scale *= c.relax;
    }
    Some((plain(l0, c.max_relax + 1), plain(r0, c.max_relax + 1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const C: Constraints = Constraints {
        geo: 7.0,
        vec: 0.09,
        sym: 7.0,
        relax: 4.0,
        max_relax: 2,
    };

    /// Five vertices on a line, 10 % of the diameter apart, with 1-d descriptors.
    fn toy() -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let desc = vec![vec![0.0], vec![0.5], vec![0.52], vec![0.9], vec![0.51]];
        let fields = (0..5)
            .map(|i| (0..5).map(|j| 10.0 * (i as f64 - j as f64).abs()).collect())
            .collect();
        (desc, fields)
    }

    #[test]
    fn the_geodesic_constraint_changes_the_result() {
        let (desc, fields) = toy();
        let d = |v: u32| desc[v as usize].as_slice();
        let ranked = by_descriptor(&[1, 2, 3, 4], &[0.5], &d);
        assert_eq!(ranked[0].0, 1);
        // Without relations the nearest descriptor (vertex 1) wins.
        assert_eq!(search(&ranked, &d, &[], None, &C).unwrap().vertex, 1);
        // A found landmark at vertex 0 and a regressed distance of 20 %: vertex 2.
        let diff = [0.52];
        let rel = Relation {
            weight: 1.0,
            geodesic: 20.0,
            difference: &diff,
            found: &desc[0],
            field: &fields[0],
        };
        let f = search(&ranked, &d, &[rel], None, &C).unwrap();
        assert_eq!((f.vertex, f.relaxations), (2, 0));
    }

    #[test]
    fn the_vector_constraint_changes_the_result() {
        let (desc, _) = toy();
        let d = |v: u32| desc[v as usize].as_slice();
        // A flat distance field switches the geodesic term off; the descriptor difference
        // from the found landmark (vertex 0) must be 0.9: only vertex 3 passes.
        let flat = vec![10.0; 5];
        let diff = [0.9];
        let rel = Relation {
            weight: 1.0,
            geodesic: 10.0,
            difference: &diff,
            found: &desc[0],
            field: &flat,
        };
        let ranked = by_descriptor(&[1, 2, 3, 4], &[0.5], &d);
        assert_eq!(search(&ranked, &d, &[], None, &C).unwrap().vertex, 1);
        assert_eq!(search(&ranked, &d, &[rel], None, &C).unwrap().vertex, 3);
        assert_eq!(relaxations_for(0.5, &C), 0);
        assert_eq!(relaxations_for(3.0, &C), 1);
        assert_eq!(relaxations_for(1e9, &C), 3);
    }

    #[test]
    fn the_symmetry_constraint_changes_the_result() {
        let (desc, fields) = toy();
        let d = |v: u32| desc[v as usize].as_slice();
        let ranked = by_descriptor(&[1, 2, 3, 4], &[0.5], &d);
        // The mirror was found at vertex 0 and the regressed mirror distance is 40 %.
        let s = Symmetry {
            distance: 40.0,
            field: &fields[0],
        };
        assert_eq!(search(&ranked, &d, &[], Some(&s), &C).unwrap().vertex, 4);
        // The first pair by symmetry alone: left candidates 1 (best) and 2, right candidates
        // 4 (best) and 3; u = 20 % pairs 1 with 3, not with its nearest descriptor 4.
        let left = by_descriptor(&[1, 2], &[0.5], &d);
        let right = by_descriptor(&[3, 4], &[0.5], &d);
        assert_eq!(right[0].0, 4);
        let mut field = |v: u32| fields[v as usize].clone();
        let (l, r) = search_first_pair(&left, &right, 20.0, 30, &mut field, &C, true).unwrap();
        assert_eq!((l.vertex, r.vertex), (1, 3));
        // Without the symmetry term the two nearest descriptors are taken.
        let (l, r) = search_first_pair(&left, &right, 20.0, 30, &mut field, &C, false).unwrap();
        assert_eq!((l.vertex, r.vertex), (1, 4));
    }

    #[test]
    fn the_soft_search_trades_descriptor_distance_against_the_constraints() {
        let (desc, fields) = toy();
        let d = |v: u32| desc[v as usize].as_slice();
        let ranked = by_descriptor(&[1, 2, 3, 4], &[0.5], &d);
        let diff = [0.5];
        let rel = Relation {
            weight: 1.0,
            geodesic: 20.0,
            difference: &diff,
            found: &desc[0],
            field: &fields[0],
        };
        // Vertex 2 is at the regressed distance (20 %) and a descriptor 0.02 off: it wins
        // over the nearest descriptor (vertex 1, 10 % off in distance).
        let f = search_cost(&ranked, &d, &[rel], None, &C, 0.1).unwrap();
        assert_eq!((f.vertex, f.relaxations), (2, 0));
        // With a tiny descriptor spread the descriptor dominates: vertex 1.
        let rel = Relation {
            weight: 1.0,
            geodesic: 20.0,
            difference: &diff,
            found: &desc[0],
            field: &fields[0],
        };
        let f = search_cost(&ranked, &d, &[rel], None, &C, 0.001).unwrap();
        assert_eq!(f.vertex, 1);
        assert!(f.relaxations >= 2, "{f:?}");
    }

    #[test]
    fn thresholds_relax_when_nothing_satisfies_them() {
        let (desc, fields) = toy();
        let d = |v: u32| desc[v as usize].as_slice();
        let ranked = by_descriptor(&[1, 2], &[0.5], &d);
        let diff = [0.5];
        // Regressed distance 14 %: vertex 1 deviates 4 (16 > 7) and vertex 2 by 6: relaxed
        // once (16 ≤ 28) vertex 1 passes.
        let rel = Relation {
            weight: 1.0,
            geodesic: 14.0,
            difference: &diff,
            found: &desc[0],
            field: &fields[0],
        };
        let f = search(&ranked, &d, &[rel], None, &C).unwrap();
        assert_eq!((f.vertex, f.relaxations), (1, 1));
    }
}
