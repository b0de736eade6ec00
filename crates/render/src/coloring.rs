//! How the surface is coloured: one colour, per-vertex colours, body parts or a scalar.

use crate::color::{part_color, to_linear, DEFAULT_SURFACE, NO_DATA};
use crate::legend::{Group, Item};
use crate::shading::Albedo;
use crate::{Error, Result};
use bodymark_data::format::PartsFile;
use bodymark_mesh::Mesh;

/// The surface colouring of a picture.
#[derive(Debug, Clone, PartialEq)]
pub enum Coloring {
    /// One colour everywhere.
    Flat([u8; 3]),
    /// One sRGB colour per vertex (`#V`), interpolated across faces.
    Vertex(Vec<[u8; 3]>),
    /// Body parts: `labels[i]` indexes `names` for vertex `i` (`-1` = unlabelled). Each part
    /// is drawn in its fixed [`part_color`] with crisp boundaries, and listed in the legend.
    Parts {
        /// Per-vertex labels, `#V`.
        labels: Vec<i32>,
        /// Part names.
        names: Vec<String>,
    },
    /// A per-vertex scalar (`#V`) drawn as a viridis-like heat map with a colour bar; NaN
    /// values are drawn grey.
    Scalar {
        /// Per-vertex values.
        values: Vec<f64>,
        /// Values mapped to the two ends of the colour bar (clamped outside); `None` = the
        /// smallest and largest finite value.
        range: Option<(f64, f64)>,
        /// Name shown beside the colour bar.
        label: String,
    },
}

impl Default for Coloring {
    fn default() -> Self {
        Coloring::Flat(DEFAULT_SURFACE)
    }
}

impl Coloring {
    /// The mesh's own vertex colours when it has them, otherwise the default flat grey.
    pub fn from_mesh(mesh: &Mesh) -> Coloring {
        match &mesh.colors {
            Some(c) if c.len() == mesh.vertex_count() => Coloring::Vertex(c.clone()),
            _ => Coloring::default(),
        }
    }

    /// Part colours from a `.parts.json` sidecar.
    pub fn from_parts(parts: &PartsFile) -> Coloring {
        Coloring::Parts {
            labels: parts.labels.clone(),
            names: parts.parts.clone(),
        }
    }

    /// Check the lengths and labels against a mesh of `vertex_count` vertices.
    ///
    /// # Errors
    /// [`Error::ColoringLength`] or [`Error::PartLabel`].
    pub fn check(&self, vertex_count: usize) -> Result<()> {
        let len_err = |what, len| Error::ColoringLength {
            what,
            len,
            vertex_count,
        };
        match self {
            Coloring::Flat(_) => Ok(()),
            Coloring::Vertex(c) if c.len() != vertex_count => {
                Err(len_err("vertex colours", c.len()))
            }
            Coloring::Vertex(_) => Ok(()),
            Coloring::Parts { labels, names } => {
                if labels.len() != vertex_count {
                    return Err(len_err("part labels", labels.len()));
                }
                if let Some((vertex, &label)) = labels
                    .iter()
                    .enumerate()
                    .find(|(_, &l)| l < -1 || l >= names.len() as i32)
                {
                    return Err(Error::PartLabel {
                        vertex,
                        label,
                        parts: names.len(),
                    });
                }
                Ok(())
            }
            Coloring::Scalar { values, range, .. } => {
                if values.len() != vertex_count {
                    return Err(len_err("scalar values", values.len()));
                }
                if let Some((lo, hi)) = range {
                    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                        return Err(Error::option(
                            "scalar range",
                            format!("({lo}, {hi}) must be two finite numbers, the first smaller"),
                        ));
                    }
                }
                Ok(())
            }
        }
    }

    /// The colour range of a scalar colouring (given, or the finite min/max; a constant
    /// field gets a unit-wide range around its value).
    pub fn scalar_range(values: &[f64], range: Option<(f64, f64)>) -> (f64, f64) {
        if let Some(r) = range {
            return r;
        }
        let (lo, hi) = values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo <= 1e-12 * lo.abs().max(1e-300) {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo, hi)
        }
    }

    /// Per-sample albedo and the legend groups it needs. Call after [`Coloring::check`].
    pub(crate) fn resolve(&self) -> (Albedo, Vec<Group>) {
        match self {
            Coloring::Flat(c) => (Albedo::Flat(to_linear(*c)), Vec::new()),
            Coloring::Vertex(cs) => (
                Albedo::Smooth(cs.iter().map(|&c| to_linear(c)).collect()),
                Vec::new(),
            ),
            Coloring::Parts { labels, names } => {
                let palette: Vec<[u8; 3]> = names.iter().map(|n| part_color(n)).collect();
                let mut used = vec![false; names.len()];
                let mut unlabelled = false;
                let albedo = labels
                    .iter()
                    .map(|&l| {
                        if l >= 0 {
                            used[l as usize] = true;
                            to_linear(palette[l as usize])
                        } else {
                            unlabelled = true;
                            to_linear(NO_DATA)
                        }
                    })
                    .collect();
                let mut items: Vec<Item> = names
                    .iter()
                    .zip(&palette)
                    .zip(&used)
                    .filter(|(_, &u)| u)
                    .map(|((n, &c), _)| Item::Swatch(c, n.clone()))
                    .collect();
                if unlabelled {
                    items.push(Item::Swatch(NO_DATA, "unlabelled".into()));
                }
                (
                    Albedo::Nearest(albedo),
                    vec![Group {
                        title: "parts".into(),
                        items,
                    }],
                )
            }
            Coloring::Scalar {
                values,
                range,
                label,
            } => {
                let (lo, hi) = Coloring::scalar_range(values, *range);
                let t = values
                    .iter()
                    .map(|&v| {
                        if v.is_nan() {
                            f32::NAN
                        } else {
                            ((v - lo) / (hi - lo)).clamp(0.0, 1.0) as f32
                        }
                    })
                    .collect();
                let mut items = vec![Item::ColorBar { min: lo, max: hi }];
                if values.iter().any(|v| v.is_nan()) {
                    items.push(Item::Swatch(NO_DATA, "no value".into()));
                }
                (
                    Albedo::Scalar(t, to_linear(NO_DATA)),
                    vec![Group {
                        title: if label.is_empty() {
                            "value".into()
                        } else {
                            label.clone()
                        },
                        items,
                    }],
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_name_the_problem() {
        let e = Coloring::Vertex(vec![[0; 3]; 3])
            .check(4)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("vertex colours has 3 entries") && e.contains("4 vertices"),
            "{e}"
        );
        let p = Coloring::Parts {
            labels: vec![0, 1, -1, 2],
            names: vec!["head".into(), "torso".into()],
        };
        let e = p.check(4).unwrap_err().to_string();
        assert!(e.contains("vertex 3 has part label 2"), "{e}");
        let s = Coloring::Scalar {
            values: vec![1.0; 4],
            range: Some((2.0, 1.0)),
            label: "x".into(),
        };
        assert!(s.check(4).is_err());
        assert!(Coloring::default().check(0).is_ok());
    }

    #[test]
    fn scalar_range_ignores_non_finite_values() {
        assert_eq!(
            Coloring::scalar_range(&[1.0, f64::NAN, 3.0, f64::INFINITY], None),
            (1.0, 3.0)
        );
        assert_eq!(Coloring::scalar_range(&[2.0, 2.0], None), (1.5, 2.5));
        assert_eq!(Coloring::scalar_range(&[f64::NAN], None), (0.0, 1.0));
        assert_eq!(
            Coloring::scalar_range(&[5.0], Some((0.0, 10.0))),
            (0.0, 10.0)
        );
    }

    #[test]
    fn parts_legend_lists_used_parts_only() {
        let p = Coloring::Parts {
            labels: vec![0, 0, 2, -1],
            names: vec!["head".into(), "torso".into(), "hand_l".into()],
        };
        let (_, groups) = p.resolve();
        let names: Vec<String> = groups[0]
            .items
            .iter()
            .map(|i| match i {
                Item::Swatch(_, n) => n.clone(),
                _ => unreachable!(),
            })
            .collect();
        assert_eq!(names, ["head", "hand_l", "unlabelled"]);
    }
}
