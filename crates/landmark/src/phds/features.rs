//! The per-vertex feature vector of paper 000 §3.3, Table 1.

use super::part_frame::{frame_from_parts, PartFrame};
use super::part_heat_diffusion::{PhdsOptions, PhdsSolver};
use crate::boost::DenseMatrix;
use crate::{Error, Result};
use bodymark_data::catalog::PARTS14;
use bodymark_mesh::Mesh;
use bodymark_spectral::mass::lumped_mass;
use serde::{Deserialize, Serialize};

/// One descriptor block of the feature vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum Block {
    /// Part heat diffusion signature: `#pairs × 14` (42 with the paper's three pairs).
    Phds,
    /// Unit vertex normal in the body frame (front, left, up): 3.
    Normal,
}

impl Block {
    /// Every block, in feature order.
    pub const ALL: [Block; 2] = [Block::Phds, Block::Normal];

    /// The name used in settings and reports (`phds`, `normal`).
    pub fn name(self) -> &'static str {
        match self {
            Block::Phds => "phds",
            Block::Normal => "normal",
        }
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
}

impl Default for FeatureSettings {
    fn default() -> Self {
        FeatureSettings {
            blocks: Block::ALL.to_vec(),
            phds: PhdsOptions::default(),
        }
    }
}

impl FeatureSettings {
    /// Width of a block.
    pub fn block_dims(&self, b: Block) -> usize {
        match b {
            Block::Phds => self.phds.ab.len() * PARTS14.len(),
            Block::Normal => 3,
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
    for &block in &settings.blocks {
        let w = settings.block_dims(block);
        match block {
            Block::Phds => {
                let sig =
                    PhdsSolver::new(mesh)?.signature(parts14, PARTS14.len(), &settings.phds)?;
                for v in 0..n {
                    for k in 0..w {
                        data[v * dims + offset + k] = sig[v * w + k] as f32;
                    }
                }
            }
            Block::Normal => {
                let r = frame.to_body();
                for (v, nv) in mesh.vertex_normals().into_iter().enumerate() {
                    let b = r * nv;
                    data[v * dims + offset..v * dims + offset + 3]
                        .copy_from_slice(&[b.x as f32, b.y as f32, b.z as f32]);
                }
            }
        }
        offset += w;
    }
    Ok(VertexFeatures {
        matrix: DenseMatrix::new(data, n, dims)?,
        frame,
    })
}
