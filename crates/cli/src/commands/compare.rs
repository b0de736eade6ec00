//! `bodymark compare`: several evaluation reports in one table and one PCK plot.

use super::eval::{command_line, print_summary, write_report};
use super::Global;
use anyhow::bail;
use bodymark_eval::report::{DatasetInfo, Report};
use std::collections::BTreeSet;
use std::path::PathBuf;

/// Arguments of `bodymark compare`.
///
/// Reads the report.json of each REPORT_DIR (written by `eval`, `cv` or `compare`) and puts
/// every model side by side. Prints the summary; with --out, writes a full combined report
/// (tables in the papers' layouts, one PCK plot with every curve).
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark compare reports/synth reports/shrec07\n  \
    bodymark compare cv-phds/ cv-baselines/ --out comparison/")]
pub struct Args {
    /// Report directories (or report.json files).
    #[arg(required = true, value_name = "REPORT_DIR")]
    pub reports: Vec<PathBuf>,
    /// Write the combined report here.
    #[arg(long, value_name = "OUT_DIR")]
    pub out: Option<PathBuf>,
    /// Title of the combined report.
    #[arg(long, value_name = "TEXT")]
    pub title: Option<String>,
    /// Replace a report that exists in --out.
    #[arg(long)]
    pub force: bool,
}

/// Merge reports: every model of every report, labels made unique, each model tagged with
/// its dataset when the reports are on different datasets.
pub(crate) fn merge(reports: &[(String, Report)], title: &str, command: &str) -> Report {
    let datasets: BTreeSet<&str> = reports
        .iter()
        .map(|(_, r)| r.dataset.name.as_str())
        .collect();
    let one_dataset = datasets.len() == 1;
    let mut models = Vec::new();
    let mut labels: Vec<String> = Vec::new();
    for (src, r) in reports {
        for m in &r.models {
            let mut m = m.clone();
            if !one_dataset {
                m.dataset = Some(r.dataset.name.clone());
            }
            let key = format!("{} {}", m.label, m.dataset.clone().unwrap_or_default());
            if labels.contains(&key) {
                m.label = format!("{} [{src}]", m.label);
            }
            labels.push(format!(
                "{} {}",
                m.label,
                m.dataset.clone().unwrap_or_default()
            ));
            models.push(m);
        }
    }
    let first = &reports[0].1;
    let dataset = if one_dataset {
        DatasetInfo {
            samples: reports
                .iter()
                .map(|(_, r)| r.dataset.samples)
                .max()
                .unwrap_or(0),
            ..first.dataset.clone()
        }
    } else {
        // Several reports on one dataset count its samples once (the largest of them).
        let per_dataset = |f: &dyn Fn(&DatasetInfo) -> usize| -> usize {
            datasets
                .iter()
                .map(|d| {
                    reports
                        .iter()
                        .filter(|(_, r)| r.dataset.name == *d)
                        .map(|(_, r)| f(&r.dataset))
                        .max()
                        .unwrap_or(0)
                })
                .sum()
        };
        let mut roots: Vec<String> = Vec::new();
        for (_, r) in reports {
            if !roots.contains(&r.dataset.root) {
                roots.push(r.dataset.root.clone());
            }
        }
        DatasetInfo {
            name: datasets.iter().copied().collect::<Vec<_>>().join(" + "),
            root: roots.join(", "),
            samples: per_dataset(&|d| d.samples),
            subjects: per_dataset(&|d| d.subjects),
            units: reports
                .iter()
                .flat_map(|(_, r)| r.dataset.units.iter().cloned())
                .collect::<BTreeSet<_>>()
                .into_iter()
                .collect(),
        }
    };
    let protocol = reports
        .iter()
        .map(|(src, r)| format!("{src}: {} (`{}`)", r.protocol, r.command))
        .collect::<Vec<_>>()
        .join("; ");
    let sets: BTreeSet<&str> = reports
        .iter()
        .map(|(_, r)| r.landmark_set.as_str())
        .collect();
    let geos: BTreeSet<&str> = reports.iter().map(|(_, r)| r.geodesic.as_str()).collect();
    let mut out = Report::new(
        title,
        command,
        dataset,
        &protocol,
        &sets.into_iter().collect::<Vec<_>>().join(" / "),
        &geos.into_iter().collect::<Vec<_>>().join(" / "),
        models,
    );
    out.warnings = reports
        .iter()
        .flat_map(|(src, r)| r.warnings.iter().map(move |w| format!("{src}: {w}")))
        .collect();
    out
}

/// Run `bodymark compare`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    let mut reports = Vec::new();
    for p in &args.reports {
        let r = Report::read(p)?;
        let name = p
            .file_name()
            .filter(|n| *n != "report.json")
            .or_else(|| p.parent().and_then(|q| q.file_name()))
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| p.display().to_string());
        reports.push((name, r));
    }
    if reports.iter().all(|(_, r)| r.models.is_empty()) {
        bail!("the reports hold no models");
    }
    let title = args
        .title
        .clone()
        .unwrap_or_else(|| "bodymark comparison".to_string());
    let merged = merge(&reports, &title, &command_line());
    match &args.out {
        Some(dir) => write_report(&merged, dir, args.force, g),
        None => {
            print_summary(&merged)?;
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(name: &str, root: &str, samples: usize) -> Report {
        let info = DatasetInfo {
            name: name.into(),
            root: root.into(),
            samples,
            subjects: samples,
            units: vec!["m".into()],
        };
        Report::new("t", "c", info, "p", "all", "exact", Vec::new())
    }

    #[test]
    fn a_dataset_in_several_reports_is_counted_once() {
        let reports = vec![
            ("a1".to_string(), report("a", "data/a", 3)),
            ("b".to_string(), report("b", "data/b", 2)),
            ("a2".to_string(), report("a", "data/a", 1)),
        ];
        let m = merge(&reports, "cmp", "bodymark compare a1 b a2");
        assert_eq!(m.dataset.name, "a + b");
        assert_eq!((m.dataset.samples, m.dataset.subjects), (5, 5));
        assert_eq!(m.dataset.root, "data/a, data/b");
        let one = merge(&reports[..1], "cmp", "c");
        assert_eq!(one.dataset.samples, 3);
    }
}
