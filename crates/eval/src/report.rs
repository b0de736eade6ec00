//! Evaluation reports: `report.md`, `report.json`, `per_landmark.csv`, `pck.png`, `pck.svg`.
//!
//! The Markdown tables follow the layouts of paper 000 (Tables 3 and 5: mean normalised
//! geodesic error per landmark and model; Table 6: PCK@0.01 per landmark and model; Fig. 15:
//! PCK curves) and paper 001 (Table 1: mean, standard deviation and median of the geodesic and
//! Euclidean errors per landmark), so that numbers can be set beside the papers'. The JSON
//! holds every number of the Markdown plus the per-sample errors; the CSV holds the
//! per-landmark rows. A report never holds mesh data or landmark positions.

use crate::machine::{now_utc, Machine};
use crate::plot::write_pck_plot;
use crate::summary::{LandmarkStats, ModelSummary};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The schema tag of `report.json` files written by this version.
pub const SCHEMA: &str = "bodymark-report/1";

/// The dataset a report was made on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct DatasetInfo {
    /// Name (from `dataset.json`, else the directory name).
    pub name: String,
    /// Directory, as given on the command line.
    pub root: String,
    /// Samples scored.
    pub samples: usize,
    /// Distinct subjects among them.
    pub subjects: usize,
    /// Units of the ground truth (distinct values).
    pub units: Vec<String>,
}

/// A complete evaluation report: one or several models scored on one dataset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// [`SCHEMA`].
    pub schema: String,
    /// A title for the report.
    pub title: String,
    /// The exact command that made the report.
    pub command: String,
    /// When it was made (UTC).
    pub created: String,
    /// The machine it was made on.
    pub machine: Machine,
    /// The bodymark version.
    pub bodymark_version: String,
    /// The dataset.
    pub dataset: DatasetInfo,
    /// How the models were trained and tested (split, folds, seed).
    pub protocol: String,
    /// The landmark set asked for (`all`, `seed17`, … or a list).
    pub landmark_set: String,
    /// How geodesic distances were computed.
    pub geodesic: String,
    /// The models, in column order.
    pub models: Vec<ModelSummary>,
    /// Warnings, deduplicated.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// The files a report consists of, in the order they are written.
pub const REPORT_FILES: [&str; 5] = [
    "report.json",
    "per_landmark.csv",
    "pck.png",
    "pck.svg",
    "report.md",
];

impl Report {
    /// A report with the machine, date and version filled in.
    pub fn new(
        title: &str,
        command: &str,
        dataset: DatasetInfo,
        protocol: &str,
        landmark_set: &str,
        geodesic: &str,
        models: Vec<ModelSummary>,
    ) -> Report {
        let mut warnings: Vec<String> = Vec::new();
        for m in &models {
            for s in &m.per_sample {
                for w in &s.warnings {
                    let w = format!("{}: {}: {w}", m.label, s.stem);
                    if !warnings.contains(&w) {
                        warnings.push(w);
                    }
                }
            }
            for (stem, why) in &m.failed {
                warnings.push(format!("{}: {stem}: failed: {why}", m.label));
            }
        }
        Report {
            schema: SCHEMA.to_string(),
            title: title.to_string(),
            command: command.to_string(),
            created: now_utc(),
            machine: Machine::current(),
            bodymark_version: env!("CARGO_PKG_VERSION").to_string(),
            dataset,
            protocol: protocol.to_string(),
            landmark_set: landmark_set.to_string(),
            geodesic: geodesic.to_string(),
            models,
            warnings,
        }
    }

    /// Read a report from `report.json` or from the directory holding it.
    ///
    /// # Errors
    /// [`Error::Io`] or [`Error::Report`] naming the file.
    pub fn read(path: &Path) -> Result<Report> {
        let file = if path.is_dir() {
            path.join("report.json")
        } else {
            path.to_path_buf()
        };
        let bytes = std::fs::read(&file).map_err(|e| Error::io(&file, e))?;
        let v: serde_json::Value = serde_json::from_slice(&bytes).map_err(|e| Error::Report {
            path: file.clone(),
            message: format!("malformed JSON: {e}"),
        })?;
        match v.get("schema").and_then(|s| s.as_str()) {
            Some(SCHEMA) => {}
            Some(other) => {
                return Err(Error::Report {
                    path: file,
                    message: format!(
                        "report schema '{other}' is not '{SCHEMA}': remake the report with this bodymark"
                    ),
                })
            }
            None => {
                return Err(Error::Report {
                    path: file,
                    message: "not a bodymark report (no \"schema\" field)".into(),
                })
            }
        }
        serde_json::from_value(v).map_err(|e| Error::Report {
            path: file,
            message: format!("malformed report: {e}"),
        })
    }

    /// Write all report files into `dir` (created if needed). Refuses to replace an existing
    /// report there unless `overwrite`. Returns the paths written.
    ///
    /// # Errors
    /// I/O and plotting errors naming the file; [`Error::Invalid`] when a report exists.
    pub fn write(&self, dir: &Path, overwrite: bool) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        if !overwrite {
            if let Some(f) = REPORT_FILES
                .iter()
                .map(|f| dir.join(f))
                .find(|p| p.exists())
            {
                return Err(Error::Invalid(format!(
                    "{}: a report already exists here; pass --force to replace it or choose another directory",
                    f.display()
                )));
            }
        }
        let mut written = Vec::new();
        let json = serde_json::to_vec_pretty(self).map_err(|e| Error::Report {
            path: dir.join("report.json"),
            message: e.to_string(),
        })?;
        let put = |name: &str, bytes: &[u8], written: &mut Vec<PathBuf>| -> Result<()> {
            let p = dir.join(name);
            bodymark_data::format::write_bytes(&p, bytes, true)?;
            written.push(p);
            Ok(())
        };
        put("report.json", &json, &mut written)?;
        put("per_landmark.csv", self.to_csv().as_bytes(), &mut written)?;
        let curves: Vec<(&str, &crate::stats::PckCurve)> = self
            .models
            .iter()
            .map(|m| (m.label.as_str(), &m.pck))
            .collect();
        let title = format!("PCK — {}", self.dataset.name);
        for name in ["pck.png", "pck.svg"] {
            let p = dir.join(name);
            write_pck_plot(&p, &curves, &title)?;
            written.push(p);
        }
        put("report.md", self.to_markdown().as_bytes(), &mut written)?;
        Ok(written)
    }

    /// The per-landmark table as CSV: one row per model and landmark, then a pooled `all`
    /// row and the papers' `average` row (mean over landmarks) per model.
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "model,landmark,truths,misses,unreachable,swaps,swap_checks,\
geodesic_norm_mean,geodesic_norm_median,geodesic_norm_std,geodesic_norm_max,\
geodesic_mm_mean,geodesic_mm_median,geodesic_mm_std,geodesic_mm_max,\
euclidean_norm_mean,euclidean_norm_median,euclidean_norm_std,euclidean_norm_max,\
euclidean_mm_mean,euclidean_mm_median,euclidean_mm_std,euclidean_mm_max,pck_001,pck_005\n",
        );
        let sum = |x: Option<crate::stats::Summary>| match x {
            Some(v) => format!("{},{},{},{}", v.mean, v.median, v.std, v.max),
            None => ",,,".to_string(),
        };
        for m in &self.models {
            let label = csv_field(&m.label);
            for l in m.landmarks.iter().chain(std::iter::once(&m.overall)) {
                let _ = writeln!(
                    s,
                    "{label},{},{},{},{},{},{},{},{},{},{},{},{}",
                    l.name,
                    l.truths,
                    l.misses,
                    l.unreachable,
                    l.swaps,
                    l.swap_checks,
                    sum(l.geodesic_norm),
                    sum(l.geodesic_mm),
                    sum(l.euclidean_norm),
                    sum(l.euclidean_mm),
                    l.pck_001,
                    l.pck_005
                );
            }
            let a = m.average;
            let o = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_default();
            let _ = writeln!(
                s,
                "{label},average,,,,,,{},,,,{},,,,{},,,,{},,,,{},{}",
                o(a.geodesic_norm),
                o(a.geodesic_mm),
                o(a.euclidean_norm),
                o(a.euclidean_mm),
                a.pck_001,
                a.pck_005
            );
        }
        s
    }

    /// The landmarks that appear in any model, in catalog order.
    fn landmark_rows(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for m in &self.models {
            for l in &m.landmarks {
                if !names.contains(&l.name) {
                    names.push(l.name.clone());
                }
            }
        }
        names.sort_by_key(|n| bodymark_data::catalog::landmark_index(n).unwrap_or(usize::MAX));
        names
    }

    /// Column headers: the label, with the dataset when models come from several.
    fn headers(&self) -> Vec<String> {
        self.models
            .iter()
            .map(|m| match &m.dataset {
                Some(d) if d != &self.dataset.name => format!("{} ({d})", m.label),
                _ => m.label.clone(),
            })
            .collect()
    }

    /// A landmark × model table of one number per cell, with the best cell of each row in
    /// bold and an "Average" row (the papers' layout).
    fn model_table(
        &self,
        out: &mut String,
        value: &dyn Fn(&LandmarkStats) -> Option<f64>,
        average: &dyn Fn(&ModelSummary) -> Option<f64>,
        higher_is_better: bool,
        digits: usize,
    ) {
        let heads = self.headers();
        let _ = writeln!(out, "| # | Landmark | {} |", heads.join(" | "));
        let _ = writeln!(out, "|---:|---|{}", "---:|".repeat(heads.len()));
        let fmt_row = |vals: Vec<Option<f64>>| -> String {
            let best = vals.iter().flatten().copied().reduce(|a, b| {
                if higher_is_better {
                    a.max(b)
                } else {
                    a.min(b)
                }
            });
            // Bold the best cell, unless every model has the same value.
            let shown: Vec<String> = vals
                .iter()
                .flatten()
                .map(|x| format!("{x:.digits$}"))
                .collect();
            let all_same = shown.windows(2).all(|w| w[0] == w[1]);
            vals.iter()
                .map(|v| match v {
                    Some(x) if vals.len() > 1 && !all_same && Some(*x) == best => {
                        format!("**{x:.digits$}**")
                    }
                    Some(x) => format!("{x:.digits$}"),
                    None => "—".to_string(),
                })
                .collect::<Vec<_>>()
                .join(" | ")
        };
        for (i, name) in self.landmark_rows().iter().enumerate() {
            let vals = self
                .models
                .iter()
                .map(|m| m.landmark(name).and_then(value))
                .collect();
            let _ = writeln!(out, "| {} | {name} | {} |", i + 1, fmt_row(vals));
        }
        let vals = self.models.iter().map(average).collect();
        let _ = writeln!(out, "| | **Average** | {} |", fmt_row(vals));
        out.push('\n');
    }

    /// The report as Markdown.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# {}\n", self.title);
        let units = if self.dataset.units.is_empty() {
            "unknown".to_string()
        } else {
            self.dataset.units.join(", ")
        };
        let lm_count = self.landmark_rows().len();
        let rows = [
            ("Command", format!("`{}`", self.command.replace('`', "'"))),
            ("Date", self.created.clone()),
            ("Machine", self.machine.describe()),
            ("bodymark", self.bodymark_version.clone()),
            (
                "Dataset",
                format!(
                    "{} (`{}`): {} samples, {} subjects, units {units}",
                    self.dataset.name,
                    self.dataset.root,
                    self.dataset.samples,
                    self.dataset.subjects
                ),
            ),
            ("Protocol", self.protocol.clone()),
            (
                "Landmarks",
                format!("{} ({lm_count} scored)", self.landmark_set),
            ),
            ("Geodesic distances", self.geodesic.clone()),
        ];
        let _ = writeln!(s, "| | |\n|---|---|");
        for (k, v) in rows {
            let _ = writeln!(s, "| {k} | {} |", v.replace('|', "\\|"));
        }
        s.push('\n');
        // Millimetre columns when any model has them ("—" for those whose units are unknown,
        // e.g. a comparison of a synthetic set in metres with a unitless real one).
        let mm_all = self.models.iter().all(ModelSummary::has_mm);
        let mm = self.models.iter().any(ModelSummary::has_mm);

        s.push_str("## Summary\n\n");
        s.push_str(
            "All landmark instances pooled. Geodesic errors are on the ground-truth mesh, as a \
fraction of its geodesic diameter (norm)",
        );
        s.push_str(if mm_all {
            " and in millimetres; Euclidean errors in millimetres.\n\n"
        } else if mm {
            " and in millimetres where the units are known (— where they are not); Euclidean \
errors in millimetres.\n\n"
        } else {
            "; the units are not known for every sample, so there are no millimetre columns.\n\n"
        });
        let _ = write!(
            s,
            "| Model | Samples | Landmarks | Misses | Swaps | Mean (norm) | Median (norm) | Std (norm) | Max (norm) |"
        );
        if mm {
            s.push_str(" Mean geodesic (mm) | Mean Euclidean (mm) |");
        }
        s.push_str(" PCK@0.01 | PCK@0.05 |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|");
        if mm {
            s.push_str("---:|---:|");
        }
        s.push_str("---:|---:|\n");
        for (m, head) in self.models.iter().zip(self.headers()) {
            let o = &m.overall;
            let g = o.geodesic_norm;
            let f = |x: Option<f64>| x.map(|v| format!("{v:.4}")).unwrap_or("—".into());
            let _ = write!(
                s,
                "| {head} | {} | {} | {} | {}/{} | {} | {} | {} | {} |",
                m.samples,
                o.truths,
                o.misses,
                o.swaps,
                o.swap_checks,
                f(g.map(|g| g.mean)),
                f(g.map(|g| g.median)),
                f(g.map(|g| g.std)),
                f(g.map(|g| g.max)),
            );
            if mm {
                let f1 = |x: Option<f64>| x.map(|v| format!("{v:.1}")).unwrap_or("—".into());
                let _ = write!(
                    s,
                    " {} | {} |",
                    f1(o.geodesic_mm.map(|g| g.mean)),
                    f1(o.euclidean_mm.map(|g| g.mean))
                );
            }
            let _ = writeln!(s, " {:.4} | {:.4} |", o.pck_001, o.pck_005);
        }
        s.push('\n');

        s.push_str("## Geodesic error per landmark (layout of paper 000, Tables 3 and 5)\n\n");
        s.push_str(
            "Mean normalised geodesic error (fraction of the geodesic diameter; 0.01 ≈ 2 cm on \
an adult). Best per row in bold. Average: mean over landmarks.\n\n",
        );
        self.model_table(
            &mut s,
            &|l| l.geodesic_norm.map(|g| g.mean),
            &|m| m.average.geodesic_norm,
            false,
            4,
        );
        if mm {
            s.push_str("Mean geodesic error in millimetres:\n\n");
            self.model_table(
                &mut s,
                &|l| l.geodesic_mm.map(|g| g.mean),
                &|m| m.average.geodesic_mm,
                false,
                1,
            );
        }

        s.push_str("## PCK@0.01 per landmark (layout of paper 000, Table 6)\n\n");
        s.push_str(
            "Fraction of landmarks within 0.01 of the geodesic diameter of their ground truth; a \
miss counts as wrong.\n\n",
        );
        self.model_table(
            &mut s,
            &|l| Some(l.pck_001),
            &|m| Some(m.average.pck_001),
            true,
            2,
        );
        s.push_str("PCK@0.05:\n\n");
        self.model_table(
            &mut s,
            &|l| Some(l.pck_005),
            &|m| Some(m.average.pck_005),
            true,
            2,
        );

        s.push_str("## PCK curves (paper 000, Fig. 15)\n\n![PCK curves](pck.png)\n\n");
        let heads = self.headers();
        let _ = writeln!(s, "| ε | {} |", heads.join(" | "));
        let _ = writeln!(s, "|---:|{}", "---:|".repeat(heads.len()));
        for eps in [0.0025, 0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1] {
            let vals: Vec<String> = self
                .models
                .iter()
                .map(|m| {
                    m.pck
                        .eps
                        .iter()
                        .position(|e| (e - eps).abs() < 1e-9)
                        .map(|i| format!("{:.3}", m.pck.pck[i]))
                        .unwrap_or("—".into())
                })
                .collect();
            let _ = writeln!(s, "| {eps} | {} |", vals.join(" | "));
        }
        s.push('\n');

        s.push_str(
            "## Geodesic and Euclidean errors per landmark (layout of paper 001, Table 1)\n\n",
        );
        s.push_str(
            "In millimetres where the units are known, else as fractions of the geodesic \
diameter; g = geodesic, e = Euclidean.\n\n",
        );
        for (m, head) in self.models.iter().zip(self.headers()) {
            let mm = m.has_mm();
            let _ = writeln!(s, "### {head}\n");
            if !mm {
                s.push_str("Fractions of the geodesic diameter (units unknown).\n\n");
            }
            s.push_str(
                "| Landmark | mean g | mean e | st.dev. g | st.dev. e | median g | median e | max g |\n\
|---|---:|---:|---:|---:|---:|---:|---:|\n",
            );
            let digits = if mm { 2 } else { 4 };
            for l in m.landmarks.iter().chain(std::iter::once(&m.overall)) {
                let (g, e) = if mm {
                    (l.geodesic_mm, l.euclidean_mm)
                } else {
                    (l.geodesic_norm, l.euclidean_norm)
                };
                let f = |x: Option<f64>| x.map(|v| format!("{v:.digits$}")).unwrap_or("—".into());
                let name = if l.name == "all" {
                    "**all (pooled)**"
                } else {
                    l.name.as_str()
                };
                let _ = writeln!(
                    s,
                    "| {name} | {} | {} | {} | {} | {} | {} | {} |",
                    f(g.map(|x| x.mean)),
                    f(e.map(|x| x.mean)),
                    f(g.map(|x| x.std)),
                    f(e.map(|x| x.std)),
                    f(g.map(|x| x.median)),
                    f(e.map(|x| x.median)),
                    f(g.map(|x| x.max)),
                );
            }
            s.push('\n');
        }

        s.push_str("## Left/right swaps and misses per landmark\n\n");
        s.push_str(
            "Swaps: predictions geodesically closer to the mirror landmark's ground truth than to \
their own (out of the checkable ones). Misses: ground-truth landmarks the model did not place.\n\n",
        );
        let _ = writeln!(s, "| Landmark | {} |", heads.join(" | "));
        let _ = writeln!(s, "|---|{}", "---:|".repeat(heads.len()));
        for name in self.landmark_rows() {
            let vals: Vec<String> = self
                .models
                .iter()
                .map(|m| match m.landmark(&name) {
                    Some(l) if l.swap_checks > 0 => {
                        format!("{}/{} swaps, {} misses", l.swaps, l.swap_checks, l.misses)
                    }
                    Some(l) => format!("{} misses", l.misses),
                    None => "—".into(),
                })
                .collect();
            let _ = writeln!(s, "| {name} | {} |", vals.join(" | "));
        }
        s.push('\n');

        s.push_str("## Time per stage\n\nSeconds; prediction stages per mesh, `train` per training run.\n\n");
        s.push_str("| Model | Stage | Runs | Mean (s) | Total (s) |\n|---|---|---:|---:|---:|\n");
        for (m, head) in self.models.iter().zip(self.headers()) {
            if m.timings.is_empty() {
                let _ = writeln!(s, "| {head} | — | 0 | — | — |");
            }
            for t in &m.timings {
                let _ = writeln!(
                    s,
                    "| {head} | {} | {} | {:.4} | {:.3} |",
                    t.stage, t.count, t.mean_s, t.total_s
                );
            }
        }
        s.push('\n');

        let failed: Vec<String> = self
            .models
            .iter()
            .flat_map(|m| {
                m.failed
                    .iter()
                    .map(move |(stem, why)| format!("- {}: `{stem}`: {why}", m.label))
            })
            .collect();
        if !failed.is_empty() {
            let _ = writeln!(s, "## Samples that failed\n\n{}\n", failed.join("\n"));
        }
        if !self.warnings.is_empty() {
            s.push_str("## Warnings\n\n");
            for w in self.warnings.iter().take(50) {
                let _ = writeln!(s, "- {w}");
            }
            if self.warnings.len() > 50 {
                let _ = writeln!(
                    s,
                    "- … and {} more (see report.json)",
                    self.warnings.len() - 50
                );
            }
            s.push('\n');
        }
        s.push_str(
            "Files: `report.json` (every number above, plus per-sample errors), \
`per_landmark.csv`, `pck.png`, `pck.svg`.\n",
        );
        s
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{LandmarkError, LandmarkScore, SampleScore};
    use bodymark_mesh::Units;

    fn model(label: &str, g: f64) -> ModelSummary {
        model_in(label, g, Units::Metres)
    }

    fn model_in(label: &str, g: f64, units: Units) -> ModelSummary {
        let samples = (0..3)
            .map(|i| SampleScore {
                stem: format!("{i:04}"),
                units,
                diameter: 2.0,
                landmarks: ["head_top", "knee_l", "knee_r"]
                    .iter()
                    .map(|n| LandmarkScore {
                        name: n.to_string(),
                        error: Some(LandmarkError {
                            geodesic: g * (i + 1) as f64,
                            geodesic_norm: g * (i + 1) as f64 / 2.0,
                            euclidean: g,
                            unreachable: false,
                            swapped: n.starts_with("knee").then_some(false),
                            off_surface: 0.0,
                        }),
                    })
                    .collect(),
                timings: vec![("predict".into(), 0.01)],
                warnings: vec![],
            })
            .collect();
        ModelSummary::new(label, Some(label), None, samples, &[], vec![])
    }

    #[test]
    fn write_read_round_trip_and_layout() {
        let r = Report::new(
            "test report",
            "bodymark eval --truth a --pred b --report c",
            DatasetInfo {
                name: "toy".into(),
                root: "a".into(),
                samples: 3,
                subjects: 3,
                units: vec!["m".into()],
            },
            "all samples",
            "all",
            "steiner",
            vec![model("random-vertex", 0.2), model("template-nn", 0.01)],
        );
        let dir = tempfile::tempdir().unwrap();
        let files = r.write(dir.path(), false).unwrap();
        assert_eq!(files.len(), REPORT_FILES.len());
        assert!(r.write(dir.path(), false).is_err(), "no silent overwrite");
        r.write(dir.path(), true).unwrap();
        let back = Report::read(dir.path()).unwrap();
        assert!(back == r, "report.json does not round-trip");
        let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
        assert!(md.contains("layout of paper 000, Tables 3 and 5"));
        assert!(md.contains("layout of paper 001, Table 1"));
        assert!(md.contains("`bodymark eval --truth a --pred b --report c`"));
        // template-nn is better everywhere: its cells are bold.
        assert!(
            md.contains("| 1 | head_top | 0.2000 | **0.0100** |"),
            "{md}"
        );
        let csv = std::fs::read_to_string(dir.path().join("per_landmark.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 2 * (3 + 2));
        assert!(csv.lines().all(|l| l.split(',').count() == 25), "{csv}");
        let e = Report::read(&dir.path().join("per_landmark.csv")).unwrap_err();
        assert!(e.to_string().contains("malformed JSON"), "{e}");
    }

    #[test]
    fn millimetres_where_known_and_dashes_where_not() {
        let info = DatasetInfo {
            name: "synth + real".into(),
            root: "a, b".into(),
            samples: 6,
            subjects: 6,
            units: vec!["m".into(), "unknown".into()],
        };
        let models = vec![
            model_in("metric", 0.02, Units::Metres),
            model_in("unitless", 0.02, Units::Unknown),
        ];
        let r = Report::new("t", "c", info, "p", "all", "steiner", models);
        let md = r.to_markdown();
        assert!(
            md.contains("| Mean geodesic (mm) | Mean Euclidean (mm) |"),
            "{md}"
        );
        // 0.02, 0.04, 0.06 m: mean 40 mm geodesic, 20 mm Euclidean (max 0.03 of the 2 m
        // diameter); the unitless model: dashes.
        assert!(md.contains(" 40.0 | 20.0 | "), "{md}");
        assert!(md.contains(" 0.0300 | — | — | "), "{md}");
        assert!(md.contains("where the units are known"), "{md}");
        // Paper 001's table: millimetres for the metric model, fractions for the other.
        let metric = md.find("### metric").unwrap();
        let unitless = md.find("### unitless").unwrap();
        assert!(
            md[metric..unitless].contains("| head_top | 40.00 | 20.00 |"),
            "{md}"
        );
        assert!(md[unitless..].contains("units unknown"), "{md}");
        assert!(md[unitless..].contains("| head_top | 0.0200 | "), "{md}");
    }
}
