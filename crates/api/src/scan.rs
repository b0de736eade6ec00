//! Scans as users hold them: a mesh, or a point cloud that is first turned into a surface
//! (`bodymark_cloud`), with the way back from that surface to the input points.

use anyhow::Context;
use bodymark_cloud::{CloudReport, PointIndex, ReconstructOptions};
use bodymark_data::format::LandmarkFile;
use bodymark_mesh::io::{CloudInfo, PointCloud};
use bodymark_mesh::{DVec3, Mesh};
use std::path::Path;

/// A point cloud and the surface made from it.
pub struct CloudScan {
    /// The points as read.
    pub points: PointCloud,
    /// What the reader found.
    pub info: CloudInfo,
    /// What the reconstruction did.
    pub report: CloudReport,
    index: PointIndex,
}

impl CloudScan {
    /// The input point nearest to `p`: its index and its distance.
    pub fn nearest_point(&self, p: DVec3) -> (usize, f64) {
        self.index.nearest(p)
    }
}

/// A scan ready for every command: the surface to work on and, for a point cloud, the cloud
/// it was made from.
pub struct Scan {
    /// The surface: the mesh as read, or the surface reconstructed from the cloud.
    pub mesh: Mesh,
    /// The point cloud, when the file held points only.
    pub cloud: Option<CloudScan>,
}

impl Scan {
    /// A mesh.
    pub fn from_mesh(mesh: Mesh) -> Self {
        Self { mesh, cloud: None }
    }

    /// Reconstruct a surface from `points` (`origin` names them in messages).
    ///
    /// # Errors
    /// When the points cannot make a surface (too few, flat, no consistent normals).
    pub fn from_cloud(
        points: PointCloud,
        info: CloudInfo,
        opts: &ReconstructOptions,
        origin: &str,
    ) -> anyhow::Result<Self> {
        let r = bodymark_cloud::reconstruct(&points.positions, points.normals.as_deref(), opts)
            .with_context(|| {
                format!(
                    "{origin}: cannot make a surface from its {} points",
                    points.positions.len()
                )
            })?;
        let index = PointIndex::new(&points.positions)
            .with_context(|| format!("{origin}: cannot index its points"))?;
        Ok(Self {
            mesh: r.mesh,
            cloud: Some(CloudScan {
                points,
                info,
                report: r.report,
                index,
            }),
        })
    }

    /// [`Scan::from_cloud`] with the default reconstruction, named by the file it came from.
    ///
    /// # Errors
    /// As [`Scan::from_cloud`].
    pub fn from_cloud_file(
        points: PointCloud,
        info: CloudInfo,
        path: &Path,
    ) -> anyhow::Result<Self> {
        Self::from_cloud(
            points,
            info,
            &ReconstructOptions::default(),
            &path.display().to_string(),
        )
    }

    /// Whether the scan was a point cloud.
    pub fn is_cloud(&self) -> bool {
        self.cloud.is_some()
    }

    /// Move every landmark of `file` (placed on [`Scan::mesh`]) to the nearest input point,
    /// with that point's index as its `vertex`, and record the reconstruction in the file
    /// (`point_cloud`: points, normals' source, grid cell, distances moved). A landmark
    /// farther than [`crate::detect::NOT_VISIBLE_FRACTION`] of the diagonal from every point
    /// (on the fill over a part the scanner did not see) goes to `not_visible` instead. A mesh
    /// scan is left as it is.
    pub fn place_on_points(&self, file: &mut LandmarkFile) {
        let Some(c) = &self.cloud else {
            return;
        };
        // Farther than this from every input point, a landmark is on the reconstruction's
        // fill over what the scanner did not see.
        let limit = bodymark_mesh::Aabb::from_points(&c.points.positions)
            .map_or(f64::INFINITY, |b| {
                crate::detect::NOT_VISIBLE_FRACTION * b.diagonal()
            });
        let mut moved = Vec::with_capacity(file.landmarks.len());
        let mut unseen = Vec::new();
        file.landmarks.retain_mut(|l| {
            let (i, d) = c.nearest_point(DVec3::from_array(l.position));
            if d > limit {
                unseen.push(serde_json::json!({"name": l.name, "reason": "no input point near it", "off_scan": d}));
                return false;
            }
            l.position = c.points.positions[i].to_array();
            l.vertex = Some(i as u32);
            moved.push(d);
            true
        });
        let max = moved.iter().copied().fold(0.0, f64::max);
        let mean = if moved.is_empty() {
            0.0
        } else {
            moved.iter().sum::<f64>() / moved.len() as f64
        };
        if !unseen.is_empty() {
            let names: Vec<String> = unseen
                .iter()
                .filter_map(|u| u["name"].as_str().map(String::from))
                .collect();
            let list = file
                .extra
                .entry("not_visible".to_string())
                .or_insert_with(|| serde_json::Value::Array(Vec::new()));
            if let Some(a) = list.as_array_mut() {
                a.extend(unseen);
            }
            let w = format!(
                "not visible: {} ({}) lie on the reconstruction's fill, farther than {limit:.3} units from every input point; listed under not_visible, not guessed",
                names.len(),
                names.join(", ")
            );
            match file
                .extra
                .get_mut("warnings")
                .and_then(|v| v.as_array_mut())
            {
                Some(a) => a.push(serde_json::json!(w)),
                None => {
                    file.extra.insert("warnings".into(), serde_json::json!([w]));
                }
            }
        }
        file.extra
            .insert("point_cloud".into(), self.summary(Some((mean, max))));
    }

    /// Per-vertex `labels` of [`Scan::mesh`] carried to the input points (each point takes
    /// the label of the surface vertex nearest to it); a mesh's labels are returned as they
    /// are.
    pub fn labels_on_points(&self, labels: &[i32]) -> Vec<i32> {
        let Some(c) = &self.cloud else {
            return labels.to_vec();
        };
        let Ok(surface) = PointIndex::new(&self.mesh.positions) else {
            return vec![-1; c.points.positions.len()];
        };
        c.points
            .positions
            .iter()
            .map(|&p| labels.get(surface.nearest(p).0).copied().unwrap_or(-1))
            .collect()
    }

    /// For a point cloud, per-point `labels` (what `segment` writes for a cloud) carried to the
    /// vertices of [`Scan::mesh`] (each vertex takes its nearest input point's label); `None`
    /// for a mesh, or when the count is not the cloud's.
    pub fn labels_on_surface(&self, labels: &[i32]) -> Option<Vec<i32>> {
        let c = self.cloud.as_ref()?;
        if labels.len() != c.points.positions.len() {
            return None;
        }
        Some(
            self.mesh
                .positions
                .iter()
                .map(|&p| labels[c.nearest_point(p).0])
                .collect(),
        )
    }

    /// The cloud's summary as recorded in outputs (`null` for a mesh).
    pub fn summary(&self, moved: Option<(f64, f64)>) -> serde_json::Value {
        let Some(c) = &self.cloud else {
            return serde_json::Value::Null;
        };
        let r = &c.report;
        let mut v = serde_json::json!({
            "format": c.info.format.to_string(),
            "points": c.points.positions.len(),
            "non_finite_dropped": c.info.non_finite_dropped,
            "normals": match r.normals {
                bodymark_cloud::reconstruct::NormalSource::Given => "from the file",
                bodymark_cloud::reconstruct::NormalSource::Estimated => "estimated",
            },
            "thinned_to": r.thinned_points,
            "outliers_removed": r.outliers,
            "spacing": r.spacing,
            "grid_cell": r.cell,
            "surface_vertices": self.mesh.vertex_count(),
            "surface_faces": self.mesh.face_count(),
            "note": "landmarks are placed on the reconstructed surface, then on the nearest input point ('vertex' is that point's index)",
        });
        if let Some((mean, max)) = moved {
            v["landmark_to_point_mean"] = serde_json::json!(mean);
            v["landmark_to_point_max"] = serde_json::json!(max);
        }
        v
    }
}

/// Read a scan file: a mesh ([`bodymark_mesh::io::read_scan`]) as it is, a point cloud made
/// into a surface with the default reconstruction.
///
/// # Errors
/// The reader's error (naming the file), or the reconstruction's.
pub fn read(path: &Path) -> anyhow::Result<Scan> {
    read_with(path, &ReconstructOptions::default())
}

/// [`read`] with reconstruction options.
///
/// # Errors
/// As [`read`].
pub fn read_with(path: &Path, opts: &ReconstructOptions) -> anyhow::Result<Scan> {
    match bodymark_mesh::io::read_scan(path)? {
        bodymark_mesh::io::Scan::Mesh(m, _) => Ok(Scan::from_mesh(m)),
        bodymark_mesh::io::Scan::Cloud(points, info) => {
            Scan::from_cloud(points, info, opts, &path.display().to_string())
        }
    }
}
