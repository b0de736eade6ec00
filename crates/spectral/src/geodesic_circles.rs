//! The geodesic-circle area descriptor of paper 003.

use crate::geodesic::{FastMarching, HeatDistanceSolver, HeatOptions};
use crate::topology::VertexGraph;
use crate::{Error, Result};
use bodymark_mesh::Mesh;
use faer::Mat;
use rayon::prelude::*;

/// Options of [`descriptor`].
#[derive(Debug, Clone, PartialEq)]
pub struct GeodesicCircleOptions {
    /// Radii as fractions of `scale`. Default: `0.01, 0.02, …, 0.20` (20 radii; paper 003 uses
    /// 20 without giving them).
    pub radii: Vec<f64>,
    /// Length that radii are relative to. Default `None`: the geodesic diameter of the mesh
    /// (heat method), so the descriptor does not depend on the mesh's units.
    pub scale: Option<f64>,
}

impl Default for GeodesicCircleOptions {
    fn default() -> Self {
        GeodesicCircleOptions {
            radii: (1..=20).map(|i| 0.01 * i as f64).collect(),
            scale: None,
        }
    }
}

/// Area of the geodesic disk of each radius around each vertex: `#V × #radii`, squared mesh
/// units. Radii are in mesh units, ascending or not.
///
/// Distances come from truncated fast marching ([`FastMarching`]) around each vertex; the area
/// of $\{x : d(x) \le r\}$ is integrated exactly for the piecewise-linear distance on each
/// triangle.
pub fn areas(mesh: &Mesh, radii: &[f64]) -> Mat<f64> {
    let all: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
    circles(mesh, radii, &all).0
}

/// The geodesic-circle descriptor of paper 003 (Wuhrer et al.), §4.1: for each vertex and
/// radius `r`, the distortion $d(r) = A(c)/(\pi r^2)$ when the geodesic circle `c` is a
/// topological disk and $A(c)/(\pi((1+r)^2 - 1))$ otherwise (after Tierny et al. 2007), with `r`
/// and `A` measured relative to `options.scale` (so `r` is dimensionless, as the formula needs).
/// The disk test is the Euler characteristic (`χ = 1`) of the subcomplex of vertices, edges and
/// triangles within the radius. Deviations from the paper: distances by fast marching on the
/// mesh (as the paper), truncated just beyond the largest radius.
///
/// # Returns
/// `#V × #radii` matrix, row `i` for vertex `i`; `1` means "as flat as a Euclidean disk".
///
/// # Errors
/// [`Error::InvalidArgument`] for non-positive radii or scale; errors of the heat method when
/// the diameter must be computed.
pub fn descriptor(mesh: &Mesh, options: &GeodesicCircleOptions) -> Result<Mat<f64>> {
    let all: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
    descriptor_at(mesh, options, &all)
}

/// [`descriptor`] at the given vertices only: row `i` is vertex `vertices[i]`'s descriptor.
/// The cost is proportional to `vertices.len()` (one truncated fast march each), so a method
/// that only needs candidate vertices pays for them alone.
///
/// # Errors
/// As [`descriptor`]; [`Error::InvalidArgument`] for a vertex index out of range.
pub fn descriptor_at(
    mesh: &Mesh,
    options: &GeodesicCircleOptions,
    vertices: &[u32],
) -> Result<Mat<f64>> {
    if let Some(&v) = vertices
        .iter()
        .find(|&&v| v as usize >= mesh.vertex_count())
    {
        return Err(Error::invalid(
            "vertices",
            format!(
                "vertex {v} is out of range ({} vertices)",
                mesh.vertex_count()
            ),
        ));
    }
    if options.radii.iter().any(|&r| !(r > 0.0 && r.is_finite())) {
        return Err(Error::invalid(
            "radii",
            "every radius must be a positive number",
        ));
    }
    let scale = match options.scale {
        Some(s) if s > 0.0 && s.is_finite() => s,
        Some(s) => {
            return Err(Error::invalid(
                "scale",
                format!("must be positive, got {s}"),
            ))
        }
        None => HeatDistanceSolver::new(mesh, HeatOptions::default())?.diameter(),
    };
    if !(scale > 0.0) {
        return Err(Error::EmptyMesh);
    }
    let abs: Vec<f64> = options.radii.iter().map(|r| r * scale).collect();
    let (area, chi) = circles(mesh, &abs, vertices);
    Ok(Mat::from_fn(area.nrows(), area.ncols(), |v, j| {
        let r = options.radii[j];
        let a = area[(v, j)] / (scale * scale);
        if chi[v][j] == 1 {
            a / (std::f64::consts::PI * r * r)
        } else {
            a / (std::f64::consts::PI * ((1.0 + r) * (1.0 + r) - 1.0))
        }
    }))
}

/// Areas and Euler characteristics of the geodesic disks around `sources` (one row each).
fn circles(mesh: &Mesh, radii: &[f64], sources: &[u32]) -> (Mat<f64>, Vec<Vec<i32>>) {
    let n = mesh.vertex_count();
    let nr = radii.len();
    if n == 0 || nr == 0 {
        return (
            Mat::zeros(sources.len(), nr),
            vec![vec![0; nr]; sources.len()],
        );
    }
    // Radii in ascending order (`order[k]` is the column of the k-th smallest), so a triangle
    // adds its whole area to every radius past its farthest corner in one step.
    let mut order: Vec<usize> = (0..nr).collect();
    order.sort_by(|&a, &b| radii[a].total_cmp(&radii[b]));
    let sorted: Vec<f64> = order.iter().map(|&j| radii[j]).collect();
    let rmax = radii.iter().cloned().fold(0.0, f64::max);
    let longest = mesh
        .faces
        .iter()
        .enumerate()
        .map(|(f, _)| {
            let [a, b, c] = mesh.triangle(f);
            (b - a).length().max((c - b).length()).max((a - c).length())
        })
        .fold(0.0, f64::max);
    let reach = rmax + 2.0 * longest;
    let fm = FastMarching::new(mesh);
    let graph = VertexGraph::new(mesh);
    // Vertex → faces incidence.
    let mut vf_start = vec![0usize; n + 1];
    for t in &mesh.faces {
        for &v in t {
            vf_start[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        vf_start[i + 1] += vf_start[i];
    }
    let mut fill = vf_start.clone();
    let mut vf = vec![0u32; vf_start[n]];
    for (f, t) in mesh.faces.iter().enumerate() {
        for &v in t {
            vf[fill[v as usize]] = f as u32;
            fill[v as usize] += 1;
        }
    }
    let face_area: Vec<f64> = mesh.face_areas();
    let rows: Vec<(Vec<f64>, Vec<i32>)> = sources
        .par_iter()
        .enumerate()
        .map_init(
            || (fm.workspace(), vec![u32::MAX; mesh.faces.len()]),
            |(ws, stamp), (row, &source)| {
                // `stamp` marks faces already counted for this row.
                let v = row as u32;
                fm.run(&[source], reach, ws);
                let d = &ws.dist;
                let mut vd: Vec<f64> = Vec::with_capacity(ws.settled.len());
                let mut ed: Vec<f64> = Vec::new();
                let mut fd: Vec<f64> = Vec::new();
                // `full[k]`: area of triangles wholly inside the k-th smallest radius and not
                // a smaller one (summed as a prefix afterwards); `area` the clipped parts.
                let mut full = vec![0.0; nr + 1];
                let mut area = vec![0.0; nr];
                for &u in &ws.settled {
                    let du = d[u as usize];
                    vd.push(du);
                    for &w in graph.of(u as usize) {
                        if w > u && d[w as usize].is_finite() {
                            ed.push(du.max(d[w as usize]));
                        }
                    }
                    for &f in &vf[vf_start[u as usize]..vf_start[u as usize + 1]] {
                        if stamp[f as usize] == v {
                            continue;
                        }
                        stamp[f as usize] = v;
                        let t = mesh.faces[f as usize];
                        let vals = [d[t[0] as usize], d[t[1] as usize], d[t[2] as usize]];
                        if vals.iter().any(|x| !x.is_finite()) {
                            continue;
                        }
                        let hi = vals[0].max(vals[1]).max(vals[2]);
                        let lo = vals[0].min(vals[1]).min(vals[2]);
                        fd.push(hi);
                        let a = face_area[f as usize];
                        // Radii below `lo` get nothing, radii at or past `hi` the whole area.
                        let first = sorted.partition_point(|&r| r <= lo);
                        let whole = sorted.partition_point(|&r| r < hi);
                        for k in first..whole {
                            area[order[k]] += a * clipped_fraction(vals, sorted[k]);
                        }
                        full[whole] += a;
                    }
                }
                let mut acc = 0.0;
                for k in 0..nr {
                    acc += full[k];
                    area[order[k]] += acc;
                }
                vd.sort_by(|a, b| a.total_cmp(b));
                ed.sort_by(|a, b| a.total_cmp(b));
                fd.sort_by(|a, b| a.total_cmp(b));
                let count = |s: &[f64], r: f64| s.partition_point(|&x| x <= r) as i64;
                let chi: Vec<i32> = radii
                    .iter()
                    .map(|&r| (count(&vd, r) - count(&ed, r) + count(&fd, r)) as i32)
                    .collect();
                (area, chi)
            },
        )
        .collect();
    let a = Mat::from_fn(sources.len(), nr, |v, j| rows[v].0[j]);
    let c = rows.into_iter().map(|r| r.1).collect();
    (a, c)
}

/// Fraction of a triangle's area where the linear interpolant of the corner values `d` is at
/// most `r`.
fn clipped_fraction(d: [f64; 3], r: f64) -> f64 {
    let mut s = d;
    s.sort_by(|a, b| a.total_cmp(b));
    let [a, b, c] = s;
    if r <= a {
        0.0
    } else if r >= c {
        1.0
    } else if r <= b {
        // Corner triangle at the smallest value.
        let (db, dc) = (b - a, c - a);
        if db <= 0.0 {
            // a == b < r < c: trapezoid case handled below.
            1.0 - (c - r) * (c - r) / ((c - a) * (c - b))
        } else {
            (r - a) * (r - a) / (db * dc)
        }
    } else {
        1.0 - (c - r) * (c - r) / ((c - a) * (c - b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn clipped_fraction_is_exact_for_linear_fields() {
        assert_eq!(clipped_fraction([0.0, 1.0, 2.0], -1.0), 0.0);
        assert_eq!(clipped_fraction([0.0, 1.0, 2.0], 3.0), 1.0);
        // Values 0, 1, 1 at corners: sublevel {d ≤ 0.5} is a similar triangle of scale ½.
        assert!((clipped_fraction([0.0, 1.0, 1.0], 0.5) - 0.25).abs() < 1e-15);
        assert!((clipped_fraction([0.0, 0.0, 1.0], 0.5) - 0.75).abs() < 1e-15);
        // Continuity at the middle value.
        let f = |r| clipped_fraction([0.0, 0.3, 1.0], r);
        assert!((f(0.3 - 1e-9) - f(0.3 + 1e-9)).abs() < 1e-8);
    }

    #[test]
    fn flat_disks_have_distortion_one_and_tubes_are_annuli() {
        let mesh = shapes::grid(41, 41, 1.0, 1.0);
        let centre = 20 * 41 + 20;
        let radii = [0.1, 0.2];
        let a = areas(&mesh, &radii);
        for (j, r) in radii.iter().enumerate() {
            let exact = std::f64::consts::PI * r * r;
            assert!(
                (a[(centre, j)] - exact).abs() < 0.02 * exact,
                "r = {r}: {} vs {exact}",
                a[(centre, j)]
            );
        }
        let d = descriptor(
            &mesh,
            &GeodesicCircleOptions {
                radii: vec![0.1, 0.2],
                scale: Some(1.0),
            },
        )
        .unwrap();
        assert!((d[(centre, 0)] - 1.0).abs() < 0.02 && (d[(centre, 1)] - 1.0).abs() < 0.02);
        // On a thin torus tube, a circle larger than the tube wraps around: χ = 0 (annulus);
        // on a sphere, geodesic disks are smaller than flat ones (positive curvature).
        let torus = shapes::torus(2.0, 0.2, 80, 12);
        let (_, chi) = circles(&torus, &[0.05, 0.8], &[0]);
        assert_eq!(chi[0][0], 1);
        assert_eq!(chi[0][1], 0);
        let sphere = shapes::icosphere(1.0, 3);
        let s = areas(&sphere, &[1.0]);
        let exact = 2.0 * std::f64::consts::PI * (1.0 - 1f64.cos()); // spherical cap
        assert!(
            (s[(0, 0)] - exact).abs() < 0.03 * exact,
            "{} vs {exact}",
            s[(0, 0)]
        );
        assert!(exact < std::f64::consts::PI);
        assert!(descriptor(
            &mesh,
            &GeodesicCircleOptions {
                radii: vec![-1.0],
                scale: None
            }
        )
        .is_err());
    }

    #[test]
    fn a_subset_is_the_full_descriptor_s_rows_for_any_radius_order() {
        let sphere = shapes::icosphere(1.0, 2);
        let opts = GeodesicCircleOptions {
            radii: vec![0.3, 0.05, 0.6, 0.15],
            scale: Some(2.0),
        };
        let full = descriptor(&sphere, &opts).unwrap();
        let pick = [7u32, 0, 41, 7];
        let sub = descriptor_at(&sphere, &opts, &pick).unwrap();
        assert_eq!(sub.nrows(), pick.len());
        for (i, &v) in pick.iter().enumerate() {
            for j in 0..opts.radii.len() {
                assert!((sub[(i, j)] - full[(v as usize, j)]).abs() < 1e-12);
            }
        }
        // Radii in another order give the same columns, moved.
        let sorted = GeodesicCircleOptions {
            radii: vec![0.05, 0.15, 0.3, 0.6],
            scale: Some(2.0),
        };
        let s = descriptor_at(&sphere, &sorted, &pick).unwrap();
        for i in 0..pick.len() {
            assert!((s[(i, 0)] - sub[(i, 1)]).abs() < 1e-12);
            assert!((s[(i, 3)] - sub[(i, 2)]).abs() < 1e-12);
        }
        // A disk growing on a sphere: the area increases with the radius.
        let a = areas(&sphere, &sorted.radii);
        assert!((1..4).all(|j| a[(3, j)] > a[(3, j - 1)]));
        assert!(descriptor_at(&sphere, &opts, &[10_000]).is_err());
    }
}
