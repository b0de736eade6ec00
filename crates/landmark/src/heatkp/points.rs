//! Salient points (auto-diffusion maxima across scales) and their heat-kernel descriptors.

use bodymark_mesh::Mesh;
use bodymark_spectral::eigen::Spectrum;
use bodymark_spectral::faer::Mat;
use bodymark_spectral::hks::{heat_kernel_signature, hks_times, HksScaling, TimeSamples};
use serde::{Deserialize, Serialize};

/// Number of heat-kernel time samples (paper 002, §4.3, after Sun et al.).
pub const TIME_SAMPLES: usize = 100;

/// Which heat-kernel descriptor a point carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Descriptor {
    /// HKS, L2-normalised (paper 002, Eq. 4): 100 dimensions.
    Hks,
    /// Derivative HKS, L2-normalised (paper 002, Eq. 5): 99 dimensions.
    Dhks,
}

impl Descriptor {
    /// Parse `hks` / `dhks`.
    pub fn parse(s: &str) -> Option<Descriptor> {
        match s {
            "hks" => Some(Descriptor::Hks),
            "dhks" => Some(Descriptor::Dhks),
            _ => None,
        }
    }

    /// The name `parse` reads.
    pub fn name(self) -> &'static str {
        match self {
            Descriptor::Hks => "hks",
            Descriptor::Dhks => "dhks",
        }
    }
}

/// The raw auto-diffusion values `ADF_s(x) = k_{t_s}(x, x)` of every vertex at the 100
/// log-spaced times `t_s` of `[4 ln 10 / λ_max, 4 ln 10 / λ_2]`: `#V × 100`, column `s − 1`
/// is scale `s` (paper 002, Eq. 3 with the sampling of §4.3).
pub fn adf_scales(spectrum: Spectrum<'_>) -> Mat<f64> {
    let times = hks_times(
        spectrum,
        &TimeSamples::Auto {
            count: TIME_SAMPLES,
        },
    );
    heat_kernel_signature(spectrum, &times, HksScaling::None)
}

/// A salient point: one vertex, and the scales at which an ADF maximum was found there.
#[derive(Debug, Clone, PartialEq)]
pub struct SalientPoint {
    /// Working-mesh vertex (the maximum at the finest scale it persists to).
    pub vertex: u32,
    /// The scales (1 = finest … 100 = coarsest) at which it is a maximum, coarsest first.
    pub scales: Vec<usize>,
}

impl SalientPoint {
    /// The coarsest scale at which the point appears.
    pub fn coarsest(&self) -> usize {
        self.scales.first().copied().unwrap_or(0)
    }
}

/// Vertices that are strict maxima of `values` over their `ring`-ring neighbourhood
/// (`ring = 1`: the edge neighbours, paper 002 §4.2).
pub fn ring_maxima(neighbours: &[Vec<u32>], values: &[f64], ring: usize) -> Vec<u32> {
    let n = values.len();
    let mut mark = vec![usize::MAX; n];
    let mut out = Vec::new();
    let mut frontier = Vec::new();
    let mut next = Vec::new();
    for v in 0..n {
        if neighbours[v].is_empty() {
            continue;
        }
        mark[v] = v;
        frontier.clear();
        frontier.push(v as u32);
        let mut is_max = true;
        'rings: for _ in 0..ring.max(1) {
            next.clear();
            for &u in &frontier {
                for &w in &neighbours[u as usize] {
                    if mark[w as usize] == v {
                        continue;
                    }
                    mark[w as usize] = v;
                    if values[w as usize] >= values[v] {
                        is_max = false;
                        break 'rings;
                    }
                    next.push(w);
                }
            }
            std::mem::swap(&mut frontier, &mut next);
        }
        if is_max {
            out.push(v as u32);
        }
    }
    out
}

/// The salient points of a mesh: ADF maxima over the `ring`-ring at each of `scales`
/// (indices into [`adf_scales`]' columns, 1-based), coarsest scale first; a maximum within
/// `merge_radius` (Euclidean, mesh units) of a point already found at a coarser scale is the
/// same point persisting (beyond paper 002: its Fig. 3 counts them once by hand), and the
/// point moves to the finer maximum.
pub fn salient_points(
    mesh: &Mesh,
    neighbours: &[Vec<u32>],
    adf: &Mat<f64>,
    scales: &[usize],
    ring: usize,
    merge_radius: f64,
) -> Vec<SalientPoint> {
    let mut order: Vec<usize> = scales
        .iter()
        .copied()
        .filter(|&s| s >= 1 && s <= adf.ncols())
        .collect();
    order.sort_unstable_by(|a, b| b.cmp(a));
    order.dedup();
    let mut points: Vec<SalientPoint> = Vec::new();
    let r2 = merge_radius * merge_radius;
    for s in order {
        let col: Vec<f64> = (0..adf.nrows()).map(|i| adf[(i, s - 1)]).collect();
        let maxima = ring_maxima(neighbours, &col, ring);
        let before = points.len();
        let mut taken = vec![false; before];
        for v in maxima {
            let x = mesh.positions[v as usize];
            let near = (0..before)
                .filter(|&i| !taken[i])
                .map(|i| {
                    (
                        i,
                        mesh.positions[points[i].vertex as usize].distance_squared(x),
                    )
                })
                .filter(|&(_, d)| d <= r2)
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            match near {
                Some((i, _)) => {
                    taken[i] = true;
                    points[i].vertex = v;
                    points[i].scales.push(s);
                }
                None => points.push(SalientPoint {
                    vertex: v,
                    scales: vec![s],
                }),
            }
        }
    }
    points
}

/// The descriptor of vertex `v`: the L2-normalised ADF row (HKS, Eq. 4) or its normalised
/// absolute differences between consecutive scales (DHKS, Eq. 5).
pub fn descriptor(adf: &Mat<f64>, v: usize, kind: Descriptor) -> Vec<f32> {
    let row: Vec<f64> = (0..adf.ncols()).map(|j| adf[(v, j)]).collect();
    let raw: Vec<f64> = match kind {
        Descriptor::Hks => row,
        Descriptor::Dhks => row.windows(2).map(|w| (w[1] - w[0]).abs()).collect(),
    };
    let norm = raw.iter().map(|x| x * x).sum::<f64>().sqrt();
    let inv = if norm > 0.0 { 1.0 / norm } else { 0.0 };
    raw.iter().map(|x| (x * inv) as f32).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::{shapes, topology, DVec3};
    use bodymark_spectral::LaplaceBeltrami;

    fn neighbours(mesh: &Mesh) -> Vec<Vec<u32>> {
        topology::vertex_neighbours(&mesh.faces, mesh.vertex_count())
    }

    #[test]
    fn ring_maxima_on_a_path() {
        // 0-1-2-3-4-5-6 with values peaking at 1 and 5; 5 is higher than everything within 2
        // rings, 1 only within its one-ring (3 is higher two steps away).
        let nb: Vec<Vec<u32>> = (0..7u32)
            .map(|i| {
                let mut v = Vec::new();
                if i > 0 {
                    v.push(i - 1);
                }
                if i < 6 {
                    v.push(i + 1);
                }
                v
            })
            .collect();
        let values = [0.0, 2.0, 1.0, 2.5, 1.0, 3.0, 0.0];
        assert_eq!(ring_maxima(&nb, &values, 1), vec![1, 3, 5]);
        assert_eq!(ring_maxima(&nb, &values, 2), vec![5]);
    }

    #[test]
    fn coarse_maxima_are_the_tips_of_an_ellipsoid_and_persist() {
        // A prolate ellipsoid 3 × 1 × 1: at the coarsest scale the ADF maxima are the two tips
        // of the long axis; at finer scales they persist there (merged) and may gain others.
        let mut mesh = shapes::icosphere(1.0, 3);
        for p in mesh.positions.iter_mut() {
            *p = DVec3::new(p.x * 3.0, p.y, p.z);
        }
        let mut lb = LaplaceBeltrami::new(&mesh);
        let sp = lb.eigenpairs(60).unwrap();
        let adf = adf_scales(sp);
        assert_eq!(adf.ncols(), TIME_SAMPLES);
        let nb = neighbours(&mesh);
        let pts = salient_points(&mesh, &nb, &adf, &[100], 1, 0.3);
        assert_eq!(pts.len(), 2, "{pts:?}");
        let xs: Vec<f64> = pts
            .iter()
            .map(|p| mesh.positions[p.vertex as usize].x)
            .collect();
        assert!(
            xs.iter().any(|&x| x > 2.9) && xs.iter().any(|&x| x < -2.9),
            "{xs:?}"
        );
        let multi = salient_points(&mesh, &nb, &adf, &[100, 25, 1], 1, 0.3);
        let tips: Vec<&SalientPoint> = multi
            .iter()
            .filter(|p| mesh.positions[p.vertex as usize].x.abs() > 2.8)
            .collect();
        assert_eq!(tips.len(), 2);
        for t in tips {
            assert_eq!(t.coarsest(), 100);
            assert!(t.scales.len() >= 2, "{:?}", t.scales);
        }
    }

    #[test]
    fn descriptors_are_unit_rows() {
        let mesh = shapes::icosphere(1.0, 2);
        let mut lb = LaplaceBeltrami::new(&mesh);
        let adf = adf_scales(lb.eigenpairs(30).unwrap());
        for kind in [Descriptor::Hks, Descriptor::Dhks] {
            let d = descriptor(&adf, 5, kind);
            assert_eq!(d.len(), if kind == Descriptor::Hks { 100 } else { 99 });
            let n: f32 = d.iter().map(|x| x * x).sum();
            assert!((n - 1.0).abs() < 1e-4, "{n}");
        }
        // The DHKS of Eq. 5 equals bodymark_spectral's dhks on the same spectrum.
        let reference = bodymark_spectral::adf::dhks(lb.spectrum(30).unwrap(), &Default::default());
        let d = descriptor(&adf, 5, Descriptor::Dhks);
        for j in 0..99 {
            assert!((d[j] as f64 - reference[(5, j)]).abs() < 1e-5);
        }
    }
}
