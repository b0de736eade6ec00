//! Accuracy acceptance of issue 3: HKS and WKS match pyfmaps to 1e-6 on the same eigenpairs.

use bodymark_spectral::eigen::Spectrum;
use bodymark_spectral::faer::Mat;
use bodymark_spectral::hks::{hks, HksOptions};
use bodymark_spectral::wks::{wks, WksOptions};

/// Minimal JSON number-array reader for the fixture (keys `evals`, `rows`, `hks`, `wks`).
fn array_after<'a>(text: &'a str, key: &str) -> &'a str {
    let start = text
        .find(&format!("\"{key}\""))
        .unwrap_or_else(|| panic!("fixture has no {key}"));
    let rest = &text[start..];
    let open = rest.find('[').unwrap();
    let mut depth = 0;
    for (i, c) in rest[open..].char_indices() {
        match c {
            '[' => depth += 1,
            ']' => {
                depth -= 1;
                if depth == 0 {
                    return &rest[open..open + i + 1];
                }
            }
            _ => {}
        }
    }
    panic!("unterminated array {key}");
}

fn numbers(s: &str) -> Vec<f64> {
    s.split(|c: char| c == '[' || c == ']' || c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap())
        .collect()
}

#[test]
fn hks_and_wks_match_pyfmaps_on_the_same_eigenpairs() {
    // Made by `bench/peers.sh --fixture` (pyfmaps auto_HKS / auto_WKS, 30 columns, scaled).
    let text = include_str!("data/pyfmaps_hks_wks.json");
    let evals = numbers(array_after(text, "evals"));
    let rows = numbers(array_after(text, "rows"));
    let k = evals.len();
    let nr = rows.len() / k;
    let vecs = Mat::from_fn(nr, k, |i, j| rows[i * k + j]);
    let s = Spectrum::new(&evals, vecs.as_ref());
    for (name, ours, want) in [
        (
            "hks",
            hks(s, &HksOptions::default()),
            numbers(array_after(text, "hks")),
        ),
        (
            "wks",
            wks(s, &WksOptions::default()),
            numbers(array_after(text, "wks")),
        ),
    ] {
        assert_eq!(want.len(), nr * 30, "{name}");
        assert_eq!((ours.nrows(), ours.ncols()), (nr, 30), "{name}");
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..nr {
            for j in 0..30 {
                let (a, b) = (ours[(i, j)], want[i * 30 + j]);
                let rel = (a - b).abs() / b.abs().max(1e-12 * scale);
                assert!(rel < 1e-6, "{name}[{i},{j}]: {a} vs pyfmaps {b}");
            }
        }
    }
}
