//! The per-vertex feature vector of paper 000 §3.3, Table 1.

use super::part_frame::{frame_from_parts, PartFrame, PartMoments};
use super::part_heat_diffusion::{PhdsOptions, PhdsSolver};
use super::shape_diameter::{shape_diameter, PAPER_CONES};
use crate::boost::DenseMatrix;
use crate::{Error, Result};
use bodymark_data::catalog::PARTS14;
use bodymark_mesh::{DVec3, Mesh};
use bodymark_spectral::curvature;
use bodymark_spectral::eigen::EigenPairs;
use bodymark_spectral::hks::{hks, HksOptions, TimeSamples};
use bodymark_spectral::mass::lumped_mass;
use bodymark_spectral::sihks::{sihks, SihksOptions};
use bodymark_spectral::wks::{wks, WksOptions};
use bodymark_spectral::LaplaceBeltrami;
use serde::{Deserialize, Serialize};

/// One descriptor block of the feature vector (paper 000, Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum Block {
    /// Part heat diffusion signature: `#pairs × 14` (42 with the paper's three pairs).
    Phds,
    /// Heat kernel signature, 30 automatic times, heat-trace scaled.
    Hks,
    /// Scale-invariant HKS, 30 Fourier magnitudes.
    Sihks,
    /// Wave kernel signature, 30 energies.
    Wks,
    /// Principal curvatures and eight combinations (`bodymark_spectral::curvature`, made
    /// dimensionless): 10.
    Curvature,
    /// Unit vertex normal in the body frame (front, left, up): 3.
    Normal,
    /// Shape diameter at cone angles 40–80° (relative to `√area`): 5.
    Sdf,
    /// Position relative to the vertex's own segment, in the body frame (front, left, up),
    /// over `√(segment area)`: 3. Not in paper 000.
    Position,
    /// Position relative to the torso centroid, in the body frame (front, left, up), over
    /// `√(total area)`: 3. Not in paper 000.
    BodyPosition,
}

impl Block {
    /// Every block, in feature order.
    pub const ALL: [Block; 9] = [
        Block::Phds,
        Block::Hks,
        Block::Sihks,
        Block::Wks,
        Block::Curvature,
        Block::Normal,
        Block::Sdf,
        Block::Position,
        Block::BodyPosition,
    ];

    /// The name used in settings and reports (`phds`, `hks`, `sihks`, `wks`, `curvature`,
    /// `normal`, `sdf`).
    pub fn name(self) -> &'static str {
        match self {
            Block::Phds => "phds",
            Block::Hks => "hks",
            Block::Sihks => "sihks",
            Block::Wks => "wks",
            Block::Curvature => "curvature",
            Block::Normal => "normal",
            Block::Sdf => "sdf",
            Block::Position => "position",
            Block::BodyPosition => "body-position",
        }
    }

    /// Whether the block needs the Laplace–Beltrami eigenpairs.
    pub fn spectral(self) -> bool {
        matches!(self, Block::Hks | Block::Sihks | Block::Wks)
    }

    /// Parse a block name.
    ///
    /// # Errors
    /// [`Error::Training`] naming the known blocks.
    pub fn parse(s: &str) -> Result<Block> {
        Block::ALL
            .into_iter()
            .find(|b| b.name() == s)
            .ok_or_else(|| {
                Error::Training(format!(
                    "unknown descriptor '{s}'; known: {}",
                    Block::ALL.map(Block::name).join(", ")
                ))
            })
    }
}

/// Which descriptors make the feature vector, and their settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureSettings {
    /// The blocks, in feature order.
    pub blocks: Vec<Block>,
    /// PHDS settings.
    pub phds: PhdsOptions,
    /// Laplace–Beltrami eigenpairs for HKS, SI-HKS and WKS. Default 100.
    pub eigenpairs: usize,
    /// Dimensions of each spectral block. Default 30.
    pub spectral_dims: usize,
    /// SDF cone angles, degrees. Default 40, 50, 60, 70, 80.
    pub sdf_cones: Vec<f64>,
    /// Normals in the mesh's own coordinates instead of the body frame (the "unaligned"
    /// column of paper 000, Table 5). Default `false`.
    #[serde(default)]
    pub world_normals: bool,
}

impl Default for FeatureSettings {
    fn default() -> Self {
        FeatureSettings {
            blocks: Block::ALL.to_vec(),
            phds: PhdsOptions::default(),
            eigenpairs: 100,
            spectral_dims: 30,
            sdf_cones: PAPER_CONES.to_vec(),
            world_normals: false,
        }
    }
}

impl FeatureSettings {
    /// Width of a block.
    pub fn block_dims(&self, b: Block) -> usize {
        match b {
            Block::Phds => self.phds.ab.len() * PARTS14.len(),
            Block::Hks | Block::Sihks | Block::Wks => self.spectral_dims,
            Block::Curvature => 10,
            Block::Normal | Block::Position | Block::BodyPosition => 3,
            Block::Sdf => self.sdf_cones.len(),
        }
    }

    /// Total feature dimension.
    pub fn dims(&self) -> usize {
        self.blocks.iter().map(|&b| self.block_dims(b)).sum()
    }

    /// The block of every feature column.
    pub fn column_blocks(&self) -> Vec<Block> {
        self.blocks
            .iter()
            .flat_map(|&b| std::iter::repeat_n(b, self.block_dims(b)))
            .collect()
    }
}

/// The features of one working mesh and what they were computed from.
#[derive(Debug, Clone)]
pub struct VertexFeatures {
    /// `#V × dims` features.
    pub matrix: DenseMatrix,
    /// The body frame the orientation-dependent blocks use.
    pub frame: PartFrame,
    /// Seconds spent on each part (`eigenpairs`, then each block by name).
    pub timings: Vec<(&'static str, f64)>,
}

/// Compute the feature vector of every vertex of a working mesh with `parts14` labels.
///
/// # Errors
/// [`Error::Input`] when no body frame can be made from the labels (head, torso or the
/// left/right limbs missing) or a descriptor fails.
pub fn vertex_features(
    mesh: &Mesh,
    parts14: &[i32],
    settings: &FeatureSettings,
) -> Result<VertexFeatures> {
    vertex_features_with(mesh, parts14, settings, None)
}

/// [`vertex_features`] with Laplace–Beltrami eigenpairs of `mesh` computed elsewhere (e.g. by
/// the segmenter on the same working mesh; cotangent Laplacian and lumped mass). They are used
/// when there are at least `settings.eigenpairs` of them for this mesh's vertex count, and
/// computed otherwise.
///
/// # Errors
/// As [`vertex_features`].
pub fn vertex_features_with(
    mesh: &Mesh,
    parts14: &[i32],
    settings: &FeatureSettings,
    eigenpairs: Option<EigenPairs>,
) -> Result<VertexFeatures> {
    let n = mesh.vertex_count();
    if parts14.len() != n {
        return Err(Error::Input(format!(
            "{} part labels for a mesh of {n} vertices",
            parts14.len()
        )));
    }
    let areas = lumped_mass(mesh);
    let frame = frame_from_parts(mesh, parts14, &areas).ok_or_else(|| {
        Error::Input(
            "no body frame: the segmentation has no head, no torso, or no left/right limbs".into(),
        )
    })?;
    let dims = settings.dims();
    let mut data = vec![0f32; n * dims];
    let mut offset = 0;
    let total_area: f64 = areas.iter().sum();
    let scale = total_area.sqrt();
    let normals = mesh.vertex_normals();
    let mut timings = Vec::new();
    let mut clock = std::time::Instant::now();
    let mut lb = None;
    if settings.blocks.iter().any(|b| b.spectral()) {
        let mut op = LaplaceBeltrami::new(mesh);
        let k = settings.eigenpairs.min(n.saturating_sub(1)).max(2);
        match eigenpairs {
            Some(p) if p.len() >= k && p.vectors.nrows() == n => op
                .set_eigenpairs(p)
                .map_err(|e| Error::Input(format!("Laplace–Beltrami eigenpairs: {e}")))?,
            // The segmenter's solve, with its fallbacks (looser tolerances, then the robust
            // Laplacian) for meshes on which the strict solve does not converge.
            _ => op
                .set_eigenpairs(
                    bodymark_segment::descriptors::eigenpairs(mesh, k, true)
                        .map_err(|e| Error::Input(format!("Laplace–Beltrami eigenpairs: {e}")))?,
                )
                .map_err(|e| Error::Input(format!("Laplace–Beltrami eigenpairs: {e}")))?,
        }
        lb = Some((op, k));
        timings.push(("eigenpairs", clock.elapsed().as_secs_f64()));
        clock = std::time::Instant::now();
    }
    let mut put = |offset: usize, w: usize, value: &dyn Fn(usize, usize) -> f64| {
        for v in 0..n {
            for k in 0..w {
                data[v * dims + offset + k] = value(v, k) as f32;
            }
        }
    };
    for &block in &settings.blocks {
        let w = settings.block_dims(block);
        match block {
            Block::Hks | Block::Sihks | Block::Wks => {
                let (op, k) = lb.as_ref().expect("eigenpairs computed");
                let spectrum = op.spectrum(*k).expect("cached");
                let m = match block {
                    Block::Hks => hks(
                        spectrum,
                        &HksOptions {
                            times: TimeSamples::Auto { count: w },
                            ..Default::default()
                        },
                    ),
                    Block::Sihks => sihks(
                        spectrum,
                        &SihksOptions {
                            frequencies: w,
                            ..Default::default()
                        },
                    ),
                    _ => wks(
                        spectrum,
                        &WksOptions {
                            energies: w,
                            ..Default::default()
                        },
                    ),
                };
                // HKS and WKS: log of the scaled values (they span decades).
                let log = block != Block::Sihks;
                put(offset, w, &|v, j| {
                    let x = if j < m.ncols() { m[(v, j)] } else { 0.0 };
                    if log {
                        x.max(1e-12).ln()
                    } else {
                        x
                    }
                });
            }
            Block::Curvature => {
                // bodymark_spectral's ten curvature descriptors, made dimensionless with the
                // length √area (columns k1, k2, mean, gaussian, shape index, curvedness,
                // log curvedness, anisotropy, |k1|+|k2|, bending).
                let c = curvature::descriptors(mesh);
                const POWER: [i32; 10] = [1, 1, 1, 2, 0, 1, 0, 1, 1, 2];
                put(offset, w, &|v, j| c[(v, j)] * scale.powi(POWER[j]));
            }
            Block::Sdf => {
                let s = shape_diameter(mesh, &normals, &settings.sdf_cones);
                put(offset, w, &|v, j| s[v][j] / scale);
            }
            Block::Phds => {
                let sig =
                    PhdsSolver::new(mesh)?.signature(parts14, PARTS14.len(), &settings.phds)?;
                put(offset, w, &|v, k| sig[v * w + k]);
            }
            Block::Position => {
                let r = frame.to_body();
                let parts = PartMoments::new(mesh, parts14, &areas);
                let rel: Vec<DVec3> = (0..n)
                    .map(|v| {
                        let l = usize::try_from(parts14[v]).unwrap_or(usize::MAX);
                        match parts.centroid(l) {
                            Some(c) => r * (mesh.positions[v] - c) / parts.area[l].sqrt(),
                            None => DVec3::ZERO,
                        }
                    })
                    .collect();
                put(offset, w, &|v, j| rel[v][j]);
            }
            Block::BodyPosition => {
                let r = frame.to_body();
                let rel: Vec<DVec3> = mesh
                    .positions
                    .iter()
                    .map(|&p| r * (p - frame.origin) / scale)
                    .collect();
                put(offset, w, &|v, j| rel[v][j]);
            }
            Block::Normal => {
                let r = if settings.world_normals {
                    bodymark_mesh::DMat3::IDENTITY
                } else {
                    frame.to_body()
                };
                let b: Vec<DVec3> = normals.iter().map(|&nv| r * nv).collect();
                put(offset, w, &|v, j| b[v][j]);
            }
        }
        offset += w;
        timings.push((block.name(), clock.elapsed().as_secs_f64()));
        clock = std::time::Instant::now();
    }
    Ok(VertexFeatures {
        matrix: DenseMatrix::new(data, n, dims)?,
        frame,
        timings,
    })
}
