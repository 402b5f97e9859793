"""Method "pointnet": PointNet classification of a point cloud into downstairs, upstairs or
no stairs, after "Deep-Learning-Based Stair Detection Using 3D Point Cloud Data for
Preventing Walking Accidents of the Visually Impaired" (Matsumura & Premachandra, IEEE
Access 2022), run with onnxruntime so that detection needs no torch.

Pre-processing (:func:`prepare_cloud`), numpy only:

1. **Cloud**: camera-frame points of the depth image (every few pixels, about
   ``grid_rows`` x ``grid_cols`` of them; voxel down-sampling makes the density even
   anyway) or the frame's unorganized points.
2. **Region in front of the wearer**: points ``forward_range_m`` ahead of the camera and
   at most ``half_width_m`` to either side. The paper's variant measures both in the
   camera frame (z ahead, x aside). The *levelled* variant (``level=True``) first rotates
   the cloud into gravity-aligned axes (x forward, y left, z up, the SPEC floor frame's
   axes): gravity from the IMU refined by the plane of the floor where a depth image
   shows one (:func:`stairsense.geometry.gravity.imu_refined_up`: an IMU a few degrees
   off tilts the whole cloud), or estimated from the floor's normals without one.
3. **Voxel down-sampling**: one point per occupied voxel of ``voxel_size_m``, at the
   centroid of its points (:func:`stairsense.geometry.voxel_downsample`).
4. **Fixed size**: ``points`` of the voxel points drawn at random without replacement, or
   all of them and repeats when there are fewer (a repeated point changes nothing for
   PointNet's max pooling); fewer than ``min_points`` voxels give no estimate.
5. **Normalisation**, the paper's equation (1): subtract the centroid, divide by the
   largest distance from it: the cloud fills the unit ball (:func:`normalize_cloud`).

The network (``stairsense.train.pointnet``, torch) is PointNet's classifier: input T-Net,
shared MLP 64-64, feature T-Net, shared MLP 64-128-1024, max pooling, fully connected
512-256-3 with dropout. Its logits divided by the model's temperature (fitted on the
validation split) give the probabilities; the confidence of a report is the probability
of its label. Model files are ONNX with the pre-processing parameters, classes,
temperature and training record in the metadata; onnxruntime runs only the ONNX graph,
so loading a model runs no code from it.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from stairsense._extras import require
from stairsense.errors import InputError
from stairsense.geometry.frames import floor_from_camera_rotation
from stairsense.geometry.gravity import frame_up, imu_refined_up
from stairsense.geometry.organized import (
    clear_copied_depth,
    frame_depth_image,
    grid_points,
    grid_steps,
)
from stairsense.geometry.pointcloud import voxel_downsample
from stairsense.methods.base import StageClock, label_report, none_report, shipped_model_path
from stairsense.types import Frame, StairReport

#: The paper's classes, in its order: downstairs, upstairs, other.
CLASSES = ("down", "up", "none")
MODEL_FORMAT = "stairsense.pointnet/1"
METADATA_KEY = "stairsense"
SHIPPED_MODEL = "pointnet.onnx"
SHIPPED_LEVELLED_MODEL = "pointnet_levelled.onnx"
INPUT_NAME, OUTPUT_NAME = "points", "logits"


@dataclass(frozen=True)
class CloudParams:
    """How a frame becomes the network's input: ``points`` x 3, in the unit ball."""

    points: int = 512
    voxel_size_m: float = 0.05
    forward_range_m: tuple[float, float] = (0.2, 6.5)  # as far as the stairs a user is told of
    half_width_m: float = 1.0
    level: bool = False
    min_points: int = 32  # occupied voxels in the region, fewer give no estimate
    grid_rows: int = 160
    grid_cols: int = 212

    def __post_init__(self):
        object.__setattr__(self, "forward_range_m", tuple(float(v) for v in self.forward_range_m))
        if self.points < 8:
            raise ValueError(f"points must be at least 8, got {self.points}")
        if not self.voxel_size_m > 0:
            raise ValueError(f"voxel_size_m must be positive, got {self.voxel_size_m}")
        near, far = self.forward_range_m
        if not 0 <= near < far:
            raise ValueError(f"forward_range_m must be 0 <= near < far, got {self.forward_range_m}")
        if not self.half_width_m > 0:
            raise ValueError(f"half_width_m must be positive, got {self.half_width_m}")
        if not 1 <= self.min_points:
            raise ValueError(f"min_points must be at least 1, got {self.min_points}")


# ---------------------------------------------------------------------------- pre-processing
def sample_fixed(points: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 3): ``n`` of the (M, 3) ``points`` drawn without replacement when M >= n, else
    all M and ``n - M`` repeats drawn among them; ValueError when M is 0."""
    m = len(points)
    if m == 0:
        raise ValueError("cannot sample from an empty cloud")
    if m >= n:
        index = rng.choice(m, n, replace=False)
    else:
        index = np.concatenate([np.arange(m), rng.choice(m, n - m, replace=True)])
    return points[index]


def normalize_cloud(points: np.ndarray) -> np.ndarray:
    """(N, 3) float32 ``(p - centroid) / max |p - centroid|``, the paper's equation (1):
    centroid at the origin, the farthest point on the unit sphere (a cloud of one point,
    or of identical points, becomes zeros); ValueError for an empty cloud."""
    p = np.asarray(points, dtype=np.float64)
    if len(p) == 0:
        raise ValueError("cannot normalise an empty cloud")
    centred = p - p.mean(axis=0)
    radius = np.sqrt((centred ** 2).sum(axis=1).max())
    return (centred / radius if radius > 0 else centred).astype(np.float32)


def front_region(points_m: np.ndarray, params: CloudParams,
                 rotation: np.ndarray | None = None) -> np.ndarray:
    """The (K, 3) points of the camera-frame (N, 3) ``points_m`` in front of the wearer:
    ``forward_range_m`` ahead, at most ``half_width_m`` aside. Without ``rotation``
    measured in the camera frame (z ahead, x aside) and returned in it; with a (3, 3)
    floor-from-camera ``rotation``, the points are rotated by it first (x ahead, y aside,
    z up) and returned rotated."""
    p = np.asarray(points_m, dtype=np.float32)
    if rotation is None:
        ahead, aside = p[:, 2], p[:, 0]
    else:
        p = p @ np.asarray(rotation, dtype=np.float32).T
        ahead, aside = p[:, 0], p[:, 1]
    near, far = params.forward_range_m
    keep = (ahead >= near) & (ahead <= far) & (np.abs(aside) <= params.half_width_m)
    return p[keep]


@dataclass
class PreparedCloud:
    """A frame's network input: ``points`` (n, 3) float32 in the unit ball, or None with
    ``reason``; ``voxels``: occupied voxels in the region; ``gravity``: ``"imu"`` or
    ``"estimated"`` for the levelled variant, else None."""

    points: np.ndarray | None
    voxels: int = 0
    reason: str | None = None
    gravity: str | None = None


def camera_points(frame: Frame, params: CloudParams) -> tuple[np.ndarray, np.ndarray | None]:
    """The frame's camera-frame points (N, 3) float32, finite only, and the organized
    grid (h, w, 3) they came from (None for an unorganized frame of fewer than 100 points).

    The grid keeps about ``grid_rows`` x ``grid_cols`` pixels. An unorganized cloud is
    first seen by a virtual pinhole camera
    (:func:`~stairsense.geometry.organized.frame_depth_image`) and thinned the same way,
    so that its far surfaces fill voxels as sparsely as a depth image's do: the voxel
    counts the network learnt from do not depend on the input's kind. A hole-filling
    filter's copies of depth are left out (:func:`~stairsense.geometry.organized.copied_depth`).
    """
    image = frame_depth_image(frame)
    if image is None:
        p = frame.points_m
        return p[np.isfinite(p).all(axis=1)], None
    depth, intrinsics = image
    rs, cs = grid_steps(depth.shape, params.grid_rows, params.grid_cols)
    grid = clear_copied_depth(grid_points(depth, intrinsics, rs, cs))
    flat = grid.reshape(-1, 3)
    return flat[np.isfinite(flat[:, 2])], grid


def voxel_cloud(frame: Frame, params: CloudParams) -> PreparedCloud:
    """Steps 1-3 of the module docstring: ``points`` are the voxel points (M, 3) of the
    region in front of the camera, un-normalised (training samples and augments them anew
    every epoch), or None with ``reason``."""
    points, grid = camera_points(frame, params)
    rotation, gravity = None, None
    if params.level:
        up, gravity = frame_up(frame.gravity, grid)
        if gravity == "imu" and frame.is_organized:
            # A levelled cloud is only as level as its gravity.
            up = imu_refined_up(frame.gravity, grid)
        if up is None:
            return PreparedCloud(None, reason="no gravity and no floor to estimate it from: "
                                              "the levelled variant cannot level the cloud")
        try:
            rotation = floor_from_camera_rotation(-up)
        except ValueError as err:
            return PreparedCloud(None, reason=str(err), gravity=gravity)
    voxels = voxel_downsample(front_region(points, params, rotation), params.voxel_size_m)
    if len(voxels) < params.min_points:
        return PreparedCloud(None, len(voxels), gravity=gravity,
                             reason=f"{len(voxels)} occupied voxels in front of the camera, "
                                    f"fewer than the {params.min_points} required")
    return PreparedCloud(voxels, len(voxels), gravity=gravity)


def prepare_cloud(frame: Frame, params: CloudParams, rng: np.random.Generator) -> PreparedCloud:
    """The network input of one frame (module docstring, steps 1-5): :func:`voxel_cloud`,
    sampled to ``params.points`` by ``rng`` and normalised."""
    prepared = voxel_cloud(frame, params)
    if prepared.points is not None:
        prepared.points = normalize_cloud(sample_fixed(prepared.points, params.points, rng))
    return prepared


def softmax(logits: np.ndarray, temperature: float = 1.0) -> np.ndarray:
    """Row-wise softmax of (B, C) ``logits / temperature``."""
    z = np.asarray(logits, dtype=np.float64) / temperature
    z = np.exp(z - z.max(axis=-1, keepdims=True))
    return z / z.sum(axis=-1, keepdims=True)


# ---------------------------------------------------------------------------- model files
@dataclass
class PointNetModel:
    """A PointNet ONNX model with what it needs around it.

    ``session``: the onnxruntime session, input ``points`` (B, n, 3) float32, output
    ``logits`` (B, 3) in the order of ``classes``; ``params``: the pre-processing it was
    trained with; ``temperature``: divides the logits before the softmax; ``training``:
    where the model came from (data set, seed, epochs, times, validation scores).
    """

    session: object
    params: CloudParams
    classes: tuple[str, ...]
    temperature: float = 1.0
    training: dict = field(default_factory=dict)

    def logits(self, clouds: np.ndarray) -> np.ndarray:
        """(B, C) logits of (B, n, 3) normalised clouds."""
        return self.session.run([OUTPUT_NAME], {INPUT_NAME: np.asarray(clouds, np.float32)})[0]

    @staticmethod
    def metadata(params: CloudParams, classes, temperature: float, training: dict) -> str:
        """The JSON the model file's metadata holds under :data:`METADATA_KEY`."""
        return json.dumps({"format": MODEL_FORMAT, "params": asdict(params),
                           "classes": list(classes), "temperature": float(temperature),
                           "training": training})

    @classmethod
    def load(cls, path, threads: int = 1) -> PointNetModel:
        """The model in ``path``, run on ``threads`` CPU threads; InputError when the file
        is missing, is no ONNX model or is no stairsense PointNet model."""
        ort = require("onnxruntime", "the pointnet method", "onnx")
        path = Path(path)
        if not path.is_file():
            raise InputError("no such model file", path)
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        options.log_severity_level = 3
        errors = ort.capi.onnxruntime_pybind11_state
        broken = (errors.InvalidProtobuf, errors.InvalidGraph, errors.InvalidArgument,
                  errors.Fail, errors.NotImplemented, errors.RuntimeException)
        try:
            session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        except broken as err:
            message = str(err).splitlines()[0] if str(err) else type(err).__name__
            raise InputError(f"not a usable ONNX model ({message})", path) from None
        raw = session.get_modelmeta().custom_metadata_map.get(METADATA_KEY)
        try:
            state = json.loads(raw) if raw is not None else None
        except json.JSONDecodeError:
            state = None
        if not isinstance(state, dict) or state.get("format") != MODEL_FORMAT:
            raise InputError(f"not a {MODEL_FORMAT} model (its metadata lacks "
                             f"'{METADATA_KEY}')", path)
        try:
            params = CloudParams(**state["params"])
            model = cls(session, params, tuple(state["classes"]), float(state["temperature"]),
                        dict(state.get("training", {})))
        except (KeyError, TypeError, ValueError) as err:
            raise InputError(f"broken {MODEL_FORMAT} model ({type(err).__name__}: {err})",
                             path) from None
        inputs = session.get_inputs()
        if [i.name for i in inputs] != [INPUT_NAME] or inputs[0].shape[1:] != [params.points, 3]:
            raise InputError(f"the ONNX graph does not take '{INPUT_NAME}' of "
                             f"(batch, {params.points}, 3)", path)
        return model


# ---------------------------------------------------------------------------- detector
class PointNetDetector:
    """The pointnet method as a :class:`~stairsense.methods.base.Detector`.

    ``model_path``: a model from ``stairsense train pointnet`` (default the shipped
    :data:`SHIPPED_MODEL`, the paper's camera-frame variant); ``threads``: onnxruntime's
    CPU threads; ``seed``: of the point sampling, drawn afresh for every frame so that a
    frame always gives the same report. Reports carry the label, its probability as
    confidence, ``stairs.direction`` alone, and in ``extra`` the class probabilities and
    the number of occupied voxels.
    """

    name = "pointnet"
    default_model = SHIPPED_MODEL

    def __init__(self, model_path=None, threads: int = 1, seed: int = 0):
        self.model_path = model_path
        self.threads = threads
        self.seed = seed
        path = model_path or shipped_model_path(self.default_model)
        self.model_ = PointNetModel.load(path, threads)
        self.model_name_ = Path(path).name

    def detect(self, frame: Frame) -> StairReport:
        clock = StageClock()
        params = self.model_.params
        prepared = prepare_cloud(frame, params, np.random.default_rng(self.seed))
        clock.lap("preprocess")
        extra = {"model": self.model_name_, "levelled": params.level, "voxels": prepared.voxels}
        if prepared.gravity is not None:
            extra["gravity"] = prepared.gravity
        if prepared.points is None:
            return none_report(self.name, frame, prepared.reason, clock.finish(), **extra)
        probabilities = softmax(self.model_.logits(prepared.points[None]),
                                self.model_.temperature)[0]
        clock.lap("inference")
        best = int(np.argmax(probabilities))
        label = self.model_.classes[best]
        extra["probabilities"] = {c: round(float(p), 4)
                                  for c, p in zip(self.model_.classes, probabilities)}
        return label_report(self.name, frame, label, probabilities[best], clock.finish(),
                            **extra)


class PointNetLevelledDetector(PointNetDetector):
    """The pointnet method on clouds levelled by gravity first: the shipped
    :data:`SHIPPED_LEVELLED_MODEL`."""

    name = "pointnet-levelled"
    default_model = SHIPPED_LEVELLED_MODEL
