#!/usr/bin/env python3
"""Reference numbers for bodymark's AdaBoost.R2 (crates/landmark/src/boost) from scikit-learn.

Writes crates/landmark/tests/data/friedman1.csv (a fixed Friedman #1 data set, features rounded
to 2 decimals so that histogram binning with 256 bins is exact) and
crates/landmark/tests/data/friedman1_sklearn.json (scikit-learn's results on it), which
crates/landmark/tests/boost.rs compares against.

Usage (needs numpy and scikit-learn, e.g. in a virtualenv under /tmp):
    python3 -m venv /tmp/skl && /tmp/skl/bin/pip install scikit-learn
    /tmp/skl/bin/python scripts/boost-reference.py
"""
import json
import os

import numpy as np
import sklearn
from sklearn.ensemble import AdaBoostRegressor
from sklearn.tree import DecisionTreeRegressor

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
OUT = os.path.join(ROOT, "crates", "landmark", "tests", "data")
N_TRAIN, N_TEST = 800, 400


def friedman1(n, rng):
    x = np.round(rng.uniform(size=(n, 10)), 2)
    y = (10 * np.sin(np.pi * x[:, 0] * x[:, 1]) + 20 * (x[:, 2] - 0.5) ** 2
         + 10 * x[:, 3] + 5 * x[:, 4] + rng.normal(size=n))
    return x, np.round(y, 4)


def main():
    rng = np.random.default_rng(20240517)
    x, y = friedman1(N_TRAIN + N_TEST, rng)
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, "friedman1.csv"), "w") as f:
        f.write(",".join([f"x{i}" for i in range(10)] + ["y"]) + "\n")
        for xi, yi in zip(x, y):
            f.write(",".join(f"{v:.2f}" for v in xi) + f",{yi:.4f}\n")
    xtr, ytr, xte, yte = x[:N_TRAIN], y[:N_TRAIN], x[N_TRAIN:], y[N_TRAIN:]
    weights = 1.0 + (np.arange(N_TRAIN) % 5)

    out = {"sklearn_version": sklearn.__version__, "n_train": N_TRAIN, "n_test": N_TEST}
    tree = DecisionTreeRegressor(max_depth=4, random_state=0).fit(xtr, ytr)
    # Histogram trees split between global bin edges, scikit-learn between the node's own
    # values: the partitions of the training rows (so their predictions) agree, test rows may not.
    out["tree_depth4_train_pred"] = [round(float(v), 6) for v in tree.predict(xtr)]
    wtree = DecisionTreeRegressor(max_depth=4, random_state=0).fit(xtr, ytr, sample_weight=weights)
    out["weighted_tree_depth4_train_pred"] = [round(float(v), 6) for v in wtree.predict(xtr)]
    out["tree_depth4_test_mse"] = float(np.mean((tree.predict(xte) - yte) ** 2))
    out["constant_test_mse"] = float(np.mean((ytr.mean() - yte) ** 2))

    boost = {}
    for loss in ["linear", "square", "exponential"]:
        mses, rounds = [], []
        for seed in range(5):
            m = AdaBoostRegressor(DecisionTreeRegressor(max_depth=4), n_estimators=50,
                                  learning_rate=1.0, loss=loss, random_state=seed).fit(xtr, ytr)
            mses.append(float(np.mean((m.predict(xte) - yte) ** 2)))
            rounds.append(len(m.estimators_))
        boost[loss] = {"test_mse_mean": float(np.mean(mses)), "test_mse": mses, "rounds": rounds}
    out["adaboost_depth4_50"] = boost
    with open(os.path.join(OUT, "friedman1_sklearn.json"), "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print(json.dumps({k: v for k, v in out.items() if "pred" not in k}, indent=1))


if __name__ == "__main__":
    main()
