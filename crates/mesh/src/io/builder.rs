//! Accumulates what a reader finds and turns it into a [`Mesh`] plus [`ReadInfo`] counters.

use super::text::parse_error;
use super::ReadInfo;
use crate::{DVec3, Mesh, Result};

/// Polygon soup being read: positions, optional attributes and fan-triangulated faces.
#[derive(Default)]
pub(crate) struct Builder {
    pub positions: Vec<DVec3>,
    pub normals: Option<Vec<DVec3>>,
    pub colors: Option<Vec<[u8; 3]>>,
    pub labels: Option<Vec<i32>>,
    pub faces: Vec<[u32; 3]>,
    /// Polygons read (any corner count).
    pub polygons: usize,
    /// Polygons with more than three corners (fan-triangulated).
    pub triangulated: usize,
    /// Polygons with fewer than three corners (dropped).
    pub short_polygons: usize,
}

impl Builder {
    /// Add a polygon whose indices have already been checked to be in range.
    #[inline]
    pub fn polygon(&mut self, corners: &[u32]) {
        self.polygons += 1;
        match corners.len() {
            0..=2 => self.short_polygons += 1,
            3 => self.faces.push([corners[0], corners[1], corners[2]]),
            n => {
                self.triangulated += 1;
                for k in 1..n - 1 {
                    self.faces.push([corners[0], corners[k], corners[k + 1]]);
                }
            }
        }
    }

    /// Check a position for finiteness, naming the vertex and where it was read.
    #[inline]
    pub fn check_finite(p: DVec3, vertex: usize, location: impl Fn() -> String) -> Result<()> {
        if p.is_finite() {
            Ok(())
        } else {
            Err(parse_error(
                location(),
                format!(
                    "vertex {vertex} has a non-finite coordinate ({}, {}, {}); fix or remove that vertex",
                    p.x, p.y, p.z
                ),
            ))
        }
    }

    /// Finish: build the mesh, check it, and fill the counters of `info`.
    pub fn finish(self, info: &mut ReadInfo) -> Result<Mesh> {
        info.faces = self.polygons;
        info.triangles = self.faces.len();
        info.polygons_triangulated = self.triangulated;
        if self.short_polygons > 0 {
            info.skipped.push(format!(
                "{} polygon(s) with fewer than 3 corners",
                self.short_polygons
            ));
        }
        if self.positions.len() > u32::MAX as usize {
            return Err(parse_error(
                "header",
                format!(
                    "{} vertices is more than bodymark supports ({})",
                    self.positions.len(),
                    u32::MAX
                ),
            ));
        }
        let mesh = Mesh {
            positions: self.positions,
            faces: self.faces,
            normals: self.normals,
            colors: self.colors,
            labels: self.labels,
        };
        mesh.validate()?;
        Ok(mesh)
    }
}
