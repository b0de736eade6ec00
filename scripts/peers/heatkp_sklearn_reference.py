#!/usr/bin/env python3
"""Reference outputs of scikit-learn for the heatkp classifiers' tests.

Writes crates/landmark/tests/data/heatkp_sklearn.json: random descriptors of three classes
(float32 values), the K-NN posteriors of `KNeighborsClassifier(n_neighbors=5,
algorithm="brute")`, and, in the angular-dissimilarity space of the first rows as
prototypes, the classes predicted by `LinearDiscriminantAnalysis(solver="lsqr",
shrinkage=0.01)`.

    python3 -m venv /tmp/skl && /tmp/skl/bin/pip install scikit-learn==1.5.2 numpy
    /tmp/skl/bin/python scripts/peers/heatkp_sklearn_reference.py
"""
import json
import os

import numpy as np
import sklearn
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.neighbors import KNeighborsClassifier

rng = np.random.default_rng(2002)
dims, per_class, test_n = 8, 40, 45
centres = rng.uniform(0.0, 1.0, size=(3, dims))
train = np.vstack([c + 0.25 * rng.standard_normal((per_class, dims)) for c in centres])
labels = np.repeat(np.arange(3), per_class)
test = np.vstack([c + 0.25 * rng.standard_normal((test_n // 3, dims)) for c in centres])
train = np.abs(train).astype(np.float32).astype(np.float64)
test = np.abs(test).astype(np.float32).astype(np.float64)

knn = KNeighborsClassifier(n_neighbors=5, algorithm="brute").fit(train, labels)
proba = knn.predict_proba(test)

protos = train[::6]


def angular(x, p):
    xn = x / np.linalg.norm(x, axis=1, keepdims=True)
    pn = p / np.linalg.norm(p, axis=1, keepdims=True)
    return np.arccos(np.clip(xn @ pn.T, -1.0, 1.0))


lda = LinearDiscriminantAnalysis(solver="lsqr", shrinkage=0.01).fit(angular(train, protos), labels)
lda_pred = lda.predict(angular(test, protos))

out = {
    "generator": f"scripts/peers/heatkp_sklearn_reference.py, scikit-learn {sklearn.__version__}",
    "dims": dims,
    "train": train.tolist(),
    "labels": labels.tolist(),
    "test": test.tolist(),
    "knn5_proba": proba.tolist(),
    "prototype_rows": list(range(0, len(train), 6)),
    "lda_angular_pred": lda_pred.tolist(),
}
path = os.path.join(os.path.dirname(__file__), "..", "..", "crates", "landmark", "tests", "data",
                    "heatkp_sklearn.json")
with open(path, "w") as f:
    json.dump(out, f)
print("wrote", os.path.normpath(path))
