//! AdaBoost.R2 and the binned regression trees against scikit-learn 1.9 on a fixed Friedman #1
//! data set (`tests/data/friedman1*.{csv,json}`, made by `scripts/boost-reference.py`).

use bodymark_landmark::boost::{
    AdaBoostOptions, AdaBoostR2, BinnedDataset, DenseMatrix, Loss, RegressionTree, Sampling,
    TreeOptions,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

struct Data {
    xtr: DenseMatrix,
    ytr: Vec<f32>,
    xte: DenseMatrix,
    yte: Vec<f32>,
    reference: serde_json::Value,
}

fn load() -> Data {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let csv = std::fs::read_to_string(dir.join("friedman1.csv")).unwrap();
    let reference: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("friedman1_sklearn.json")).unwrap())
            .unwrap();
    let n_train = reference["n_train"].as_u64().unwrap() as usize;
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for line in csv.lines().skip(1) {
        let v: Vec<f32> = line.split(',').map(|s| s.parse().unwrap()).collect();
        x.extend_from_slice(&v[..10]);
        y.push(v[10]);
    }
    let n = y.len();
    let xte = x.split_off(n_train * 10);
    let yte = y.split_off(n_train);
    Data {
        xtr: DenseMatrix::new(x, n_train, 10).unwrap(),
        ytr: y,
        xte: DenseMatrix::new(xte, n - n_train, 10).unwrap(),
        yte,
        reference,
    }
}

fn mse(pred: &[f64], y: &[f32]) -> f64 {
    pred.iter()
        .zip(y)
        .map(|(p, t)| (p - *t as f64).powi(2))
        .sum::<f64>()
        / y.len() as f64
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// With at most 101 distinct values per feature the 256-bin histogram search is exact, so a
/// depth-4 tree must partition the training rows as scikit-learn's
/// `DecisionTreeRegressor(max_depth=4)` does, weighted or not (thresholds differ: ours lie
/// between global bin edges, scikit-learn's between the node's own values), and generalise as
/// well.
#[test]
fn trees_match_scikit_learn_exactly_when_binning_is_exact() {
    let d = load();
    let data = BinnedDataset::new(&d.xtr, 256, 1 << 20);
    let rows: Vec<u32> = (0..d.xtr.rows() as u32).collect();
    let opts = TreeOptions {
        max_depth: 4,
        min_samples_leaf: 1,
        max_features: 1.0,
        min_relative_gain: 0.0,
    };
    for (key, weights) in [
        ("tree_depth4_train_pred", vec![1.0; rows.len()]),
        (
            "weighted_tree_depth4_train_pred",
            (0..rows.len()).map(|i| 1.0 + (i % 5) as f64).collect(),
        ),
    ] {
        let tree = RegressionTree::fit(
            &data,
            &rows,
            &d.ytr,
            &weights,
            &opts,
            &mut ChaCha8Rng::seed_from_u64(0),
            None,
        );
        let expected = floats(&d.reference[key]);
        let mut worst = 0.0f64;
        for (r, e) in expected.iter().enumerate() {
            worst = worst.max((tree.predict(d.xtr.row(r)) as f64 - e).abs());
        }
        assert!(worst < 1e-4, "{key}: largest difference {worst}");
        if key == "tree_depth4_train_pred" {
            let ours = mse(
                &(0..d.xte.rows())
                    .map(|r| tree.predict(d.xte.row(r)) as f64)
                    .collect::<Vec<_>>(),
                &d.yte,
            );
            let sk = d.reference["tree_depth4_test_mse"].as_f64().unwrap();
            assert!((ours - sk).abs() < 0.05 * sk, "test MSE {ours} vs {sk}");
        }
    }
}

/// Test MSE of AdaBoost.R2 (50 depth-4 trees, 5 seeds) within 10% of scikit-learn's
/// `AdaBoostRegressor` for each loss, in both sampling modes, and far better than one tree.
#[test]
fn adaboost_r2_matches_scikit_learn_accuracy() {
    let d = load();
    let data = BinnedDataset::new(&d.xtr, 256, 1 << 20);
    let rows: Vec<u32> = (0..d.xtr.rows() as u32).collect();
    let tree_mse = d.reference["tree_depth4_test_mse"].as_f64().unwrap();
    for loss in [Loss::Linear, Loss::Square, Loss::Exponential] {
        let name = format!("{loss:?}").to_lowercase();
        let sk = d.reference["adaboost_depth4_50"][&name]["test_mse_mean"]
            .as_f64()
            .unwrap();
        for sampling in [Sampling::Resample, Sampling::Weighted] {
            let mut total = 0.0;
            for seed in 0..5 {
                let opts = AdaBoostOptions {
                    n_estimators: 50,
                    loss,
                    sampling,
                    tree: TreeOptions {
                        max_depth: 4,
                        min_samples_leaf: 1,
                        ..Default::default()
                    },
                    seed,
                    ..Default::default()
                };
                let m = AdaBoostR2::fit_rows(&data, &rows, &d.ytr, None, &opts).unwrap();
                total += mse(&m.predict(&d.xte), &d.yte);
            }
            let ours = total / 5.0;
            eprintln!(
                "{name} {sampling:?}: ours {ours:.3}, scikit-learn {sk:.3}, one tree {tree_mse:.3}"
            );
            assert!(
                ours <= 1.10 * sk && ours >= 0.8 * sk,
                "{name} {sampling:?}: test MSE {ours:.3} vs scikit-learn {sk:.3}"
            );
            assert!(ours < 0.7 * tree_mse);
        }
    }
}

#[test]
fn training_is_deterministic_for_a_seed_and_varies_with_it() {
    let d = load();
    let opts = AdaBoostOptions {
        n_estimators: 10,
        tree: TreeOptions {
            max_depth: 5,
            max_features: 0.5,
            ..Default::default()
        },
        seed: 7,
        ..Default::default()
    };
    let a = AdaBoostR2::fit(&d.xtr, &d.ytr, &opts).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = pool.install(|| AdaBoostR2::fit(&d.xtr, &d.ytr, &opts).unwrap());
    assert_eq!(a, b);
    let c = AdaBoostR2::fit(&d.xtr, &d.ytr, &AdaBoostOptions { seed: 8, ..opts }).unwrap();
    assert_ne!(a, c);
    // Feature importance: x0..x4 carry the signal, x5..x9 are noise.
    let g = &a.feature_gains;
    let weakest_signal = g[..5].iter().cloned().fold(f64::INFINITY, f64::min);
    let strongest_noise = g[5..].iter().cloned().fold(0.0, f64::max);
    assert!(weakest_signal > strongest_noise, "{g:?}");
}
