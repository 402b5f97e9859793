"""Training the pointnet method in torch (the ``learn`` extra) and exporting it to ONNX.

The network is PointNet's classifier (Qi et al. 2017) as Matsumura & Premachandra used it;
``width`` scales every hidden layer (1.0 is the paper's network). Training: Adam (step or
cosine learning-rate schedule), the cross entropy plus the feature transform's
orthogonality regulariser, augmentation of every cloud anew each epoch
(:class:`~stairsense.train.pointnet.Augmentation`), optionally a moving average of the
weights (torch's ``swa_utils``), early stopping on the accuracy of a stratified
validation split, and a temperature fitted on that split's logits for the detector's
confidences.
"""

from __future__ import annotations

import copy
import itertools
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from stairsense import __version__
from stairsense._extras import require
from stairsense.methods.pointnet import (
    CLASSES,
    INPUT_NAME,
    METADATA_KEY,
    OUTPUT_NAME,
    CloudParams,
    PointNetModel,
)
from stairsense.train.pointnet import (
    TrainingParams,
    VoxelClouds,
    batch_clouds,
    fit_temperature,
    stratified_split,
)

torch = require("torch", "training the pointnet method", "learn")
nn = torch.nn


# ---------------------------------------------------------------------------- the network
def _shared_mlp(widths: Sequence[int]) -> nn.Sequential:
    """Per-point layers (1x1 convolutions over (B, C, N)) with batch norm and ReLU."""
    layers = []
    for c_in, c_out in itertools.pairwise(widths):
        layers += [nn.Conv1d(c_in, c_out, 1), nn.BatchNorm1d(c_out), nn.ReLU()]
    return nn.Sequential(*layers)


def _dense(widths: Sequence[int]) -> list:
    layers = []
    for c_in, c_out in itertools.pairwise(widths):
        layers += [nn.Linear(c_in, c_out), nn.BatchNorm1d(c_out), nn.ReLU()]
    return layers


class TNet(nn.Module):
    """A k x k transform from the points (B, k, N): shared MLP 64-128-1024, max pooling,
    fully connected 512-256-k*k, added to the identity (the last layer starts at zero, so
    the transform starts as the identity)."""

    def __init__(self, k: int, width: float = 1.0):
        super().__init__()
        w = [max(1, round(c * width)) for c in (64, 128, 1024, 512, 256)]
        self.k = k
        self.features = _shared_mlp([k, w[0], w[1], w[2]])
        self.head = nn.Sequential(*_dense([w[2], w[3], w[4]]), nn.Linear(w[4], k * k))
        nn.init.zeros_(self.head[-1].weight)
        nn.init.zeros_(self.head[-1].bias)

    def forward(self, x):
        pooled = self.features(x).amax(dim=2)
        eye = torch.eye(self.k, dtype=x.dtype, device=x.device)
        return self.head(pooled).view(-1, self.k, self.k) + eye


class PointNet(nn.Module):
    """PointNet classification: input T-Net (3x3), shared MLP 64-64, feature T-Net
    (64x64), shared MLP 64-128-1024, max pooling, fully connected 512-256-classes with
    dropout before the last layer. ``forward`` takes (B, N, 3) points and returns the
    (B, classes) logits and the (B, 64, 64) feature transform (for the regulariser)."""

    def __init__(self, classes: int = len(CLASSES), width: float = 1.0, dropout: float = 0.3):
        super().__init__()
        w = [max(1, round(c * width)) for c in (64, 128, 1024, 512, 256)]
        self.input_transform = TNet(3, width)
        self.mlp1 = _shared_mlp([3, w[0], w[0]])
        self.feature_transform = TNet(w[0], width)
        self.mlp2 = _shared_mlp([w[0], w[0], w[1], w[2]])
        self.head = nn.Sequential(*_dense([w[2], w[3]]), nn.Linear(w[3], w[4]),
                                  nn.BatchNorm1d(w[4]), nn.ReLU(), nn.Dropout(dropout),
                                  nn.Linear(w[4], classes))

    def forward(self, points):
        x = points.transpose(1, 2)  # (B, 3, N)
        x = torch.bmm(self.input_transform(x), x)
        x = self.mlp1(x)
        transform = self.feature_transform(x)
        x = torch.bmm(transform, x)
        pooled = self.mlp2(x).amax(dim=2)
        return self.head(pooled), transform


class _LogitsOnly(nn.Module):
    """The network as exported: (B, N, 3) points to (B, classes) logits."""

    def __init__(self, net: PointNet):
        super().__init__()
        self.net = net

    def forward(self, points):
        return self.net(points)[0]


def orthogonality_loss(transform) -> torch.Tensor:
    """Mean over the batch of ``||I - A A^T||_F^2`` for (B, k, k) transforms A."""
    k = transform.shape[1]
    eye = torch.eye(k, dtype=transform.dtype, device=transform.device)
    gram = torch.bmm(transform, transform.transpose(1, 2))
    return ((gram - eye) ** 2).sum(dim=(1, 2)).mean()


# ---------------------------------------------------------------------------- training
@dataclass
class TrainingResult:
    """The trained network (best validation epoch), its temperature, and the history."""

    net: PointNet
    temperature: float
    history: list[dict]
    best_epoch: int
    validation: dict
    seconds: float
    threads: int


def evaluate_logits(net: PointNet, data: VoxelClouds, index: np.ndarray, batch_size: int,
                    seed: int) -> np.ndarray:
    """(len(index), C) logits of the clouds ``index`` without augmentation."""
    net.eval()
    rng = np.random.default_rng(seed)
    out = []
    with torch.no_grad():
        for start in range(0, len(index), batch_size):
            x = torch.from_numpy(batch_clouds(data, index[start:start + batch_size], rng, None))
            out.append(net(x)[0].numpy())
    return np.concatenate(out) if out else np.empty((0, len(CLASSES)))


def _batches(index: np.ndarray, batch_size: int):
    """Consecutive slices of ``index`` of ``batch_size`` (the last one shorter), without a
    last one of a single cloud: batch norm cannot train on a batch of one."""
    if len(index) % batch_size == 1:
        index = index[:-1]
    return (index[start:start + batch_size] for start in range(0, len(index), batch_size))


def _measure_batch_norm(net: PointNet, data: VoxelClouds, train: np.ndarray,
                        params: TrainingParams, rng: np.random.Generator) -> None:
    """Set the batch-norm statistics of ``net`` (the averaged weights: an average of the
    statistics of other weights does not fit them) from ``params.bn_clouds`` plain clouds
    drawn by ``rng`` among ``train``; in a fork of torch's random state (dropout draws
    from it), so that the training goes on alike."""
    sample = rng.permutation(train)[:params.bn_clouds]
    with torch.random.fork_rng():
        torch.optim.swa_utils.update_bn(
            (torch.from_numpy(batch_clouds(data, index, rng, None))
             for index in _batches(sample, params.batch_size)), net)


def _rank(score: tuple[float, float]) -> tuple[float, float]:
    """The order of (validation accuracy, loss) scores: accuracy first, then lower loss."""
    return score[0], -score[1]


def _validate(net: PointNet, data: VoxelClouds, val: np.ndarray, targets: np.ndarray,
              batch_size: int, seed: int) -> tuple[float, float]:
    """(accuracy, mean cross entropy) of ``net`` on the clouds ``val`` (true classes
    ``targets[val]``)."""
    logits = evaluate_logits(net, data, val, batch_size, seed)
    loss = nn.functional.cross_entropy(torch.from_numpy(logits), torch.from_numpy(targets[val]))
    return float(np.mean(logits.argmax(axis=1) == targets[val])), float(loss)


def train_pointnet(data: VoxelClouds, params: TrainingParams | None = None, seed: int = 0,
                   progress: bool = False,
                   on_epoch: Callable[[dict], None] | None = None) -> TrainingResult:
    """A PointNet trained on ``data`` (see the module docstring) with ``params`` (default
    :class:`TrainingParams`), seeded by ``seed``; torch's CPU threads as set outside.
    ``progress``: a progress bar with the loss and validation accuracy on stderr;
    ``on_epoch``: called with each epoch's record (epoch, loss, val_accuracy, val_loss)."""
    params = params or TrainingParams()
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    targets = np.array([CLASSES.index(label) for label in data.labels])
    train, val = stratified_split(data.labels, params.validation_share, seed)
    if len(train) == 0 or len(set(targets[train].tolist())) < 2:
        raise ValueError("need training clouds of at least two classes")
    net = PointNet(len(CLASSES), params.width, params.dropout)
    optimizer = torch.optim.Adam(net.parameters(), lr=params.learning_rate,
                                 weight_decay=params.weight_decay)
    if params.lr_schedule == "cosine":
        schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, params.epochs)
    else:
        schedule = torch.optim.lr_scheduler.StepLR(optimizer, params.lr_step_epochs,
                                                   params.lr_decay)
    swa = torch.optim.swa_utils
    average = (swa.AveragedModel(net, multi_avg_fn=swa.get_ema_multi_avg_fn(params.ema_decay))
               if params.ema_decay > 0 else None)
    loss_fn = nn.CrossEntropyLoss()
    best = (-1.0, np.inf)
    best_state, best_epoch, history = None, 0, []
    started = time.perf_counter()
    bar = tqdm(range(1, params.epochs + 1), desc="pointnet", unit="epoch", file=sys.stderr,
               disable=not progress)
    for epoch in bar:
        net.train()
        losses = []
        for index in _batches(rng.permutation(train), params.batch_size):
            x = torch.from_numpy(batch_clouds(data, index, rng, params.augmentation))
            y = torch.from_numpy(targets[index])
            logits, transform = net(x)
            loss = loss_fn(logits, y) + params.regularizer_weight * orthogonality_loss(transform)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            if average is not None:
                average.update_parameters(net)
            losses.append(loss.item())
        schedule.step()
        record = {"epoch": epoch, "loss": float(np.mean(losses))}
        candidates = {"weights": net}
        if average is not None:
            _measure_batch_norm(average.module, data, train, params,
                                np.random.default_rng([seed, epoch]))
            candidates["average"] = average.module
        if len(val):
            scores = {name: _validate(candidate, data, val, targets, 4 * params.batch_size, seed)
                      for name, candidate in candidates.items()}
            kept = max(scores, key=lambda name: _rank(scores[name]))
            score, judged = scores[kept], candidates[kept]
            record.update(val_accuracy=score[0], val_loss=score[1])
            if average is not None:
                record.update({f"val_accuracy_{name}": scores[name][0] for name in scores},
                              kept=kept)
        else:
            score, judged = (0.0, record["loss"]), net
        history.append(record)
        if on_epoch is not None:
            on_epoch(record)
        bar.set_postfix(loss=f"{record['loss']:.3f}",
                        val_acc=f"{record.get('val_accuracy', float('nan')):.3f}")
        if _rank(score) > _rank(best):
            best, best_epoch, best_state = score, epoch, copy.deepcopy(judged.state_dict())
        elif epoch - best_epoch >= params.patience:
            break
    net.load_state_dict(best_state)
    net.eval()
    validation = {"clouds": len(val)}
    temperature = 1.0
    if len(val):
        logits = evaluate_logits(net, data, val, 4 * params.batch_size, seed)
        temperature = fit_temperature(logits, targets[val])
        validation["accuracy"] = float(np.mean(logits.argmax(axis=1) == targets[val]))
    return TrainingResult(net, temperature, history, best_epoch, validation,
                          time.perf_counter() - started, torch.get_num_threads())


# ---------------------------------------------------------------------------- export
def export_onnx(net: PointNet, params: CloudParams, path, temperature: float = 1.0,
                training: dict | None = None) -> None:
    """Write ``net`` (eval mode) to the ONNX file ``path``: input ``points`` (batch, n, 3),
    output ``logits`` (batch, 3), the pre-processing ``params``, classes, ``temperature``
    and ``training`` record in the metadata (:meth:`PointNetModel.metadata`)."""
    onnx = require("onnx", "exporting the pointnet method", "learn")
    net.eval()
    example = torch.zeros(2, params.points, 3)
    torch.onnx.export(_LogitsOnly(net).eval(), (example,), str(path), input_names=[INPUT_NAME],
                      output_names=[OUTPUT_NAME], dynamo=True, verbose=False,
                      dynamic_shapes={"points": {0: torch.export.Dim("batch")}})
    proto = onnx.load(str(path))
    entry = proto.metadata_props.add()
    entry.key = METADATA_KEY
    entry.value = PointNetModel.metadata(params, CLASSES, temperature, training or {})
    proto.producer_name = f"stairsense {__version__}"
    onnx.save(proto, str(path))
