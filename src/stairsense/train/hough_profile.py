"""Training the hough-profile method: feature vectors of a labelled data set, fitted
classifiers, and the paper's protocol over them."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from stairsense import __version__
from stairsense.eval.dataset import Sample, load_sample
from stairsense.eval.protocol import holdout_and_cross_validation
from stairsense.methods.hough_profile import (
    CLASSIFIERS,
    HoughProfileModel,
    ProfileParams,
    calibrated_classifier,
    frame_feature,
    make_classifier,
)


@dataclass
class LabelledFeatures:
    """Feature vectors of a data set under one :class:`ProfileParams`.

    ``labels`` (N,) true labels; ``vectors`` (N, L) float64, a NaN row where the frame gave
    no feature; ``unusable`` (N,) the frame can give none at all (no colour image).
    """

    params: ProfileParams
    labels: np.ndarray
    vectors: np.ndarray
    unusable: np.ndarray

    @property
    def found(self) -> np.ndarray:
        """(N,) bool: the frame gave a feature vector."""
        return np.isfinite(self.vectors[:, 0])


def labelled_features(samples: Sequence[Sample], params_list: Sequence[ProfileParams],
                      progress: bool = False) -> list[LabelledFeatures]:
    """The features of every sample under each of ``params_list``, each frame read once."""
    labels = []
    vectors = [np.full((len(samples), p.profile_length), np.nan) for p in params_list]
    unusable = [np.zeros(len(samples), bool) for _ in params_list]
    for index, sample in enumerate(tqdm(samples, desc="features", unit="frame",
                                        file=sys.stderr, disable=not progress)):
        frame, truth = load_sample(sample, index)
        labels.append(truth.label)
        for k, params in enumerate(params_list):
            feature = frame_feature(frame, params)
            unusable[k][index] = feature.unusable_input
            if feature.vector is not None:
                vectors[k][index] = feature.vector
    labels = np.array(labels)
    return [LabelledFeatures(p, labels, v, u) for p, v, u in zip(params_list, vectors, unusable)]


def training_rows(features: LabelledFeatures, classes: Sequence[str]) -> np.ndarray:
    """Indices of the samples a model of ``classes`` trains on: a feature and a label
    among ``classes``."""
    return np.flatnonzero(features.found & np.isin(features.labels, list(classes)))


def fit_model(features: LabelledFeatures, classes: Sequence[str],
              classifiers: Sequence[str] = CLASSIFIERS, seed: int = 0,
              source: dict | None = None) -> HoughProfileModel:
    """Classifiers ``classifiers`` (calibrated, :func:`calibrated_classifier`) fitted on
    the samples of ``classes`` with a feature;
    ``source`` (where the data came from) goes into the model's ``training`` record."""
    rows = training_rows(features, classes)
    if len(rows) == 0 or len(set(features.labels[rows])) < 2:
        raise ValueError("fewer than two classes among the frames with a feature line; "
                         "need frames of at least two of " + ", ".join(classes))
    x, y = features.vectors[rows], features.labels[rows]
    fitted = {name: calibrated_classifier(name, seed).fit(x, y) for name in classifiers}
    lineless = ~features.found & ~features.unusable
    none_share = float(np.mean(features.labels[lineless] == "none")) if lineless.any() else 1.0
    per_class = {str(c): int(np.sum(features.labels == c)) for c in sorted(set(features.labels))}
    trained = {c: int(np.sum(y == c)) for c in classes}
    training = {"source": source or {}, "seed": seed, "frames": len(features.labels),
                "frames_per_label": per_class, "trained_per_class": trained,
                "without_feature": int(lineless.sum()), "stairsense_version": __version__}
    return HoughProfileModel(features.params, tuple(classes), fitted, none_share, training)


def paper_protocol(features: LabelledFeatures, classes: Sequence[str],
                   classifiers: Sequence[str] = CLASSIFIERS, rows: np.ndarray | None = None,
                   seed: int = 0) -> dict[str, dict]:
    """Per classifier, :func:`~stairsense.eval.protocol.holdout_and_cross_validation`
    (70/30 split, 10-fold cross validation) over ``rows`` (default: every training row)."""
    rows = training_rows(features, classes) if rows is None else rows
    x, y = features.vectors[rows], features.labels[rows]
    return {name: holdout_and_cross_validation(x, y, lambda n=name: make_classifier(n, seed),
                                               classes, seed=seed)
            for name in classifiers}
