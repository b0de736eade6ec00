//! One call per `bodymark` command on an in-memory mesh, returning the documents the command
//! writes.
//!
//! The CLI (`crates/cli`) reads files, checks outputs and prints; the Python package
//! (`crates/python`) converts numpy arrays; both call these functions, so that
//! `bodymark.detect(v, f)` in Python and `bodymark detect scan.ply` give the same document.
//! Nothing here touches the file system except reading the scans, model or landmark files the
//! caller names.

pub mod detect;
pub mod fit;
pub mod measure;
pub mod scan;
pub mod segment;
pub mod units;
pub mod view;

pub use detect::{choose, detect, detect_many, Chosen};
pub use units::units_for;

/// The version every document records as `bodymark_version`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The lines of an error's message, as the CLI prints them after `error: `: the error, then
/// each cause whose text the line before does not already contain (a cause often repeats
/// inside its wrapper's message), without a leading `PATH: ` that the line before names
/// already.
pub fn error_lines(e: &anyhow::Error) -> Vec<String> {
    let mut lines = vec![e.to_string()];
    let mut prev = e.to_string();
    for cause in e.chain().skip(1) {
        let full = cause.to_string();
        if !prev.contains(&full) {
            // `PATH: what` under a line that names PATH already: only `what`.
            let text = match full.split_once(": ") {
                Some((head, rest)) if !rest.is_empty() && prev.contains(head) => rest,
                _ => full.as_str(),
            };
            lines.push(format!("  caused by: {text}"));
        }
        prev = full;
    }
    lines
}

/// One landmark method, as `bodymark methods` lists it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct MethodInfo {
    /// The `--method` name.
    pub name: &'static str,
    /// What it does, in one line.
    pub summary: &'static str,
    /// `trainable, built-in model`, `trainable`, `rule-based` or `body model`.
    pub kind: &'static str,
}

/// Every landmark method `detect --method` takes: the registry's, then `fit`.
pub fn methods() -> Vec<MethodInfo> {
    let mut out: Vec<MethodInfo> = bodymark_landmark::METHODS
        .iter()
        .map(|m| MethodInfo {
            name: m.name,
            summary: m.summary,
            kind: match (m.train.is_some(), m.builtin.is_some()) {
                (true, true) => "trainable, built-in model",
                (true, false) => "trainable",
                (false, _) => "rule-based",
            },
        })
        .collect();
    out.push(MethodInfo {
        name: "fit",
        summary: "the body model fitted to the scan (bodymark fit), its landmarks projected onto the scan; needs the body assets at run time",
        kind: "body model",
    });
    out
}
