//! The regression targets of paper 000 §3.4: a truncated geodesic Gaussian field per landmark.

use serde::{Deserialize, Serialize};

/// How a landmark's per-vertex training label is defined.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LabelOptions {
    /// Truncation radius `τ` as a fraction of the geodesic diameter (paper: 0.05). Default 0.05.
    pub tau: f64,
    /// Decay constant `k` (paper: 3). Default 3.
    pub k: f64,
    /// The "0–1" labels of Table 4 instead: 1 at the vertex nearest the landmark, 0 elsewhere.
    pub zero_one: bool,
}

impl Default for LabelOptions {
    fn default() -> Self {
        LabelOptions {
            tau: 0.05,
            k: 3.0,
            zero_one: false,
        }
    }
}

/// The label of a vertex at normalised geodesic distance `d` from the landmark.
///
/// Implements paper 000 (Luo et al.), Eq. (4): $g = \exp(-k d/\tau)$ for $d \le \tau$, else 0,
/// with `d` the geodesic distance divided by the geodesic diameter. Deviations: none.
#[inline]
pub fn truncated_gaussian(d: f64, tau: f64, k: f64) -> f64 {
    if d <= tau {
        (-k * d / tau).exp()
    } else {
        0.0
    }
}

/// The label field of one landmark: `distances` are geodesic distances from the landmark to
/// every vertex (mesh units; non-finite for unreachable vertices), `diameter` the mesh's
/// geodesic diameter (same units).
///
/// # Returns
/// `#V` labels in `[0, 1]` ([`truncated_gaussian`] of `distance / diameter`, or the 0–1
/// labels).
pub fn label_field(distances: &[f64], diameter: f64, opts: &LabelOptions) -> Vec<f32> {
    if opts.zero_one {
        let mut out = vec![0.0f32; distances.len()];
        let nearest = distances
            .iter()
            .enumerate()
            .filter(|(_, d)| d.is_finite())
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| i);
        if let Some(i) = nearest {
            out[i] = 1.0;
        }
        return out;
    }
    let inv = if diameter > 0.0 { 1.0 / diameter } else { 0.0 };
    distances
        .iter()
        .map(|&d| {
            if d.is_finite() {
                truncated_gaussian(d * inv, opts.tau, opts.k) as f32
            } else {
                0.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equation_4() {
        assert_eq!(truncated_gaussian(0.0, 0.05, 3.0), 1.0);
        assert!((truncated_gaussian(0.025, 0.05, 3.0) - (-1.5f64).exp()).abs() < 1e-15);
        assert!((truncated_gaussian(0.05, 0.05, 3.0) - (-3.0f64).exp()).abs() < 1e-15);
        assert_eq!(truncated_gaussian(0.0501, 0.05, 3.0), 0.0);
        // τ = 1: no truncation on a normalised mesh.
        assert!(truncated_gaussian(0.99, 1.0, 3.0) > 0.0);
    }

    #[test]
    fn fields_on_a_line_of_vertices() {
        let d: Vec<f64> = (0..101).map(|i| i as f64 * 0.02).collect(); // diameter 2
        let g = label_field(&d, 2.0, &LabelOptions::default());
        assert_eq!(g[0], 1.0);
        // Support: normalised d ≤ 0.05 ⇔ d ≤ 0.1 ⇔ the first 6 vertices.
        assert!(g[..6].iter().all(|&v| v > 0.0));
        assert!(g[6..].iter().all(|&v| v == 0.0));
        assert!(g[..6].windows(2).all(|w| w[0] > w[1]));
        let mut d2 = d.clone();
        d2[0] = 0.3;
        d2[50] = f64::INFINITY;
        let z = label_field(
            &d2,
            2.0,
            &LabelOptions {
                zero_one: true,
                ..Default::default()
            },
        );
        assert_eq!(z.iter().filter(|&&v| v == 1.0).count(), 1);
        assert_eq!(z[1], 1.0);
    }
}
