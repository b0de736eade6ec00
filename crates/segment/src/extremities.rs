//! Geodesic extremities of a body — head, hands, feet — and the geodesic centre, from the
//! average geodesic distance (AGD).
//!
//! The AGD is approximated from farthest-point samples; extremities are the vertices that are
//! AGD maxima within a geodesic ball (Zhang, Kaick & Dyer 2005, "Spectral mesh segmentation via
//! k-way feature-point ... / AGD extremities"; Hilaga et al. 2001, "Topology matching for fully
//! automatic similarity estimation of 3D shapes", §3 for the integral geodesic function). The
//! five most prominent are typed intrinsically: the head has the smallest total geodesic
//! distance to the other four, the feet are the two farthest from the head, the hands the rest.

use crate::graph::MeshGraph;
#[cfg(test)]
use bodymark_mesh::DVec3;
use bodymark_mesh::Mesh;

/// Settings of [`find_extremities`]. `Default` gives the stated values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtremityOptions {
    /// Farthest-point samples for the AGD (default 16).
    pub samples: usize,
    /// Suppression radius as a fraction of the sampled geodesic diameter (default 0.18).
    pub radius: f64,
    /// Largest number of extremities kept (default 8).
    pub max_extremities: usize,
}

impl Default for ExtremityOptions {
    fn default() -> Self {
        ExtremityOptions {
            samples: 16,
            radius: 0.18,
            max_extremities: 8,
        }
    }
}

/// What [`find_extremities`] found.
#[derive(Debug, Clone)]
pub struct Extremities {
    /// Approximate average geodesic distance of every vertex (mesh units).
    pub agd: Vec<f64>,
    /// The vertex of smallest AGD (the geodesic centre).
    pub centre: u32,
    /// Geodesic diameter estimate (largest distance between samples).
    pub diameter: f64,
    /// AGD maxima in their geodesic balls, by decreasing AGD.
    pub candidates: Vec<u32>,
    /// Head tip, when five extremities were found.
    pub head: Option<u32>,
    /// Hand tips (0–2).
    pub hands: Vec<u32>,
    /// Foot tips (0–2).
    pub feet: Vec<u32>,
    /// Distance fields from `[head, hand, hand, foot, foot]` in this order (as many as found).
    pub fields: Vec<Vec<f64>>,
    /// Distance field from the centre.
    pub centre_field: Vec<f64>,
    /// Typing margins: (second-smallest − smallest total distance) / smallest for the head,
    /// and nearest foot / farthest hand distance from the head (> 1 when clear).
    pub margins: (f64, f64),
    /// Relative AGD prominence of the fifth extremity: `(agd − agd_min) / agd_min`; small
    /// on shapes without limbs.
    pub prominence: f64,
}

impl Extremities {
    /// The body scale used to normalise distances: the mean head–foot geodesic distance when
    /// known, otherwise half the diameter.
    pub fn scale(&self) -> f64 {
        if self.head.is_some() && self.feet.len() == 2 {
            let h = &self.fields[0];
            let s = 0.5 * (h[self.feet[0] as usize] + h[self.feet[1] as usize]);
            if s.is_finite() && s > 0.0 {
                return s;
            }
        }
        (0.5 * self.diameter).max(f64::MIN_POSITIVE)
    }
}

/// Find and type the extremities of a (connected) body mesh.
pub fn find_extremities(mesh: &Mesh, graph: &MeshGraph, opts: &ExtremityOptions) -> Extremities {
    let n = mesh.vertex_count();
    let centroid = mesh.surface_centroid();
    // Farthest-point samples, starting from the vertex farthest from the centroid.
    let start = (0..n)
        .max_by(|&a, &b| {
            let da = (mesh.positions[a] - centroid).length_squared();
            let db = (mesh.positions[b] - centroid).length_squared();
            da.total_cmp(&db).then(b.cmp(&a))
        })
        .unwrap_or(0);
    let mut samples = vec![start as u32];
    let mut fields: Vec<Vec<f64>> = vec![graph.dijkstra(&[(start as u32, 0.0)], f64::INFINITY)];
    let mut mind = fields[0].clone();
    while samples.len() < opts.samples.min(n) {
        let next = argmax_finite(&mind);
        if mind[next] <= 0.0 {
            break;
        }
        samples.push(next as u32);
        let f = graph.dijkstra(&[(next as u32, 0.0)], f64::INFINITY);
        for (m, &x) in mind.iter_mut().zip(&f) {
            *m = m.min(x);
        }
        fields.push(f);
    }
    let diameter = samples
        .iter()
        .flat_map(|&s| fields.iter().map(move |f| f[s as usize]))
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max);
    // Voronoi areas of the samples.
    let mut cell = vec![0.0; samples.len()];
    for v in 0..n {
        let (mut best, mut bd) = (0, f64::INFINITY);
        for (i, f) in fields.iter().enumerate() {
            if f[v] < bd {
                bd = f[v];
                best = i;
            }
        }
        cell[best] += graph.area[v];
    }
    let total: f64 = cell.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    let agd: Vec<f64> = (0..n)
        .map(|v| {
            let s: f64 = fields
                .iter()
                .zip(&cell)
                .map(|(f, a)| if f[v].is_finite() { f[v] * a } else { 0.0 })
                .sum();
            s / total
        })
        .collect();
    let centre = (0..n)
        .filter(|&v| !graph.ring(v).0.is_empty())
        .min_by(|&a, &b| agd[a].total_cmp(&agd[b]).then(a.cmp(&b)))
        .unwrap_or(0) as u32;
    let radius = opts.radius * diameter;
    // Ring-local maxima, by decreasing AGD.
    let mut cands: Vec<u32> = (0..n)
        .filter(|&v| {
            let (nb, _) = graph.ring(v);
            !nb.is_empty() && nb.iter().all(|&w| agd[w as usize] <= agd[v])
        })
        .map(|v| v as u32)
        .collect();
    cands.sort_by(|&a, &b| agd[b as usize].total_cmp(&agd[a as usize]).then(a.cmp(&b)));
    let mut suppressed = vec![false; n];
    let mut buf = vec![f64::INFINITY; n];
    let mut found = Vec::new();
    for &c in &cands {
        if found.len() >= opts.max_extremities {
            break;
        }
        if suppressed[c as usize] {
            continue;
        }
        let ball = graph.dijkstra_into(&[(c, 0.0)], radius, &mut buf, None);
        let is_max = ball.iter().all(|&w| agd[w as usize] <= agd[c as usize]);
        if is_max {
            found.push(c);
            for &w in &ball {
                suppressed[w as usize] = true;
            }
        } else {
            suppressed[c as usize] = true;
        }
    }
    let agd_min = agd[centre as usize].max(f64::MIN_POSITIVE);
    let prominence = found
        .get(4)
        .map(|&v| (agd[v as usize] - agd_min) / agd_min)
        .unwrap_or(0.0);
    let centre_field = graph.dijkstra(&[(centre, 0.0)], f64::INFINITY);
    let mut out = Extremities {
        agd,
        centre,
        diameter,
        candidates: found.clone(),
        head: None,
        hands: Vec::new(),
        feet: Vec::new(),
        fields: Vec::new(),
        centre_field,
        margins: (0.0, 0.0),
        prominence,
    };
    if found.len() < 5 {
        // Keep what there is as "hands/feet" without typing; fields for the found ones.
        out.fields = found
            .iter()
            .map(|&v| graph.dijkstra(&[(v, 0.0)], f64::INFINITY))
            .collect();
        return out;
    }
    let top: Vec<u32> = found[..5].to_vec();
    let tf: Vec<Vec<f64>> = top
        .iter()
        .map(|&v| graph.dijkstra(&[(v, 0.0)], f64::INFINITY))
        .collect();
    let dm = |i: usize, j: usize| 0.5 * (tf[i][top[j] as usize] + tf[j][top[i] as usize]);
    let sums: Vec<f64> = (0..5).map(|i| (0..5).map(|j| dm(i, j)).sum()).collect();
    let mut order: Vec<usize> = (0..5).collect();
    order.sort_by(|&a, &b| sums[a].total_cmp(&sums[b]).then(a.cmp(&b)));
    let h = order[0];
    let head_margin = (sums[order[1]] - sums[h]) / sums[h].max(f64::MIN_POSITIVE);
    let mut rest: Vec<usize> = (0..5).filter(|&i| i != h).collect();
    rest.sort_by(|&a, &b| dm(h, b).total_cmp(&dm(h, a)).then(a.cmp(&b)));
    let (feet, hands) = (vec![rest[0], rest[1]], vec![rest[2], rest[3]]);
    let limb_margin = dm(h, feet[1]) / dm(h, hands[0]).max(f64::MIN_POSITIVE);
    out.head = Some(top[h]);
    out.hands = hands.iter().map(|&i| top[i]).collect();
    out.feet = feet.iter().map(|&i| top[i]).collect();
    out.fields = [h, hands[0], hands[1], feet[0], feet[1]]
        .iter()
        .map(|&i| tf[i].clone())
        .collect();
    out.margins = (head_margin, limb_margin);
    out
}

fn argmax_finite(v: &[f64]) -> usize {
    let mut best = 0;
    let mut bv = f64::NEG_INFINITY;
    for (i, &x) in v.iter().enumerate() {
        if x.is_finite() && x > bv {
            bv = x;
            best = i;
        }
    }
    best
}

/// A hand-built stick figure for tests: five capsules (head up, arms sideways, legs down)
/// joined at a box torso, as one closed mesh made by marching a signed distance function.
#[cfg(test)]
pub(crate) fn stick_figure() -> Mesh {
    // Use the union of spheres along segments, polygonised on a grid by marching tetrahedra.
    let segs: [(DVec3, DVec3, f64); 6] = [
        (DVec3::new(0.0, 0.0, 0.9), DVec3::new(0.0, 0.0, 1.55), 0.16), // torso
        (DVec3::new(0.0, 0.0, 1.6), DVec3::new(0.0, 0.0, 1.75), 0.11), // head
        (DVec3::new(0.1, 0.0, 1.4), DVec3::new(0.8, 0.0, 1.0), 0.05),  // left arm
        (DVec3::new(-0.1, 0.0, 1.4), DVec3::new(-0.8, 0.0, 1.0), 0.05), // right arm
        (DVec3::new(0.1, 0.0, 0.9), DVec3::new(0.15, 0.0, 0.05), 0.07), // left leg
        (
            DVec3::new(-0.1, 0.0, 0.9),
            DVec3::new(-0.15, 0.0, 0.05),
            0.07,
        ), // right leg
    ];
    let sdf = |p: DVec3| {
        segs.iter()
            .map(|&(a, b, r)| {
                let ab = b - a;
                let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                (p - (a + ab * t)).length() - r
            })
            .fold(f64::INFINITY, f64::min)
    };
    crate::testmesh::polygonise(
        sdf,
        DVec3::new(-1.0, -0.3, -0.1),
        DVec3::new(1.0, 0.3, 2.0),
        0.025,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stick_figure_extremities_are_typed() {
        let m = stick_figure();
        let g = MeshGraph::new(&m);
        let e = find_extremities(&m, &g, &ExtremityOptions::default());
        assert!(e.candidates.len() >= 5, "{:?}", e.candidates);
        let head = m.positions[e.head.unwrap() as usize];
        assert!(head.z > 1.7, "head at {head}");
        for &h in &e.hands {
            let p = m.positions[h as usize];
            assert!(p.x.abs() > 0.7 && p.z < 1.2, "hand at {p}");
        }
        for &f in &e.feet {
            let p = m.positions[f as usize];
            assert!(p.z < 0.1, "foot at {p}");
        }
        assert!(e.margins.1 > 1.05, "{:?}", e.margins);
        let c = m.positions[e.centre as usize];
        assert!(c.z > 0.8 && c.z < 1.5, "centre at {c}");
        assert!(e.prominence > 0.3);
    }

    #[test]
    fn a_sphere_has_no_prominent_extremities() {
        let m = bodymark_mesh::shapes::icosphere(1.0, 3);
        let g = MeshGraph::new(&m);
        let e = find_extremities(&m, &g, &ExtremityOptions::default());
        assert!(e.prominence < 0.15, "{}", e.prominence);
    }
}
