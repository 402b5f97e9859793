"""Training data and settings of the pointnet method (numpy): voxel clouds of a data set,
the stratified validation split, augmentation, and the temperature of the confidences.
The network, its training loop and the ONNX export are in
:mod:`stairsense.train.pointnet_torch` (torch, the ``learn`` extra).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from stairsense.eval.dataset import Sample, load_sample
from stairsense.methods.pointnet import (
    CLASSES,
    CloudParams,
    normalize_cloud,
    sample_fixed,
    softmax,
    voxel_cloud,
)


# ---------------------------------------------------------------------------- data
@dataclass
class VoxelClouds:
    """Voxel-down-sampled clouds of a data set, before sampling and normalisation.

    ``clouds``: per usable frame an (M_i, 3) float32 array; ``up``: (K, 3) the up
    direction of each in the cloud's own axes (the rotation axis of the augmentation);
    ``labels``: (K,) their true labels; ``skipped``: frames that gave no cloud.
    """

    params: CloudParams
    clouds: list[np.ndarray]
    up: np.ndarray
    labels: np.ndarray
    skipped: int = 0


def voxel_clouds(samples: Sequence[Sample], params: CloudParams,
                 progress: bool = False) -> VoxelClouds:
    """The voxel clouds (:func:`~stairsense.methods.pointnet.voxel_cloud`)
    of ``samples``; frames whose true label is not one of :data:`CLASSES` or that give no
    cloud are skipped. A frame without gravity trains the camera-frame variant with the
    camera's -y as its rotation axis."""
    clouds, ups, labels, skipped = [], [], [], 0
    for index, sample in enumerate(tqdm(samples, desc="clouds", unit="frame", file=sys.stderr,
                                        disable=not progress)):
        frame, truth = load_sample(sample, index)
        prepared = voxel_cloud(frame, params)
        if prepared.points is None or truth.label not in CLASSES:
            skipped += 1
            continue
        clouds.append(prepared.points)
        if params.level:
            ups.append((0.0, 0.0, 1.0))
        elif frame.gravity is not None:
            ups.append(tuple(-np.asarray(frame.gravity, float)))
        else:
            ups.append((0.0, -1.0, 0.0))
        labels.append(truth.label)
    return VoxelClouds(params, clouds, np.array(ups, np.float32).reshape(-1, 3),
                       np.array(labels), skipped)


def stratified_split(labels: np.ndarray, share: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices (train, validation) with ``share`` of each label in validation (at least
    one of each label that has two or more samples)."""
    rng = np.random.default_rng(seed)
    train, val = [], []
    for label in sorted(set(labels.tolist())):
        index = rng.permutation(np.flatnonzero(labels == label))
        n_val = round(share * len(index))
        n_val = min(max(n_val, 1 if len(index) > 1 else 0), len(index) - 1)
        val.extend(index[:n_val])
        train.extend(index[n_val:])
    return np.sort(np.array(train, int)), np.sort(np.array(val, int))


@dataclass(frozen=True)
class Augmentation:
    """Per-cloud random changes during training: a rotation about gravity within
    +-``rotation_deg``, a scale in ``scale_range``, Gaussian jitter of ``jitter_sigma``
    clipped at ``jitter_clip`` (normalised units), and dropout of a random share of up to
    ``max_dropout`` of the points (each replaced by the first point, so the size stays)."""

    rotation_deg: float = 45.0  # a worn or mounted camera faces the way it goes
    scale_range: tuple[float, float] = (0.8, 1.25)
    jitter_sigma: float = 0.005  # of the cloud's radius, about 1.5 cm: under a riser's height
    jitter_clip: float = 0.02
    max_dropout: float = 0.5


def batch_clouds(data: VoxelClouds, index: np.ndarray, rng: np.random.Generator,
                 augmentation: Augmentation | None) -> np.ndarray:
    """(B, n, 3) float32 network inputs of the clouds ``index``: sampled to ``n`` points,
    normalised and, with ``augmentation``, changed at random."""
    n = data.params.points
    batch = np.stack([normalize_cloud(sample_fixed(data.clouds[i], n, rng)) for i in index])
    if augmentation is None:
        return batch
    a = augmentation
    angles = np.radians(rng.uniform(-a.rotation_deg, a.rotation_deg, len(index)))
    axes = data.up[index] / np.linalg.norm(data.up[index], axis=1, keepdims=True)
    turns = Rotation.from_rotvec(axes * angles[:, None]).as_matrix()
    batch = batch @ turns.transpose(0, 2, 1)
    batch *= rng.uniform(*a.scale_range, (len(index), 1, 1))
    batch += np.clip(rng.normal(0.0, a.jitter_sigma, batch.shape), -a.jitter_clip, a.jitter_clip)
    for b in range(len(index)):
        drop = rng.random(n) < rng.uniform(0.0, a.max_dropout)
        batch[b, drop] = batch[b, 0]
    return batch.astype(np.float32)


# ---------------------------------------------------------------------------- training
#: Learning-rate schedules: "step" (times ``lr_decay`` every ``lr_step_epochs``, the
#: PointNet paper's) and "cosine" (half a cosine from the learning rate down to 0 over
#: ``epochs``).
LR_SCHEDULES = ("step", "cosine")


@dataclass(frozen=True)
class TrainingParams:
    """How the network is trained (defaults: the PointNet paper's optimiser settings).

    ``ema_decay`` > 0 also keeps an exponential moving average of the weights (updated
    every batch with that decay), its batch-norm statistics measured anew each epoch on
    ``bn_clouds`` training clouds; each epoch, the weights as trained and their average
    are validated, and the better one is a candidate for the best epoch (from one epoch
    to the next the trained weights swing by several points of validation accuracy)."""

    epochs: int = 60
    batch_size: int = 32
    learning_rate: float = 1e-3
    lr_schedule: str = "step"  # one of LR_SCHEDULES
    lr_decay: float = 0.7  # "step": multiplies the learning rate every ``lr_step_epochs``
    lr_step_epochs: int = 10
    ema_decay: float = 0.0  # > 0: validate and keep a moving average of the weights
    bn_clouds: int = 1024  # training clouds that give the averaged weights' batch-norm statistics
    weight_decay: float = 1e-4
    regularizer_weight: float = 1e-3
    patience: int = 10  # epochs without a better validation accuracy before stopping
    validation_share: float = 0.1
    width: float = 1.0
    dropout: float = 0.3
    augmentation: Augmentation = field(default_factory=Augmentation)

    def __post_init__(self):
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"lr_schedule must be one of {', '.join(LR_SCHEDULES)}, "
                             f"got {self.lr_schedule!r}")
        if not 0 <= self.ema_decay < 1:
            raise ValueError(f"ema_decay must be in [0, 1), got {self.ema_decay}")


def fit_temperature(logits: np.ndarray, targets: np.ndarray) -> float:
    """The temperature T > 0 that minimises the negative log likelihood of ``targets`` (K,)
    under ``softmax(logits / T)`` (K, C) (Guo et al. 2017); 1 for no data."""
    if len(targets) == 0:
        return 1.0

    def nll(log_t):
        p = softmax(logits, np.exp(log_t))
        return -np.mean(np.log(np.clip(p[np.arange(len(targets)), targets], 1e-12, None)))

    return float(np.exp(minimize_scalar(nll, bounds=(-3.0, 3.0), method="bounded").x))
