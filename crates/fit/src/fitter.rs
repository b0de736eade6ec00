//! The fit: initial pose from the body frame and the detector's landmarks, then shape and pose
//! by robust Levenberg–Marquardt (landmarks, point-to-plane distances both ways, pose and
//! shape priors), then per-vertex offsets with a membrane smoothness term.

use crate::kinematics::{rotvec, FitModel, Linearization, Posed, State, COL_BONES, COL_SCALE};
use crate::{Error, Result};
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::topology::Topology;
use bodymark_mesh::{Mesh, SurfacePoint};
use faer::linalg::solvers::Solve;
use glam::{DMat3, DVec3};
use rayon::prelude::*;
use std::time::Instant;

/// A landmark the fit starts from: catalog name, position in the mesh's units, confidence.
#[derive(Debug, Clone, PartialEq)]
pub struct GuideLandmark {
    /// Catalog name.
    pub name: String,
    /// Position (mesh units).
    pub position: DVec3,
    /// Confidence in `[0, 1]` (weights the landmark term).
    pub confidence: f64,
}

/// What the fit gets.
#[derive(Debug, Clone, Copy)]
pub struct FitInput<'a> {
    /// The scan.
    pub mesh: &'a Mesh,
    /// Metres per mesh unit.
    pub metres_per_unit: f64,
    /// The body's up direction (unit, mesh axes).
    pub up: DVec3,
    /// The body's front direction (unit, orthogonal to `up`).
    pub front: DVec3,
    /// Landmarks to start from (the default detector's, or the user's).
    pub landmarks: &'a [GuideLandmark],
}

/// Options of the fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Per-vertex offsets after the shape and pose fit (the detail the blend shapes miss).
    pub offsets: bool,
    /// Scan points used by the scan→body term.
    pub scan_samples: usize,
    /// Body vertices used by the body→scan term.
    pub body_samples: usize,
    /// Levenberg–Marquardt iterations of the landmark stage.
    pub landmark_iterations: usize,
    /// Iterations per round of the surface stage (five rounds, each tighter, and the settle
    /// rounds).
    pub surface_iterations: usize,
    /// Membrane weight of the offset stage (per vertex, against a data weight of 1).
    pub offset_smoothness: f64,
    /// Refuse the fit when the median scan→body distance is above this (mm).
    pub refuse_above_mm: f64,
    /// Refuse the fit when more than this share of the fitted body is over nothing (more than
    /// 30 mm from the scan): wrong units, or not a whole body.
    pub refuse_uncovered: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            offsets: true,
            scan_samples: 4000,
            body_samples: 3000,
            landmark_iterations: 20,
            surface_iterations: 8,
            offset_smoothness: 4.0,
            refuse_above_mm: 20.0,
            refuse_uncovered: 0.3,
        }
    }
}

/// Distances between the scan and the fitted body (mm).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Residuals {
    /// Median distance from a scan vertex to the fitted body.
    pub scan_to_body_median_mm: f64,
    /// Mean of the same.
    pub scan_to_body_mean_mm: f64,
    /// 95th percentile of the same.
    pub scan_to_body_p95_mm: f64,
    /// Mean distance from a fitted-body vertex to the scan, over the vertices within 30 mm
    /// (the others face holes).
    pub body_to_scan_mean_mm: f64,
    /// Share of fitted-body vertices more than 30 mm from the scan (over holes or missing
    /// parts).
    pub body_uncovered: f64,
}

/// The fitted body.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// Fitted parameters.
    pub state: State,
    /// Bone rest frames of the fitted shape.
    pub frames: Vec<DMat3>,
    /// Skin vertices from shape and pose only (mesh units).
    pub blend: Vec<DVec3>,
    /// Skin vertices with the offsets, cavities closed (mesh units): the fitted body.
    pub vertices: Vec<DVec3>,
    /// The fitted body as a mesh in the model's skin topology (mesh units).
    pub mesh: Mesh,
    /// Residuals of the shape-and-pose fit.
    pub residuals_blend: Residuals,
    /// Residuals of the final body.
    pub residuals: Residuals,
    /// Seconds per stage.
    pub timings: Vec<(String, f64)>,
    /// Final cost of every Levenberg–Marquardt stage.
    pub costs: Vec<(String, f64)>,
}

/// One term of the least-squares problem with its correspondence frozen.
#[derive(Debug, Clone, Copy)]
enum Term {
    /// Landmark `lm` (index into `FitModel::landmarks`) to `target`.
    Landmark { lm: usize, target: DVec3, w: f64 },
    /// Body vertex to the scan's tangent plane at `q`.
    BodyToScan {
        v: usize,
        q: DVec3,
        n: DVec3,
        w: f64,
    },
    /// Scan point `q` to the body's tangent plane at a frozen surface point.
    ScanToBody {
        tri: [u32; 3],
        bary: [f64; 3],
        q: DVec3,
        n: DVec3,
        w: f64,
    },
}

/// Residuals are in millimetres (the model is in metres).
const MM: f64 = 1000.0;
/// Weight of the point-to-point part of the body→scan term (against point-to-plane 1).
const POINT_TO_POINT: f64 = 0.1;
/// Pose prior: rotation of a bone away from the A pose, mm-equivalent per radian.
const POSE_PRIOR: f64 = 1.0;
/// Shape prior, mm-equivalent per standard deviation.
const SHAPE_PRIOR: f64 = 0.3;
/// The range of the global scale: a fit that ends at either end is refused.
pub const SCALE_RANGE: (f64, f64) = (0.3, 3.0);

/// Scale prior: mm-equivalent per 15% of scale (units may be guessed).
const SCALE_PRIOR: f64 = 1.0;
/// Standard deviation of the scale prior.
const SCALE_SD: f64 = 0.15;
/// Share of scan samples whose normals must agree with the body's for signed pairing.
const ORIENTED_SHARE: f64 = 0.9;
/// The last surface round: `(reach m, kernel mm, landmark weight, least normal cosine)`.
const LAST_ROUND: (f64, f64, f64, f64) = (0.02, 3.0, 0.02, 0.5);
/// Most extra rounds of [`LAST_ROUND`] while the exact body's cost exceeds the linear one
/// (by more than [`SETTLE_TOLERANCE`] on the same terms).
const SETTLE_ROUNDS: usize = 3;
/// Exact-over-linear cost ratio up to which the fit is settled.
const SETTLE_TOLERANCE: f64 = 1.05;

/// Geman–McClure IRLS weight for a residual `r` with scale `c`.
fn gm(r: f64, c: f64) -> f64 {
    let c2 = c * c;
    let k = c2 / (c2 + r * r);
    k * k
}

/// The dense normal equations.
struct Normal {
    np: usize,
    h: Vec<f64>,
    g: Vec<f64>,
    cost: f64,
}

impl Normal {
    fn new(np: usize) -> Self {
        Normal {
            np,
            h: vec![0.0; np * np],
            g: vec![0.0; np],
            cost: 0.0,
        }
    }
    fn add(&mut self, row: &[(usize, f64)], r: f64, w: f64) {
        for &(a, va) in row {
            self.g[a] += w * va * r;
            let base = a * self.np;
            for &(b, vb) in row {
                self.h[base + b] += w * va * vb;
            }
        }
        self.cost += w * r * r;
    }
    fn merge(mut self, o: Normal) -> Normal {
        for (a, b) in self.h.iter_mut().zip(&o.h) {
            *a += b;
        }
        for (a, b) in self.g.iter_mut().zip(&o.g) {
            *a += b;
        }
        self.cost += o.cost;
        self
    }
}

/// The scan prepared for the fit (metres).
struct Scan {
    mesh: Mesh,
    bvh: Bvh,
    face_normals: Vec<DVec3>,
    vertex_normals: Vec<DVec3>,
    samples: Vec<usize>,
    /// Per face, `true` for each side (corner `k` to `k + 1`) on a hole's rim.
    rim_sides: Vec<[bool; 3]>,
    /// `true` for vertices on a hole's rim.
    rim_vertices: Vec<bool>,
    /// Whether the scan's normals agree with the body's (see [`Scan::orient`]): pairs then
    /// have to face the same way, not just be parallel.
    signed: bool,
}

impl Scan {
    fn new(mesh: Mesh, samples: usize) -> Scan {
        let topo = Topology::new(&mesh);
        let mut rim_sides = vec![[false; 3]; mesh.face_count()];
        for (f, sides) in topo.face_edges().iter().enumerate() {
            for k in 0..3 {
                rim_sides[f][k] = topo.edge_faces(sides[k] as usize).len() == 1;
            }
        }
        Scan {
            bvh: Bvh::new(&mesh),
            face_normals: mesh.face_normals(),
            vertex_normals: mesh.vertex_normals(),
            samples: stride_pick(mesh.vertex_count(), samples),
            rim_vertices: topo.boundary_vertices(),
            rim_sides,
            signed: false,
            mesh,
        }
    }

    /// Orient the scan's normals like the roughly placed body's, by the majority of the scan
    /// samples, and make the pairing signed when at least [`ORIENTED_SHARE`] of them then
    /// agree (a consistently wound scan): the inside of a thigh over a hole then no longer
    /// pairs with the other thigh, whose surface faces the opposite way.
    fn orient(&mut self, body: &Mesh) {
        let bvh = Bvh::new(body);
        let normals = body.face_normals();
        let (agree, total) = self
            .samples
            .par_iter()
            .filter_map(|&i| {
                let h = bvh.closest_point_within(self.mesh.positions[i], 0.03)?;
                let d = normals[h.point.face as usize].dot(self.vertex_normals[i]);
                (d.abs() > 0.5).then_some((usize::from(d > 0.0), 1usize))
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        if total == 0 {
            return;
        }
        let mut share = agree as f64 / total as f64;
        if share < 0.5 {
            for n in self
                .face_normals
                .iter_mut()
                .chain(self.vertex_normals.iter_mut())
            {
                *n = -*n;
            }
            share = 1.0 - share;
        }
        self.signed = share >= ORIENTED_SHARE;
        log::debug!(
            "fit: scan normals agree with the body's at {share:.3}; signed pairing {}",
            self.signed
        );
    }

    /// Whether a pair's normals are compatible (cosine at least `min_cos`).
    fn compatible(&self, a: DVec3, b: DVec3, min_cos: f64) -> bool {
        let c = a.dot(b);
        if self.signed {
            c >= min_cos
        } else {
            c.abs() >= min_cos
        }
    }

    /// Whether a closest point lies on a hole's rim: a body point over a hole finds its
    /// closest scan point there, and pairing the two would pull the body towards the rim
    /// (Turk & Levoy 1994, "Zippered polygon meshes", §4: pairs on a boundary are dropped).
    fn on_rim(&self, p: &SurfacePoint) -> bool {
        const EPS: f64 = 1e-9;
        let f = p.face as usize;
        let corners = self.mesh.faces[f];
        (0..3).any(|k| {
            (self.rim_sides[f][k] && p.bary[(k + 2) % 3] < EPS)
                || (p.bary[k] > 1.0 - EPS && self.rim_vertices[corners[k] as usize])
        })
    }
}

/// The fitter: the model and its precomputed parts.
pub struct Fitter<'m> {
    /// The model.
    pub fm: FitModel<'m>,
    /// Body→scan sample vertices (non-cavity skin vertices).
    body_samples: Vec<usize>,
    /// Skin triangles without cavity vertices (the ones the scan→body term may hit).
    open_tris: Vec<[u32; 3]>,
}

fn stride_pick(n: usize, want: usize) -> Vec<usize> {
    if n <= want || want == 0 {
        return (0..n).collect();
    }
    (0..want).map(|k| k * n / want).collect()
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

impl<'m> Fitter<'m> {
    /// A fitter for `fm`.
    pub fn new(fm: FitModel<'m>, opts: &FitOptions) -> Fitter<'m> {
        let open: Vec<usize> = (0..fm.cavity.len()).filter(|&v| !fm.cavity[v]).collect();
        let body_samples = stride_pick(open.len(), opts.body_samples)
            .into_iter()
            .map(|k| open[k])
            .collect();
        let open_tris = fm
            .model
            .skin
            .triangles
            .iter()
            .filter(|t| t.iter().all(|&v| !fm.cavity[v as usize]))
            .copied()
            .collect();
        Fitter {
            fm,
            body_samples,
            open_tris,
        }
    }

    /// The initial state: the average body turned into the scan's frame, its landmarks'
    /// centroid on theirs.
    fn initial(&self, lin: &Linearization, input: &FitInput, lms: &[(usize, DVec3, f64)]) -> State {
        let fm = &self.fm;
        let mut st = fm.initial_state();
        let up = input.up.normalize();
        let front = (input.front - up * up.dot(input.front)).normalize();
        let left = up.cross(front);
        // model axes: left = +X, front = −Y, up = +Z
        st.g[fm.fit_bones[0]] = DMat3::from_cols(left, -front, up);
        let posed = fm.pose(lin, &st);
        let pm: Vec<DVec3> = lms
            .iter()
            .map(|&(l, _, _)| landmark_position(fm, &posed.p, l))
            .collect();
        let (mut a, mut b, mut w) = (DVec3::ZERO, DVec3::ZERO, 0.0);
        for ((_, y, c), x) in lms.iter().zip(&pm) {
            a += *y * *c;
            b += *x * *c;
            w += c;
        }
        if w > 0.0 {
            st.translation = (a - b) / w;
        } else {
            let bb = input
                .mesh
                .bounding_box()
                .map(|b| b.center())
                .unwrap_or_default();
            let c = posed.p.iter().sum::<DVec3>() / posed.p.len() as f64;
            st.translation = bb * input.metres_per_unit - c;
        }
        st
    }

    /// Fit the model to a scan.
    ///
    /// # Errors
    /// [`Error::Input`] for an empty mesh or bad units; [`Error::NotABody`] when the fitted
    /// body stays far from the scan (not a body, or a pose the model cannot take).
    pub fn fit(&self, input: &FitInput, opts: &FitOptions) -> Result<Fitted> {
        let fm = &self.fm;
        if input.mesh.vertex_count() < 100 || input.mesh.face_count() < 100 {
            return Err(Error::Input(format!(
                "the mesh has {} vertices and {} faces; a body scan needs at least 100 of each",
                input.mesh.vertex_count(),
                input.mesh.face_count()
            )));
        }
        if !(input.metres_per_unit.is_finite() && input.metres_per_unit > 0.0) {
            return Err(Error::Input(format!(
                "metres per unit {} is not a positive number",
                input.metres_per_unit
            )));
        }
        let mut timings = Vec::new();
        let mut costs = Vec::new();
        let t = Instant::now();
        let mut mesh = input.mesh.clone();
        mesh.scale(input.metres_per_unit);
        let mut scan = Scan::new(mesh, opts.scan_samples);
        let lms: Vec<(usize, DVec3, f64)> = input
            .landmarks
            .iter()
            .filter_map(|g| {
                let l = fm.landmarks.iter().position(|l| l.name == g.name)?;
                g.position.is_finite().then_some((
                    l,
                    g.position * input.metres_per_unit,
                    g.confidence.clamp(0.05, 1.0),
                ))
            })
            .collect();
        let mut lin = fm.linearize(&fm.shape_mean)?;
        let mut st = self.initial(&lin, input, &lms);
        timings.push(("prepare".to_string(), t.elapsed().as_secs_f64()));

        // Stage 1: landmarks only.
        let t = Instant::now();
        if lms.len() >= 6 {
            // first with a wide kernel (a limb far from the A pose is not an outlier), then
            // a tight one (a detector's outlier is)
            for (name, c_mm) in [
                ("landmarks (wide)", 400.0),
                ("landmarks (wide)", 400.0),
                ("landmarks", 40.0),
            ] {
                lin = fm.linearize(&st.shape)?;
                let c = self.lm(&lin, &mut st, opts.landmark_iterations, |_, posed| {
                    self.landmark_terms(posed, &lms, 1.0, c_mm)
                });
                log::info!("fit: {name}: cost {c:.2}, scale {:.3}", st.scale);
                costs.push((name.to_string(), c));
            }
        }
        timings.push(("landmarks".to_string(), t.elapsed().as_secs_f64()));

        // Stage 2: the surface, five rounds with tighter trimming.
        let t = Instant::now();
        {
            let posed = fm.pose(&lin, &st);
            scan.orient(&fm.model.skin.mesh(posed.p));
        }
        for (round, &(dmax, c, alm, cos)) in [
            (0.10, 25.0, 0.5, 0.0),
            (0.07, 18.0, 0.3, 0.2),
            (0.05, 12.0, 0.2, 0.3),
            (0.03, 6.0, 0.05, 0.5),
            LAST_ROUND,
        ]
        .iter()
        .enumerate()
        {
            lin = fm.linearize(&st.shape)?;
            let cst = self.lm(&lin, &mut st, opts.surface_iterations, |_, posed| {
                let mut terms = self.landmark_terms(posed, &lms, alm, 40.0);
                terms.extend(self.surface_terms(&scan, posed, dmax, c, cos));
                terms
            });
            log::info!(
                "fit: surface round {}: cost {cst:.2}, scale {:.3}",
                round + 1,
                st.scale
            );
            costs.push((format!("surface round {}", round + 1), cst));
        }
        // Settle: the rounds minimise the linearised body, and the shape is not linear in
        // its parameters (the macro targets' hat weights are piecewise linear), which can
        // leave the exact body a few mm worse; while
        // the same terms cost clearly more on the exact body than on the linear model, the
        // last round is repeated about the new shape.
        let (dmax, c, alm, cos) = LAST_ROUND;
        let terms_of = |posed: &Posed| {
            let mut terms = self.landmark_terms(posed, &lms, alm, 40.0);
            terms.extend(self.surface_terms(&scan, posed, dmax, c, cos));
            terms
        };
        for k in 0..=SETTLE_ROUNDS {
            // the terms where the linear model puts the body (those the rounds minimised; built
            // at the exact body instead, the trimming would drop the pairs it moved away from)
            let exact_lin = fm.linearize(&st.shape)?;
            let linear_posed = fm.pose(&lin, &st);
            let terms = terms_of(&linear_posed);
            let linear = self.evaluate(&lin, &st, &linear_posed, &terms, false).cost;
            let posed = fm.pose(&exact_lin, &st);
            let exact = self.evaluate(&exact_lin, &st, &posed, &terms, false).cost;
            lin = exact_lin;
            if k == SETTLE_ROUNDS || exact <= linear * SETTLE_TOLERANCE {
                break;
            }
            let settled = self.lm(&lin, &mut st, opts.surface_iterations, |_, posed| {
                terms_of(posed)
            });
            log::info!(
                "fit: settle {}: cost {exact:.2} (linear {linear:.2}) -> {settled:.2}",
                k + 1
            );
            costs.push((format!("settle {}", k + 1), settled));
            if settled >= exact {
                // no step taken: `lin` is still the linearisation at the state
                break;
            }
        }
        let posed = fm.pose(&lin, &st);
        timings.push(("shape and pose".to_string(), t.elapsed().as_secs_f64()));

        let t = Instant::now();
        let mut final_p = posed.p.clone();
        let residuals_blend = self.residuals(&scan, &final_p);
        if !(SCALE_RANGE.0 * 1.01..=SCALE_RANGE.1 * 0.99).contains(&st.scale) {
            return Err(Error::NotABody(format!(
                "the body model does not fit this mesh at a plausible size (its scale went to {:.2}, the limit); are the units right (--units)?",
                st.scale
            )));
        }
        if residuals_blend.body_uncovered > opts.refuse_uncovered {
            return Err(Error::NotABody(format!(
                "the body model does not fit this mesh: {:.0}% of the fitted body is more than 30 mm from it (at most {:.0}% for a body scan); are the units right (--units)?",
                residuals_blend.body_uncovered * 100.0,
                opts.refuse_uncovered * 100.0
            )));
        }
        if residuals_blend.scan_to_body_median_mm > opts.refuse_above_mm {
            return Err(Error::NotABody(format!(
                "the body model does not fit this mesh: the median distance from the scan to the fitted body is {:.0} mm (at most {:.0} mm for a body)",
                residuals_blend.scan_to_body_median_mm, opts.refuse_above_mm
            )));
        }
        if opts.offsets {
            final_p = self.offsets(&scan, &final_p, opts.offset_smoothness)?;
        }
        fm.model.openings.close(&mut final_p);
        let residuals = self.residuals(&scan, &final_p);
        timings.push(("offsets".to_string(), t.elapsed().as_secs_f64()));
        let inv = 1.0 / input.metres_per_unit;
        let vertices: Vec<DVec3> = final_p.iter().map(|p| *p * inv).collect();
        let blend: Vec<DVec3> = posed.p.iter().map(|p| *p * inv).collect();
        let frames = lin.frames.clone();
        Ok(Fitted {
            mesh: fm.model.skin.mesh(vertices.clone()),
            state: st,
            frames,
            blend,
            vertices,
            residuals_blend,
            residuals,
            timings,
            costs,
        })
    }

    fn landmark_terms(
        &self,
        posed: &Posed,
        lms: &[(usize, DVec3, f64)],
        alpha: f64,
        c_mm: f64,
    ) -> Vec<Term> {
        if lms.is_empty() || alpha == 0.0 {
            return Vec::new();
        }
        let n = lms.len() as f64;
        lms.iter()
            .map(|&(l, y, conf)| {
                let x = landmark_position(&self.fm, &posed.p, l);
                let r = (x - y).length() * MM;
                Term::Landmark {
                    lm: l,
                    target: y,
                    w: alpha / n * conf * gm(r, c_mm),
                }
            })
            .collect()
    }

    fn surface_terms(
        &self,
        scan: &Scan,
        posed: &Posed,
        dmax: f64,
        c_mm: f64,
        min_cos: f64,
    ) -> Vec<Term> {
        let tris = &self.fm.model.skin.triangles;
        let body = Mesh {
            positions: posed.p.clone(),
            faces: tris.clone(),
            ..Default::default()
        };
        let normals = body.vertex_normals();
        let b2s: Vec<Term> = self
            .body_samples
            .par_iter()
            .filter_map(|&v| {
                let h = scan.bvh.closest_point_within(posed.p[v], dmax)?;
                if scan.on_rim(&h.point) {
                    return None;
                }
                let n = scan.face_normals[h.point.face as usize];
                if !scan.compatible(n, normals[v], min_cos) {
                    return None;
                }
                let r = n.dot(posed.p[v] - h.position) * MM;
                Some(Term::BodyToScan {
                    v,
                    q: h.position,
                    n,
                    w: gm(r, c_mm),
                })
            })
            .collect();
        let open = Mesh {
            positions: posed.p.clone(),
            faces: self.open_tris.clone(),
            ..Default::default()
        };
        let bvh = Bvh::new(&open);
        let s2b: Vec<Term> = scan
            .samples
            .par_iter()
            .filter_map(|&i| {
                let q = scan.mesh.positions[i];
                let h = bvh.closest_point_within(q, dmax)?;
                let tri = self.open_tris[h.point.face as usize];
                let n = open.face_normal(h.point.face as usize);
                if !scan.compatible(n, scan.vertex_normals[i], min_cos) {
                    return None;
                }
                let r = n.dot(h.position - q) * MM;
                Some(Term::ScanToBody {
                    tri,
                    bary: h.point.bary,
                    q,
                    n,
                    w: gm(r, c_mm),
                })
            })
            .collect();
        let (nb, ns) = (b2s.len().max(1) as f64, s2b.len().max(1) as f64);
        let mut out = Vec::with_capacity(b2s.len() + s2b.len());
        for mut t in b2s {
            if let Term::BodyToScan { w, .. } = &mut t {
                *w /= nb;
            }
            out.push(t);
        }
        for mut t in s2b {
            if let Term::ScanToBody { w, .. } = &mut t {
                *w /= ns;
            }
            out.push(t);
        }
        out
    }

    /// The normal equations of the terms at `posed` (Jacobians only when `with_jacobian`), and the
    /// priors; returns the cost.
    fn evaluate(
        &self,
        lin: &Linearization,
        st: &State,
        posed: &Posed,
        terms: &[Term],
        with_jacobian: bool,
    ) -> Normal {
        let fm = &self.fm;
        let np = fm.np();
        let mut normal = terms
            .par_chunks(256)
            // one normal-equation block per fixed chunk, summed in chunk order below: the
            // result does not depend on how the threads share the chunks
            .map_init(
                || (Vec::new(), vec![DVec3::ZERO; np], Vec::new(), Vec::new()),
                |scratch, chunk| {
                    let (mut jv, mut dense, mut row, mut touched) = std::mem::take(scratch);
                    let mut nm = Normal::new(np);
                    for t in chunk {
                        touched.clear();
                        let mut add_vertex =
                            |v: usize, s: f64, dense: &mut [DVec3], touched: &mut Vec<usize>| {
                                if !with_jacobian {
                                    return;
                                }
                                fm.jacobian(lin, st, posed, v, &mut jv);
                                for &(c, d) in &jv {
                                    if dense[c] == DVec3::ZERO {
                                        touched.push(c);
                                    }
                                    dense[c] += d * s;
                                }
                            };
                        match *t {
                            Term::Landmark { lm, target, w } => {
                                let l = &fm.landmarks[lm];
                                let tri = fm.model.skin.triangles[l.point.face as usize];
                                for k in 0..3 {
                                    add_vertex(
                                        tri[k] as usize,
                                        l.point.bary[k],
                                        &mut dense,
                                        &mut touched,
                                    );
                                }
                                let x = landmark_position(fm, &posed.p, lm);
                                let r = (x - target) * MM;
                                for axis in 0..3 {
                                    row.clear();
                                    for &c in &touched {
                                        row.push((c, dense[c][axis] * MM));
                                    }
                                    nm.add(&row, r[axis], w);
                                }
                            }
                            Term::BodyToScan { v, q, n, w } => {
                                add_vertex(v, 1.0, &mut dense, &mut touched);
                                let d = (posed.p[v] - q) * MM;
                                row.clear();
                                for &c in &touched {
                                    row.push((c, n.dot(dense[c]) * MM));
                                }
                                nm.add(&row, n.dot(d), w);
                                for axis in 0..3 {
                                    row.clear();
                                    for &c in &touched {
                                        row.push((c, dense[c][axis] * MM));
                                    }
                                    nm.add(&row, d[axis], w * POINT_TO_POINT);
                                }
                            }
                            Term::ScanToBody { tri, bary, q, n, w } => {
                                let mut x = DVec3::ZERO;
                                for k in 0..3 {
                                    add_vertex(tri[k] as usize, bary[k], &mut dense, &mut touched);
                                    x += posed.p[tri[k] as usize] * bary[k];
                                }
                                row.clear();
                                for &c in &touched {
                                    row.push((c, n.dot(dense[c]) * MM));
                                }
                                nm.add(&row, n.dot(x - q) * MM, w);
                            }
                        }
                        for &c in &touched {
                            dense[c] = DVec3::ZERO;
                        }
                    }
                    *scratch = (jv, dense, row, touched);
                    nm
                },
            )
            .collect::<Vec<Normal>>()
            .into_iter()
            .fold(Normal::new(np), Normal::merge);
        // priors
        let c0 = fm.col_shape();
        for k in 0..fm.ns() {
            let s = SHAPE_PRIOR / fm.shape_sd[k];
            normal.add(&[(c0 + k, s)], (st.shape[k] - fm.shape_mean[k]) * s, 1.0);
        }
        normal.add(
            &[(COL_SCALE, SCALE_PRIOR / SCALE_SD)],
            (st.scale - 1.0) * SCALE_PRIOR / SCALE_SD,
            1.0,
        );
        for (k, &j) in fm.fit_bones.iter().enumerate().skip(1) {
            let ap = match fm.parent[j] {
                Some(p) => posed.a[p],
                None => DMat3::IDENTITY,
            };
            let r = rotvec(st.g[j]) * POSE_PRIOR;
            let apt = ap.transpose();
            let c = COL_BONES + 3 * k;
            for axis in 0..3 {
                // ∂rotvec/∂ω ≈ A_parentᵀ (small rotations)
                let rowm = [
                    (c, apt.x_axis[axis] * POSE_PRIOR),
                    (c + 1, apt.y_axis[axis] * POSE_PRIOR),
                    (c + 2, apt.z_axis[axis] * POSE_PRIOR),
                ];
                normal.add(&rowm, r[axis], 1.0);
            }
        }
        normal
    }

    /// Levenberg–Marquardt with correspondences rebuilt each iteration by `terms_of`;
    /// returns the final cost.
    fn lm<F>(&self, lin: &Linearization, st: &mut State, iters: usize, terms_of: F) -> f64
    where
        F: Fn(&State, &Posed) -> Vec<Term>,
    {
        let np = self.fm.np();
        let mut mu = 1e-3;
        let mut last = f64::INFINITY;
        for _ in 0..iters {
            let posed = self.fm.pose(lin, st);
            let terms = terms_of(st, &posed);
            let nm = self.evaluate(lin, st, &posed, &terms, true);
            let cost0 = nm.cost;
            let mut accepted = false;
            for _ in 0..8 {
                let a = faer::Mat::<f64>::from_fn(np, np, |i, j| {
                    let h = nm.h[i * np + j];
                    if i == j {
                        h + mu * (h + 1e-6)
                    } else {
                        h
                    }
                });
                let b = faer::Mat::<f64>::from_fn(np, 1, |i, _| -nm.g[i]);
                let Ok(llt) = a.llt(faer::Side::Lower) else {
                    mu *= 10.0;
                    continue;
                };
                let x = llt.solve(&b);
                let delta: Vec<f64> = (0..np).map(|i| x[(i, 0)]).collect();
                let trial = self.fm.apply(lin, st, &posed, &delta);
                let tp = self.fm.pose(lin, &trial);
                let c1 = self.evaluate(lin, &trial, &tp, &terms, false).cost;
                if c1 < cost0 {
                    *st = trial;
                    mu = (mu * 0.3).max(1e-7);
                    accepted = true;
                    last = c1;
                    break;
                }
                mu *= 5.0;
            }
            if !accepted || (cost0 - last) < 1e-5 * cost0 {
                last = last.min(cost0);
                break;
            }
        }
        last
    }

    /// Distances between the scan and a body in the skin topology (metres in, mm out).
    fn residuals(&self, scan: &Scan, p: &[DVec3]) -> Residuals {
        let body = Mesh {
            positions: p.to_vec(),
            faces: self.fm.model.skin.triangles.clone(),
            ..Default::default()
        };
        let bvh = Bvh::new(&body);
        let mut s2b: Vec<f64> = scan
            .samples
            .par_iter()
            .map(|&i| bvh.closest_point(scan.mesh.positions[i]).distance * MM)
            .collect();
        let b2s: Vec<f64> = (0..p.len())
            .into_par_iter()
            .filter(|&v| !self.fm.cavity[v])
            .map(|v| scan.bvh.closest_point(p[v]).distance * MM)
            .collect();
        let covered: Vec<f64> = b2s.iter().copied().filter(|&d| d <= 30.0).collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        Residuals {
            scan_to_body_mean_mm: mean(&s2b),
            scan_to_body_median_mm: quantile(&mut s2b, 0.5),
            scan_to_body_p95_mm: quantile(&mut s2b, 0.95),
            body_to_scan_mean_mm: mean(&covered),
            body_uncovered: 1.0 - covered.len() as f64 / b2s.len().max(1) as f64,
        }
    }

    /// Per-vertex offsets: minimise `Σ W_i |p_i + d_i − t_i|² + λ Σ_edges |d_i − d_j|²` with
    /// `t_i` the projections onto the scan's tangent planes (both directions), three rounds
    /// of shrinking reach (60, 30, 15 mm)
    /// (non-rigid ICP with a membrane term, Amberg et al. 2007 in its simplest form).
    fn offsets(&self, scan: &Scan, p0: &[DVec3], lambda: f64) -> Result<Vec<DVec3>> {
        let tris = &self.fm.model.skin.triangles;
        let n = p0.len();
        let (col_ptr, row_idx, deg) = adjacency(n, tris);
        let mut p = p0.to_vec();
        for dmax in [0.06, 0.03, 0.015] {
            let body = Mesh {
                positions: p.clone(),
                faces: tris.clone(),
                ..Default::default()
            };
            let vn = body.vertex_normals();
            let mut w = vec![0.0; n];
            let mut target = vec![DVec3::ZERO; n];
            for v in 0..n {
                if self.fm.cavity[v] {
                    continue;
                }
                if let Some(h) = scan.bvh.closest_point_within(p[v], dmax) {
                    let nq = scan.face_normals[h.point.face as usize];
                    if nq.dot(vn[v]).abs() > 0.5 {
                        w[v] += 1.0;
                        target[v] += p[v] + nq * nq.dot(h.position - p[v]);
                    }
                }
            }
            let open = Mesh {
                positions: p.clone(),
                faces: self.open_tris.clone(),
                ..Default::default()
            };
            let bvh = Bvh::new(&open);
            for &i in &scan.samples {
                let q = scan.mesh.positions[i];
                let Some(h) = bvh.closest_point_within(q, dmax) else {
                    continue;
                };
                let nf = open.face_normal(h.point.face as usize);
                if nf.dot(scan.vertex_normals[i]).abs() < 0.5 {
                    continue;
                }
                let shift = nf * nf.dot(q - h.position);
                let tri = self.open_tris[h.point.face as usize];
                for k in 0..3 {
                    let b = h.point.bary[k];
                    let v = tri[k] as usize;
                    w[v] += b;
                    target[v] += (p[v] + shift) * b;
                }
            }
            // (W + λL + εI) d = W (t − p), with t accumulated as Σ w·t
            let mut val = vec![0.0; row_idx.len()];
            for j in 0..n {
                for k in col_ptr[j]..col_ptr[j + 1] {
                    let i = row_idx[k];
                    val[k] = if i == j {
                        w[j] + lambda * deg[j] as f64 + 1e-3
                    } else {
                        -lambda
                    };
                }
            }
            let a = faer::sparse::SparseColMat::new(
                faer::sparse::SymbolicSparseColMat::new_checked(
                    n,
                    n,
                    col_ptr.clone(),
                    None,
                    row_idx.clone(),
                ),
                val,
            );
            let chol = bodymark_spectral::cholesky::SparseCholesky::new(&a, "fit offsets")
                .map_err(|e| Error::Model(e.to_string()))?;
            let mut rhs = faer::Mat::<f64>::from_fn(n, 3, |v, c| {
                if w[v] > 0.0 {
                    (target[v] - p[v] * w[v])[c]
                } else {
                    0.0
                }
            });
            chol.solve_in_place(rhs.as_mut());
            for (v, x) in p.iter_mut().enumerate() {
                *x += DVec3::new(rhs[(v, 0)], rhs[(v, 1)], rhs[(v, 2)]);
            }
        }
        Ok(p)
    }
}

/// A landmark's position on a skin vertex array.
pub fn landmark_position(fm: &FitModel, p: &[DVec3], l: usize) -> DVec3 {
    let lm = &fm.landmarks[l];
    let tri = fm.model.skin.triangles[lm.point.face as usize];
    (0..3).map(|k| p[tri[k] as usize] * lm.point.bary[k]).sum()
}

/// Symmetric adjacency pattern with the diagonal (sorted columns) and vertex degrees.
fn adjacency(n: usize, tris: &[[u32; 3]]) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mut nb: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            nb[a].push(b);
            nb[b].push(a);
        }
    }
    let mut col_ptr = vec![0];
    let mut rows = Vec::new();
    let mut deg = Vec::with_capacity(n);
    for mut l in nb {
        l.sort_unstable();
        l.dedup();
        deg.push(l.len() - 1);
        rows.extend(l);
        col_ptr.push(rows.len());
    }
    (col_ptr, rows, deg)
}

/// Where a fitted landmark lands on the scan.
#[derive(Debug, Clone, Copy)]
pub struct ProjectedLandmark {
    /// Landmark index (into the fitted model's table).
    pub index: usize,
    /// Point on the scan.
    pub point: SurfacePoint,
    /// Its position (mesh units).
    pub position: DVec3,
    /// The landmark on the fitted body (mesh units).
    pub fitted: DVec3,
    /// Distance from the fitted body's landmark to the scan (mesh units).
    pub distance: f64,
}

/// Project the fitted body's landmarks onto the scan (closest point).
pub fn project_landmarks(fm: &FitModel, fitted: &Fitted, scan: &Mesh) -> Vec<ProjectedLandmark> {
    let bvh = Bvh::new(scan);
    (0..fm.landmarks.len())
        .filter_map(|l| {
            let x = fitted.mesh.point_at(&fm.landmarks[l].point);
            let h = bvh.try_closest_point(x)?;
            Some(ProjectedLandmark {
                index: l,
                point: h.point,
                position: h.position,
                fitted: x,
                distance: h.distance,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    /// A unit sphere with the faces around vertex 0 taken out (one hole), and its vertex 0.
    fn holed_sphere() -> (Mesh, DVec3) {
        let s = shapes::icosphere(1.0, 3);
        let faces = s
            .faces
            .iter()
            .copied()
            .filter(|f| !f.contains(&0))
            .collect();
        (
            Mesh {
                positions: s.positions.clone(),
                faces,
                ..Default::default()
            },
            s.positions[0],
        )
    }

    #[test]
    fn pairs_on_a_holes_rim_are_told_apart() {
        let (mesh, centre) = holed_sphere();
        let scan = Scan::new(mesh, 10_000);
        assert_eq!(scan.rim_vertices.iter().filter(|&&r| r).count(), 5);
        // the closest scan point to the hole's centre is on its rim
        let h = scan.bvh.closest_point(centre * 1.01);
        assert!(scan.on_rim(&h.point));
        // the opposite side's closest point is inside a face
        let h = scan.bvh.closest_point(-centre * 1.01);
        assert!(!scan.on_rim(&h.point));
        // a face's side on the rim: its midpoint
        let f = (0..scan.mesh.face_count())
            .find(|&f| scan.rim_sides[f].iter().any(|&r| r))
            .unwrap();
        let k = scan.rim_sides[f].iter().position(|&r| r).unwrap();
        let mut bary = [0.0; 3];
        bary[k] = 0.5;
        bary[(k + 1) % 3] = 0.5;
        assert!(scan.on_rim(&SurfacePoint {
            face: f as u32,
            bary
        }));
        bary = [1.0 / 3.0; 3];
        assert!(!scan.on_rim(&SurfacePoint {
            face: f as u32,
            bary
        }));
    }

    #[test]
    fn an_inside_out_scan_is_oriented_like_the_body() {
        let body = shapes::icosphere(1.0, 3);
        let (mut mesh, _) = holed_sphere();
        for f in &mut mesh.faces {
            f.swap(1, 2);
        }
        let mut scan = Scan::new(mesh, 10_000);
        // inward normals before
        assert!(scan.vertex_normals[5].dot(scan.mesh.positions[5]) < 0.0);
        scan.orient(&body);
        assert!(scan.signed);
        assert!(scan.vertex_normals[5].dot(scan.mesh.positions[5]) > 0.9);
        let f = 7;
        let c = scan.mesh.faces[f]
            .iter()
            .map(|&v| scan.mesh.positions[v as usize])
            .sum::<DVec3>();
        assert!(scan.face_normals[f].dot(c) > 0.0);
        // signed pairing: a pair facing opposite ways is no longer compatible
        let n = scan.vertex_normals[5];
        assert!(scan.compatible(n, n, 0.5));
        assert!(!scan.compatible(n, -n, 0.5));
        // a scan whose faces disagree (half flipped) keeps unsigned pairing
        let (mut mixed, _) = holed_sphere();
        for f in mixed.faces.iter_mut().step_by(2) {
            f.swap(1, 2);
        }
        let mut scan = Scan::new(mixed, 10_000);
        scan.orient(&body);
        assert!(!scan.signed);
        assert!(scan.compatible(n, -n, 0.5));
    }
}
