"""Classifier evaluation as the published papers did it: a stratified hold-out split and
k-fold cross validation over feature vectors, per-class accuracy beside the overall one."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np


def balanced_subset(labels: np.ndarray, n: int, classes: Sequence[str], seed: int = 0) -> np.ndarray:
    """Indices of ``n`` samples drawn at random (seeded), as equal a share of each of
    ``classes`` as ``n`` allows, in ascending order; ValueError when a class has too few."""
    labels = np.asarray(labels)
    rng = np.random.default_rng(seed)
    shares = [n // len(classes) + (i < n % len(classes)) for i in range(len(classes))]
    picked = []
    for cls, share in zip(classes, shares):
        pool = np.flatnonzero(labels == cls)
        if len(pool) < share:
            raise ValueError(f"class {cls!r} has {len(pool)} samples, {share} needed")
        picked.append(rng.choice(pool, share, replace=False))
    return np.sort(np.concatenate(picked))


def class_accuracies(truth: np.ndarray, predicted: np.ndarray,
                     classes: Sequence[str]) -> dict[str, float]:
    """``overall`` accuracy and, per class, the share of its samples classified right."""
    truth, predicted = np.asarray(truth), np.asarray(predicted)
    out = {"overall": float(np.mean(truth == predicted))}
    for cls in classes:
        mask = truth == cls
        out[cls] = float(np.mean(predicted[mask] == cls)) if mask.any() else float("nan")
    return out


def holdout_and_cross_validation(features: np.ndarray, labels: np.ndarray,
                                 make_classifier: Callable[[], object],
                                 classes: Sequence[str], test_share: float = 0.3,
                                 folds: int = 10, seed: int = 0) -> dict:
    """The paper protocol for one classifier: ``holdout`` (fit on a stratified
    ``1 - test_share``, accuracies on the rest) and ``cross_validation`` (stratified
    ``folds``-fold: accuracies of the pooled out-of-fold predictions, plus the mean and
    standard deviation of the per-fold overall accuracy). ``make_classifier()`` returns a
    fresh scikit-learn estimator."""
    from sklearn.model_selection import StratifiedKFold, train_test_split

    features, labels = np.asarray(features), np.asarray(labels)
    train, test = train_test_split(np.arange(len(labels)), test_size=test_share,
                                   stratify=labels, random_state=seed)
    model = make_classifier().fit(features[train], labels[train])
    holdout = class_accuracies(labels[test], model.predict(features[test]), classes)
    holdout["test_samples"] = len(test)

    predicted = np.empty(len(labels), dtype=labels.dtype)
    fold_accuracy = []
    splitter = StratifiedKFold(n_splits=folds, shuffle=True, random_state=seed)
    for fold_train, fold_test in splitter.split(features, labels):
        fold_model = make_classifier().fit(features[fold_train], labels[fold_train])
        predicted[fold_test] = fold_model.predict(features[fold_test])
        fold_accuracy.append(np.mean(predicted[fold_test] == labels[fold_test]))
    cv = class_accuracies(labels, predicted, classes)
    cv["fold_mean"] = float(np.mean(fold_accuracy))
    cv["fold_std"] = float(np.std(fold_accuracy))
    cv["folds"] = folds
    return {"samples": len(labels), "holdout": holdout, "cross_validation": cv}
