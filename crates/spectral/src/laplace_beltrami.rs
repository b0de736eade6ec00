//! The Laplace–Beltrami operator of a mesh with its mass matrix and cached eigenpairs.

use crate::eigen::{eigs_smallest, EigenOptions, EigenPairs, Spectrum};
use crate::laplacian::{cotan_laplacian, robust_laplacian, RobustOptions};
use crate::mass::lumped_mass;
use crate::sparse::SparseMatrix;
use crate::{Error, Result};
use bodymark_mesh::Mesh;

/// The discrete Laplace–Beltrami operator of a mesh: stiffness matrix `L` (PSD), lumped mass
/// `M`, and the smallest eigenpairs of `Lφ = λMφ`, computed on first use and cached.
///
/// # Example
/// ```
/// use bodymark_spectral::LaplaceBeltrami;
/// let mesh = bodymark_mesh::shapes::icosphere(1.0, 3);
/// let mut lb = LaplaceBeltrami::new(&mesh);
/// let spectrum = lb.eigenpairs(10).unwrap();
/// assert_eq!(spectrum.len(), 10);
/// // A smaller request reuses the cache.
/// assert_eq!(lb.eigenpairs(4).unwrap().len(), 4);
/// ```
#[derive(Debug, Clone)]
pub struct LaplaceBeltrami {
    /// `#V × #V` positive semi-definite stiffness matrix.
    pub laplacian: SparseMatrix,
    /// `#V` lumped vertex areas.
    pub mass: Vec<f64>,
    /// Options for the eigensolver.
    pub options: EigenOptions,
    cache: Option<EigenPairs>,
}

impl LaplaceBeltrami {
    /// Cotangent Laplacian and barycentric lumped mass of `mesh`.
    pub fn new(mesh: &Mesh) -> Self {
        Self::from_parts(cotan_laplacian(mesh), lumped_mass(mesh))
    }

    /// The tufted intrinsic Delaunay Laplacian and mass of `mesh`
    /// ([`crate::laplacian::robust_laplacian`]), for non-manifold or badly triangulated meshes.
    ///
    /// # Errors
    /// As [`robust_laplacian`].
    pub fn robust(mesh: &Mesh) -> Result<Self> {
        let r = robust_laplacian(mesh, &RobustOptions::default())?;
        Ok(Self::from_parts(r.laplacian, r.mass))
    }

    /// Wrap an existing stiffness matrix and lumped mass.
    ///
    /// # Panics
    /// If the sizes disagree.
    pub fn from_parts(laplacian: SparseMatrix, mass: Vec<f64>) -> Self {
        assert_eq!(laplacian.nrows(), mass.len(), "one mass entry per row of L");
        LaplaceBeltrami {
            laplacian,
            mass,
            options: EigenOptions::default(),
            cache: None,
        }
    }

    /// Replace the eigensolver options (drops the cache).
    pub fn with_options(mut self, options: EigenOptions) -> Self {
        self.options = options;
        self.cache = None;
        self
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.mass.len()
    }

    /// Total area `Σ M_ii`.
    pub fn area(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// The `k` smallest eigenpairs, computing them unless at least `k` are cached.
    ///
    /// # Errors
    /// As [`eigs_smallest`].
    pub fn eigenpairs(&mut self, k: usize) -> Result<Spectrum<'_>> {
        let have = self.cache.as_ref().map_or(0, |c| c.len());
        if have < k {
            self.cache = Some(eigs_smallest(
                &self.laplacian,
                &self.mass,
                k,
                &self.options,
            )?);
        }
        Ok(self
            .cache
            .as_ref()
            .expect("cache filled")
            .spectrum()
            .first(k))
    }

    /// Make sure at least `k` eigenpairs are cached (computing them if needed); read them with
    /// [`Self::spectrum`] while still borrowing `L` and `M` immutably.
    ///
    /// # Errors
    /// As [`eigs_smallest`].
    pub fn ensure_eigenpairs(&mut self, k: usize) -> Result<()> {
        self.eigenpairs(k).map(|_| ())
    }

    /// The first `k` cached eigenpairs, or `None` when fewer are cached.
    pub fn spectrum(&self, k: usize) -> Option<Spectrum<'_>> {
        self.cache
            .as_ref()
            .filter(|c| c.len() >= k)
            .map(|c| c.spectrum().first(k))
    }

    /// The cached eigenpairs, if any.
    pub fn cached(&self) -> Option<&EigenPairs> {
        self.cache.as_ref()
    }

    /// Put eigenpairs computed elsewhere into the cache.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] when their vertex count differs.
    pub fn set_eigenpairs(&mut self, pairs: EigenPairs) -> Result<()> {
        if pairs.vectors.nrows() != self.vertex_count() {
            return Err(Error::DimensionMismatch {
                what: "eigenvectors",
                got: pairs.vectors.nrows(),
                expected: self.vertex_count(),
            });
        }
        self.cache = Some(pairs);
        Ok(())
    }
}
