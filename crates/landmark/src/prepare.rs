//! The per-scan preparation every method receives: working mesh and back-map, segments, body
//! frame and Laplace–Beltrami eigenpairs, computed once per scan.
//!
//! A method says what it needs with [`crate::Landmarker::preparation`] and works on a
//! [`PreparedBody`] in [`crate::Landmarker::predict_prepared`]; two methods that ask for the
//! same [`PrepareOptions`] (as `phds` and `heatkp` do by default) share one preparation, so the
//! segmenter, the frame and the eigensolver run once for both. Derived quantities that not
//! every method needs (geodesic diameter, the input's BVH for the back-map) are computed on
//! first use and cached.

use crate::phds::working_mesh::{BackMap, WorkingMesh};
use crate::{Error, Result, StageTime};
use bodymark_mesh::Mesh;
use bodymark_spectral::eigen::EigenPairs;
use std::sync::OnceLock;
use std::time::Instant;

/// What a method needs prepared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PrepareOptions {
    /// Vertex count the working mesh is resampled to (paper 000: 2048).
    pub working_vertices: usize,
    /// Laplace–Beltrami eigenpairs of the working mesh to keep (0: none).
    pub eigenpairs: usize,
    /// Cap the scan's holes before the resampling ([`WorkingMesh::with_fill`]; default off:
    /// the models were trained on open meshes).
    pub fill_holes: bool,
}

impl Default for PrepareOptions {
    fn default() -> Self {
        PrepareOptions {
            working_vertices: 2048,
            eigenpairs: 100,
            fill_holes: false,
        }
    }
}

impl PrepareOptions {
    /// Whether a body prepared with `self` serves a method that asks for `need`: the same
    /// working resolution, at least as many eigenpairs and the same hole filling.
    pub fn serves(&self, need: &PrepareOptions) -> bool {
        self.working_vertices == need.working_vertices
            && self.eigenpairs >= need.eigenpairs
            && self.fill_holes == need.fill_holes
    }

    /// The options that serve both `self` and `other` when they share a working resolution
    /// and the hole filling.
    pub fn union(&self, other: &PrepareOptions) -> Option<PrepareOptions> {
        (self.working_vertices == other.working_vertices && self.fill_holes == other.fill_holes)
            .then(|| PrepareOptions {
                working_vertices: self.working_vertices,
                eigenpairs: self.eigenpairs.max(other.eigenpairs),
                fill_holes: self.fill_holes,
            })
    }
}

/// A scan prepared for the landmarkers.
pub struct PreparedBody<'a> {
    /// The input mesh (landmarks are placed on its surface).
    pub input: &'a Mesh,
    /// What was prepared.
    pub options: PrepareOptions,
    /// The working mesh (repaired, resampled; input coordinates and units).
    pub working: WorkingMesh,
    /// The embedded segmenter's result on [`PreparedBody::working`]'s mesh: `parts14` per
    /// working vertex, body frame (input coordinates), confidences and warnings.
    pub segmentation: bodymark_segment::Segmentation,
    /// Seconds the segmentation took (without the eigenpairs' share, which is inside it).
    pub segment_s: f64,
    /// Seconds the resampling took.
    pub resample_s: f64,
    eigenpairs: Option<EigenPairs>,
    extra_eigenpairs: OnceLock<std::result::Result<EigenPairs, String>>,
    diameter: OnceLock<f64>,
    back: OnceLock<BackMap>,
    neighbours: OnceLock<Vec<Vec<u32>>>,
}

impl std::fmt::Debug for PreparedBody<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PreparedBody")
            .field("options", &self.options)
            .field("input_vertices", &self.input.vertex_count())
            .field("working_vertices", &self.working.mesh.vertex_count())
            .field("eigenpairs", &self.eigenpairs.as_ref().map(|p| p.len()))
            .finish()
    }
}

impl<'a> PreparedBody<'a> {
    /// Resample `input` to the working mesh, segment it with the embedded segmenter (which
    /// computes the eigenpairs and hands `options.eigenpairs` of them over) and keep it all.
    ///
    /// # Errors
    /// [`Error::Input`] for empty or tiny meshes and meshes the segmenter rejects.
    pub fn new(input: &'a Mesh, options: PrepareOptions) -> Result<PreparedBody<'a>> {
        let t = Instant::now();
        let working = WorkingMesh::with_fill(input, options.working_vertices, options.fill_holes)?;
        let resample_s = t.elapsed().as_secs_f64();
        Self::from_working(input, options, working, resample_s)
    }

    /// [`PreparedBody::new`] from a working mesh already made from `input` with `options`
    /// ([`WorkingMesh::with_fill`], which took `resample_s` seconds), for a caller that looks at
    /// the working mesh before paying for the segmentation.
    ///
    /// # Errors
    /// As [`PreparedBody::new`].
    pub fn from_working(
        input: &'a Mesh,
        options: PrepareOptions,
        working: WorkingMesh,
        resample_s: f64,
    ) -> Result<PreparedBody<'a>> {
        let mut segmenter = bodymark_segment::Segmenter::default_model()
            .map_err(|e| Error::Other(format!("the embedded segmenter: {e}")))?;
        let t = Instant::now();
        let mut so = segmenter.options().clone();
        so.keep_eigenpairs = options.eigenpairs;
        segmenter.set_options(so);
        let mut segmentation = segmenter
            .segment_working(&working.mesh)
            .map_err(crate::phds::segment_error)?;
        let segment_s = t.elapsed().as_secs_f64();
        // The segmenter's working mesh is this one with its vertices re-numbered (it keeps the
        // largest component as a sub-mesh); its `input_vertex` says which of ours each of its
        // vertices is, so its eigenvectors are ours with the rows permuted.
        let theirs = segmentation.working.eigenpairs.take();
        let eigenpairs = theirs.and_then(|p| {
            let n = working.mesh.vertex_count();
            let sw = &segmentation.working;
            if sw.mesh.vertex_count() != n || p.vectors.nrows() != n {
                return None;
            }
            let mut ours_to_theirs = vec![u32::MAX; n];
            for (theirs, ours) in sw.input_vertex.iter().enumerate() {
                let o = (*ours)? as usize;
                if o >= n || ours_to_theirs[o] != u32::MAX {
                    return None;
                }
                ours_to_theirs[o] = theirs as u32;
            }
            // Every vertex mapped, and not moved (the segmenter moves spike vertices back).
            if ours_to_theirs.iter().enumerate().any(|(o, &t)| {
                t == u32::MAX || sw.mesh.positions[t as usize] != working.mesh.positions[o]
            }) {
                return None;
            }
            let vectors = bodymark_spectral::faer::Mat::<f64>::from_fn(n, p.len(), |r, c| {
                p.vectors[(ours_to_theirs[r] as usize, c)]
            });
            Some(EigenPairs { vectors, ..p })
        });
        log::debug!(
            "prepare: the segmenter's eigenpairs {}",
            if eigenpairs.is_some() {
                "are shared"
            } else {
                "cannot be shared (another mesh)"
            }
        );
        Ok(PreparedBody {
            input,
            options,
            working,
            segmentation,
            segment_s,
            resample_s,
            eigenpairs,
            extra_eigenpairs: OnceLock::new(),
            diameter: OnceLock::new(),
            back: OnceLock::new(),
            neighbours: OnceLock::new(),
        })
    }

    /// The working mesh.
    pub fn mesh(&self) -> &Mesh {
        &self.working.mesh
    }

    /// `parts14` label of every working vertex (`-1`: none).
    pub fn parts14(&self) -> &[i32] {
        &self.segmentation.parts14
    }

    /// The eigenpairs the segmenter handed over, if it kept this working mesh.
    pub fn shared_eigenpairs(&self) -> Option<&EigenPairs> {
        self.eigenpairs.as_ref()
    }

    /// At least `k` eigenpairs of the working mesh (cotangent Laplacian, lumped mass): the
    /// segmenter's when there are enough, else solved once here and cached.
    ///
    /// # Errors
    /// [`Error::Input`] when the eigensolver fails on this mesh.
    pub fn eigenpairs(&self, k: usize) -> Result<&EigenPairs> {
        if let Some(p) = &self.eigenpairs {
            if p.len() >= k {
                return Ok(p);
            }
        }
        let r = self.extra_eigenpairs.get_or_init(|| {
            bodymark_segment::descriptors::eigenpairs(&self.working.mesh, k, true)
                .map_err(|e| e.to_string())
        });
        match r {
            Ok(p) if p.len() >= k.min(self.working.mesh.vertex_count().saturating_sub(1)) => Ok(p),
            Ok(p) => Err(Error::Input(format!(
                "Laplace–Beltrami eigenpairs: {} cached, {k} asked for",
                p.len()
            ))),
            Err(m) => Err(Error::Input(format!("Laplace–Beltrami eigenpairs: {m}"))),
        }
    }

    /// Geodesic diameter of the working mesh (two Dijkstra sweeps on the edge graph; its
    /// units).
    pub fn diameter(&self) -> f64 {
        *self
            .diameter
            .get_or_init(|| crate::phds::approximate_diameter(&self.working.mesh))
    }

    /// Projection of working-mesh points onto the input surface.
    pub fn back_map(&self) -> &BackMap {
        self.back.get_or_init(|| BackMap::new(self.input))
    }

    /// Edge neighbours of every working vertex.
    pub fn neighbours(&self) -> &[Vec<u32>] {
        self.neighbours.get_or_init(|| {
            bodymark_mesh::topology::vertex_neighbours(
                &self.working.mesh.faces,
                self.working.mesh.vertex_count(),
            )
        })
    }

    /// The `resample` and `segment` stage times (the segment stage is 0 here: methods add
    /// [`PreparedBody::segment_s`] when they fold the segmentation in).
    pub fn timings(&self) -> Vec<StageTime> {
        vec![
            StageTime {
                stage: "resample".into(),
                seconds: self.resample_s,
            },
            StageTime {
                stage: "segment".into(),
                seconds: 0.0,
            },
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_serve_and_unite() {
        let a = PrepareOptions::default();
        let b = PrepareOptions {
            eigenpairs: 50,
            ..a
        };
        assert!(a.serves(&b));
        assert!(!b.serves(&a));
        assert_eq!(b.union(&a), Some(a));
        let c = PrepareOptions {
            working_vertices: 4096,
            ..a
        };
        assert!(!a.serves(&c));
        assert_eq!(a.union(&c), None);
        // a body prepared with its holes capped serves only methods that ask for that
        let d = PrepareOptions {
            fill_holes: true,
            ..a
        };
        assert!(!a.serves(&d) && !d.serves(&a));
        assert!(d.serves(&d));
        assert_eq!(a.union(&d), None);
    }
}
