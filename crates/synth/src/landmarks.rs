//! The frozen ground-truth landmarks (`data/landmarks.json`, made by
//! [`crate::landmark_rules`]) resolved on the skin surface.

use crate::landmark_rules::FrozenTable;
use crate::model::Surface;
use crate::{Error, Result};
use bodymark_data::catalog::LANDMARKS;
use bodymark_mesh::SurfacePoint;
use glam::DVec3;

/// The frozen table shipped with the crate.
pub const FROZEN_JSON: &str = include_str!("../data/landmarks.json");

/// One landmark on the skin surface.
#[derive(Debug, Clone, PartialEq)]
pub struct SkinLandmark {
    /// Catalog name.
    pub name: &'static str,
    /// The point on a skin triangle.
    pub point: SurfacePoint,
    /// The hm08 vertices and weights it was frozen as.
    pub hm08: Vec<(u32, f64)>,
}

/// Parse the frozen table.
///
/// # Errors
/// [`Error::Asset`] when it does not hold the 44 catalog landmarks in order.
pub fn frozen_table() -> Result<FrozenTable> {
    let t: FrozenTable = serde_json::from_str(FROZEN_JSON)
        .map_err(|e| Error::asset("crates/synth/data/landmarks.json", "json", e.to_string()))?;
    if t.landmarks.len() != LANDMARKS.len()
        || t.landmarks
            .iter()
            .zip(&LANDMARKS)
            .any(|(a, b)| a.name != b.name)
    {
        return Err(Error::asset(
            "crates/synth/data/landmarks.json",
            "landmarks",
            "does not list the 44 catalog landmarks in catalog order",
        ));
    }
    Ok(t)
}

/// Resolve the frozen landmarks on a surface: each anchor becomes a [`SurfacePoint`] on a
/// triangle that holds all of its vertices.
///
/// # Errors
/// [`Error::Asset`] naming the landmark when its vertices are not on one triangle of `surface`.
pub fn resolve(surface: &Surface, table: &FrozenTable) -> Result<Vec<SkinLandmark>> {
    // vertex → triangles
    let mut vt: Vec<Vec<u32>> = vec![Vec::new(); surface.vertex_count()];
    for (f, t) in surface.triangles.iter().enumerate() {
        for &v in t {
            vt[v as usize].push(f as u32);
        }
    }
    let mut out = Vec::with_capacity(table.landmarks.len());
    for (l, def) in table.landmarks.iter().zip(&LANDMARKS) {
        let bad = |m: &str| {
            Error::asset(
                "crates/synth/data/landmarks.json",
                format!("landmark {}", l.name),
                m.to_string(),
            )
        };
        if l.vertices.is_empty() || l.vertices.len() != l.weights.len() {
            return Err(bad("needs as many weights as vertices"));
        }
        let sv: Vec<u32> = l
            .vertices
            .iter()
            .map(|&h| surface.of_hm08.get(h as usize).copied().unwrap_or(u32::MAX))
            .collect();
        if sv.contains(&u32::MAX) {
            return Err(bad("a vertex is not on the skin surface"));
        }
        let face = vt[sv[0] as usize]
            .iter()
            .copied()
            .find(|&f| sv.iter().all(|v| surface.triangles[f as usize].contains(v)))
            .ok_or_else(|| bad("its vertices are not on one triangle"))?;
        let tri = surface.triangles[face as usize];
        let mut bary = [0.0; 3];
        for (v, w) in sv.iter().zip(&l.weights) {
            let k = tri.iter().position(|t| t == v).unwrap();
            bary[k] += w;
        }
        out.push(SkinLandmark {
            name: def.name,
            point: SurfacePoint { face, bary },
            hm08: l
                .vertices
                .iter()
                .copied()
                .zip(l.weights.iter().copied())
                .collect(),
        });
    }
    Ok(out)
}

/// The position of a frozen landmark on a full hm08 vertex array.
pub fn position(l: &SkinLandmark, all: &[DVec3]) -> DVec3 {
    l.hm08.iter().map(|&(v, w)| all[v as usize] * w).sum()
}
