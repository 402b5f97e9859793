"""Method "hough-profile": the Hough-line 1-D depth profile and an SVM / Naive Bayes / MLP
classifier, after "Smart Navigation in Assistive Devices: Depth Camera-Driven Stairs
Recognition" (Intel RealSense D435i).

1. **Step-edge lines** (colour image): grey, Gaussian blur, Canny edges, and the Hough
   transform with the line-normal angle theta (image frame, x right, y down; a horizontal
   line has theta = 90 deg) restricted to ``theta_range_deg``, 85-100 deg as published:
   near-horizontal step edges, not railings or door frames.
2. **Feature line**, across the whole image: ``"longest"``, the paper's, is perpendicular
   to the dominant step-edge line (the most edge pixels on it: the longest), through the
   middle of its edge pixels; ``"centred"`` is perpendicular to it through the image
   centre (vertical where no line is found); ``"center"`` is the image's centre column,
   which needs neither lines nor colour. ``"center"`` is the default: on simulator data it
   beat the paper's line by about 20 points of up/down accuracy on the benchmark set (the
   paper's line misses the stairs in most frames where they fill little of the view, and
   finds no line at all in about a fifth of them; see the README), so steps 1 and the
   colour image serve the ``"longest"`` and ``"centred"`` variants.
3. **Depth profile**: the registered depth sampled along the feature line from the image's
   bottom (near) to its top (far), holes filled by linear interpolation, averaged into
   ``profile_length`` bins and normalised: the feature vector. The paper does not say how
   it normalised; the default ``"disparity"`` (inverse depth scaled to [0, 1]) beat depth
   scaled to [0, 1], z-scores and raw metres in cross validation on simulator data (see
   the README's ablation table).
4. **Classifier** (scikit-learn): SVM (RBF), Gaussian and Multinomial Naive Bayes, and the
   MLP of four hidden ReLU layers of 100, 50, 25 and 10 units. The SVM and the MLP see
   standardised features, Multinomial NB features scaled to [0, 1] (it needs counts-like,
   non-negative inputs); the paper does not say how it scaled them. The detector's
   classifiers have temperature-scaled probabilities (:func:`calibrated_classifier`): the
   confidence of a report is the calibrated probability of its label.

A frame where no step-edge line is found (``"longest"``) or where the depth along the
feature line is mostly missing gives ``none``, with the model's measured share of such
training frames that were truly ``none`` as confidence; a frame the variant cannot use at
all (a point cloud; no colour image for the Hough variants) gives ``none`` without
confidence; the reason is in ``extra["reason"]``. Models are saved with skops and loaded only
when skops trusts every type they hold (its scikit-learn and numpy defaults, plus
:data:`TRUSTED_TYPES`): loading builds no other object and runs no code from the file.
"""

from __future__ import annotations

import zipfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np

from stairsense._extras import require
from stairsense.errors import InputError
from stairsense.methods.base import StageClock, label_report, none_report, shipped_model_path
from stairsense.types import Frame, StairReport

CLASSIFIERS = ("svm", "gaussian-nb", "multinomial-nb", "mlp")
NORMALIZATIONS = ("disparity", "minmax", "zscore", "raw")
FEATURE_LINES = ("longest", "centred", "center")
MODEL_FORMAT = "stairsense.hough-profile/1"
SHIPPED_MODEL = "hough_profile.skops"
SHIPPED_PAPER_MODEL = "hough_profile_paper.skops"

#: The types a hough-profile model file may hold beyond those skops trusts by default
#: (scikit-learn estimators, numpy and builtin containers); skops builds no other.
TRUSTED_TYPES = [
    "sklearn.calibration._CalibratedClassifier",
    "sklearn.calibration._TemperatureScaling",
    "sklearn.neural_network._stochastic_optimizers.AdamOptimizer",
]


@dataclass(frozen=True)
class ProfileParams:
    """How a frame becomes a feature vector (pixels of the colour / depth image)."""

    blur_kernel_px: int = 5
    canny_low: int = 30
    canny_high: int = 90
    min_line_fraction: float = 0.15  # least edge pixels on a line, as a share of the width
    theta_range_deg: tuple[float, float] = (85.0, 100.0)
    feature_line: str = "center"
    profile_length: int = 64
    normalization: str = "disparity"
    band_px: int = 9  # width of the band across the feature line that is averaged
    min_valid_fraction: float = 0.3  # of the depth samples along the feature line

    def __post_init__(self):
        if self.feature_line not in FEATURE_LINES:
            raise ValueError(f"feature_line must be one of {FEATURE_LINES}, "
                             f"got {self.feature_line!r}")
        if self.normalization not in NORMALIZATIONS:
            raise ValueError(f"normalization must be one of {NORMALIZATIONS}, "
                             f"got {self.normalization!r}")
        if self.profile_length < 4:
            raise ValueError(f"profile_length must be at least 4, got {self.profile_length}")
        object.__setattr__(self, "theta_range_deg", tuple(float(t) for t in self.theta_range_deg))


# ---------------------------------------------------------------------------- features
def edge_image(gray: np.ndarray, params: ProfileParams = ProfileParams()) -> np.ndarray:
    """(H, W) uint8 Canny edges (255) of the Gaussian-blurred (H, W) uint8 grey image."""
    k = params.blur_kernel_px | 1
    return cv2.Canny(cv2.GaussianBlur(gray, (k, k), 0), params.canny_low, params.canny_high)


def step_edge_lines(edges: np.ndarray, params: ProfileParams = ProfileParams()) -> np.ndarray:
    """(N, 3) Hough lines ``rho`` (px), ``theta`` (deg), ``votes`` (edge pixels on the line)
    of an (H, W) edge image, ``theta`` (the line normal's angle from the image x axis, y
    down) within ``params.theta_range_deg``, at least ``params.min_line_fraction`` of the
    image width in votes; most votes first. A point (x, y) is on a line where
    ``x cos(theta) + y sin(theta) = rho``."""
    lo, hi = np.radians(params.theta_range_deg)
    votes = max(1, round(params.min_line_fraction * edges.shape[1]))
    found = cv2.HoughLinesWithAccumulator(edges, 1.0, np.pi / 180.0, votes,
                                          min_theta=float(lo), max_theta=float(hi))
    if found is None:
        return np.empty((0, 3))
    lines = found.reshape(-1, 3).astype(np.float64)
    lines[:, 1] = np.degrees(lines[:, 1])
    return lines[np.argsort(-lines[:, 2], kind="stable")]


def line_support_centre(edges: np.ndarray, line: np.ndarray,
                        tolerance_px: float = 1.0) -> np.ndarray | None:
    """(2,) ``x, y`` (px): the middle of the edge pixels within ``tolerance_px`` of the
    Hough ``line`` (rho px, theta deg, ...), the median of their positions along it; None
    when no edge pixel supports it."""
    ys, xs = np.nonzero(edges)
    rho, theta = line[0], np.radians(line[1])
    normal = np.array([np.cos(theta), np.sin(theta)])
    on_line = np.abs(xs * normal[0] + ys * normal[1] - rho) <= tolerance_px
    if not on_line.any():
        return None
    along = np.array([-normal[1], normal[0]])
    t = np.median(xs[on_line] * along[0] + ys[on_line] * along[1])
    return rho * normal + t * along


def perpendicular_line(centre: np.ndarray, theta_deg: float,
                       shape: tuple[int, int]) -> np.ndarray | None:
    """(2, 2) end points ``[[x, y] bottom, [x, y] top]`` (pixels) of the line through
    ``centre`` (x, y) along the normal of a Hough line of angle ``theta_deg`` (so
    perpendicular to that line), clipped to an image of ``shape`` (H, W); None when it
    misses the image."""
    normal = np.array([np.cos(np.radians(theta_deg)), np.sin(np.radians(theta_deg))])
    if normal[1] < 0:
        normal = -normal  # points down the image: t > 0 is the bottom end
    h, w = shape
    t_lo, t_hi = -np.inf, np.inf
    for c, n, size in ((centre[0], normal[0], w), (centre[1], normal[1], h)):
        if abs(n) < 1e-12:
            if not 0 <= c <= size - 1:
                return None
            continue
        a, b = (0 - c) / n, (size - 1 - c) / n
        t_lo, t_hi = max(t_lo, min(a, b)), min(t_hi, max(a, b))
    if t_hi <= t_lo:
        return None
    return np.array([centre + t_hi * normal, centre + t_lo * normal])


def sample_depth_profile(depth_m: np.ndarray, line: np.ndarray, length: int,
                         min_valid_fraction: float = 0.3, band_px: int = 1) -> np.ndarray | None:
    """(length,) mean depth (m) in equal bins along ``line`` (2, 2) from its first end point
    to its second, sampled at about one point per pixel (nearest pixel) of the (H, W)
    ``depth_m`` (NaN = no measurement), averaged over a band ``band_px`` pixels wide
    across the line, holes filled by linear interpolation along it; None when fewer than
    ``min_valid_fraction`` of the samples hold a depth."""
    direction = line[1] - line[0]
    span = float(np.hypot(*direction))
    per_bin = max(1, int(np.ceil((span + 1) / length)))
    t = np.linspace(0.0, 1.0, per_bin * length)
    across = np.array([-direction[1], direction[0]]) / max(span, 1e-9)
    offsets = np.arange(band_px) - (band_px - 1) / 2
    xy = (line[0] + t[:, None] * direction)[None] + offsets[:, None, None] * across
    h, w = depth_m.shape
    cols = np.clip(np.rint(xy[..., 0]).astype(int), 0, w - 1)
    rows = np.clip(np.rint(xy[..., 1]).astype(int), 0, h - 1)
    band = depth_m[rows, cols].astype(np.float64)
    counts = np.isfinite(band).sum(axis=0)
    valid = counts > 0
    if valid.mean() < min_valid_fraction or valid.sum() < 2:
        return None
    samples = np.where(valid, np.nansum(band, axis=0) / np.maximum(counts, 1), np.nan)
    samples = np.interp(t, t[valid], samples[valid])
    return samples.reshape(length, per_bin).mean(axis=1)


def normalize_profile(profile_m: np.ndarray, mode: str) -> np.ndarray:
    """The feature vector of a (L,) depth profile (m, all > 0): ``"disparity"`` (inverse
    depth scaled to [0, 1]: a plane's inverse depth is linear along any image line, so
    floors, treads and risers become straight pieces), ``"minmax"`` (depth scaled to
    [0, 1]), ``"zscore"`` (zero mean, unit deviation) or ``"raw"`` (metres). A constant
    profile gives zeros."""
    p = np.asarray(profile_m, dtype=np.float64)
    if mode == "raw":
        return p.copy()
    if mode == "zscore":
        sd = p.std()
        return (p - p.mean()) / sd if sd > 0 else np.zeros_like(p)
    if mode in ("minmax", "disparity"):
        if mode == "disparity":
            p = 1.0 / p
        span = p.max() - p.min()
        return (p - p.min()) / span if span > 0 else np.zeros_like(p)
    raise ValueError(f"normalization must be one of {NORMALIZATIONS}, got {mode!r}")


@dataclass
class ProfileFeature:
    """A frame's feature: ``vector`` (L,), or None with ``reason``; ``line`` (2, 2) the
    feature line's end points (pixels) where one was found; ``unusable_input``: the frame
    cannot give a feature at all (no colour, no depth image), as opposed to showing none."""

    vector: np.ndarray | None
    line: np.ndarray | None = None
    reason: str | None = None
    unusable_input: bool = False


def frame_feature(frame: Frame, params: ProfileParams = ProfileParams(),
                  clock: StageClock | None = None) -> ProfileFeature:
    """The feature vector of an organized frame with colour (see the module docstring);
    stages ``lines`` and ``profile`` are timed on ``clock`` when given."""
    lap = clock.lap if clock is not None else (lambda stage: None)
    if not frame.is_organized:
        return ProfileFeature(None, reason="the Hough profile needs a depth image, not a "
                                           "point cloud", unusable_input=True)
    if frame.color is None and params.feature_line != "center":
        return ProfileFeature(None, reason="no colour image: the Hough feature lines need "
                                           "step edges from the colour stream",
                              unusable_input=True)
    shape = frame.depth_m.shape
    image_centre = np.array([(shape[1] - 1) / 2, (shape[0] - 1) / 2])
    if params.feature_line == "center":
        line = perpendicular_line(image_centre, 90.0, shape)
    else:
        edges = edge_image(cv2.cvtColor(frame.color, cv2.COLOR_RGB2GRAY), params)
        lines = step_edge_lines(edges, params)
        lap("lines")
        line = None
        if params.feature_line == "centred":  # the dominant direction, or vertical
            theta_deg = lines[0][1] if len(lines) else 90.0
            line = perpendicular_line(image_centre, theta_deg, shape)
        elif len(lines):  # through the middle of the dominant line's edge pixels
            centre = line_support_centre(edges, lines[0])
            if centre is not None:
                line = perpendicular_line(centre, lines[0][1], shape)
        if line is None:
            return ProfileFeature(None, reason="no step-edge line found in the colour image")
    profile = sample_depth_profile(frame.depth_m, line, params.profile_length,
                                   params.min_valid_fraction, params.band_px)
    lap("profile")
    if profile is None:
        return ProfileFeature(None, line, reason="too little valid depth along the feature line")
    return ProfileFeature(normalize_profile(profile, params.normalization), line)


# ---------------------------------------------------------------------------- classifiers
def make_classifier(name: str, seed: int = 0):
    """An unfitted scikit-learn classifier ``name`` (one of :data:`CLASSIFIERS`), as the
    paper's protocol scores it (see :func:`calibrated_classifier` for the detector's)."""
    from sklearn.naive_bayes import GaussianNB, MultinomialNB
    from sklearn.neural_network import MLPClassifier
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import MinMaxScaler, StandardScaler
    from sklearn.svm import SVC

    if name == "svm":
        return make_pipeline(StandardScaler(), SVC(kernel="rbf", random_state=seed))
    if name == "gaussian-nb":
        return GaussianNB()
    if name == "multinomial-nb":
        return make_pipeline(MinMaxScaler(clip=True), MultinomialNB())
    if name == "mlp":
        # No early stopping: with the paper's 170 frames its 10 % validation split is a
        # dozen frames, and stopping on them halves the accuracy.
        return make_pipeline(StandardScaler(), MLPClassifier(
            hidden_layer_sizes=(100, 50, 25, 10), activation="relu", max_iter=500,
            random_state=seed))
    raise ValueError(f"unknown classifier {name!r}; choose from {', '.join(CLASSIFIERS)}")


def calibrated_classifier(name: str, seed: int = 0):
    """:func:`make_classifier` with temperature-scaled probabilities, the temperature fitted
    on 5-fold out-of-fold predictions, then the classifier refitted on all the data: the
    label is the classifier's, the confidence an honest probability (uncalibrated, the
    MLP is overconfident and Gaussian NB's probabilities are nearly always 0 or 1)."""
    from sklearn.calibration import CalibratedClassifierCV

    return CalibratedClassifierCV(make_classifier(name, seed), method="temperature", cv=5,
                                  ensemble=False)


@dataclass
class HoughProfileModel:
    """Fitted classifiers with the feature parameters they were trained on.

    ``classes``: the labels the classifiers predict (``up``, ``down`` and maybe ``none``);
    ``none_share_without_line``: of the training frames that gave no feature, the share
    that were truly ``none`` (the confidence of ``none`` for such frames); ``training``:
    where the model came from (data folder, seed, frame counts).
    """

    params: ProfileParams
    classes: tuple[str, ...]
    classifiers: dict
    none_share_without_line: float
    training: dict = field(default_factory=dict)

    def save(self, path) -> None:
        sio = require("skops.io", "the hough-profile method", "classic")
        state = {"format": MODEL_FORMAT, "params": asdict(self.params),
                 "classes": list(self.classes), "classifiers": self.classifiers,
                 "none_share_without_line": float(self.none_share_without_line),
                 "training": self.training}
        sio.dump(state, Path(path), compression=zipfile.ZIP_DEFLATED, compresslevel=9)

    @classmethod
    def load(cls, path) -> HoughProfileModel:
        """The model in ``path``; InputError when the file is missing, is no skops file,
        holds a type that neither skops nor :data:`TRUSTED_TYPES` trusts (nothing of it is
        built then) or is no hough-profile model."""
        sio = require("skops.io", "the hough-profile method", "classic")
        path = Path(path)
        if not path.is_file():
            raise InputError("no such model file", path)
        try:
            untrusted = sio.get_untrusted_types(file=path)
            refused = sorted(set(untrusted) - set(TRUSTED_TYPES))
            if refused:
                raise InputError(f"model holds types that are not trusted: {', '.join(refused)}",
                                 path)
            state = sio.load(path, trusted=untrusted)
        except InputError:
            raise
        except (zipfile.BadZipFile, ValueError, KeyError, TypeError, AttributeError) as err:
            # a file that is no skops model: no zip, no schema, a broken schema
            raise InputError(f"not a skops model file ({type(err).__name__}: {err})",
                             path) from None
        if not isinstance(state, dict) or state.get("format") != MODEL_FORMAT:
            raise InputError(f"not a {MODEL_FORMAT} model", path)
        try:
            return cls(ProfileParams(**state["params"]), tuple(state["classes"]),
                       dict(state["classifiers"]), float(state["none_share_without_line"]),
                       dict(state["training"]))
        except (KeyError, TypeError, ValueError) as err:
            raise InputError(f"broken {MODEL_FORMAT} model ({type(err).__name__}: {err})",
                             path) from None


# ---------------------------------------------------------------------------- detector
class HoughProfileDetector:
    """The hough-profile method as a :class:`~stairsense.methods.base.Detector`.

    ``model_path``: a model from ``stairsense train hough-profile`` (default: the shipped
    one, :data:`SHIPPED_MODEL`, centre-column profile); ``classifier``: which of its classifiers decides (default the MLP, the paper's
    best). Reports carry the label, the classifier's probability of it as confidence,
    ``stairs.direction`` alone, and in ``extra`` the feature line's end points (pixels).
    """

    name = "hough-profile"
    default_model = SHIPPED_MODEL

    def __init__(self, model_path=None, classifier: str = "mlp"):
        self.model_path = model_path
        self.classifier = classifier
        path = model_path or shipped_model_path(self.default_model)
        self.model_ = HoughProfileModel.load(path)
        self.model_name_ = Path(path).name
        if classifier not in self.model_.classifiers:
            raise ValueError(f"model {path} has no classifier {classifier!r}; it has "
                             f"{', '.join(self.model_.classifiers)}")

    def detect(self, frame: Frame) -> StairReport:
        clock = StageClock()
        feature = frame_feature(frame, self.model_.params, clock)
        if feature.vector is None:
            confidence = None if feature.unusable_input else self.model_.none_share_without_line
            return none_report(self.name, frame, feature.reason, clock.finish(),
                               confidence=confidence, classifier=self.classifier,
                               model=self.model_name_)
        estimator = self.model_.classifiers[self.classifier]
        probabilities = estimator.predict_proba(feature.vector[None, :])[0]
        best = int(np.argmax(probabilities))
        label = str(estimator.classes_[best])
        clock.lap("classify")
        line = [[round(float(v), 1) for v in p] for p in feature.line]
        return label_report(self.name, frame, label, probabilities[best], clock.finish(),
                            classifier=self.classifier, model=self.model_name_,
                            feature_line_px=line)


class HoughProfilePaperDetector(HoughProfileDetector):
    """The hough-profile method with the paper's feature line (perpendicular to the longest
    step-edge line, through its centre): the shipped :data:`SHIPPED_PAPER_MODEL`."""

    name = "hough-profile-paper"
    default_model = SHIPPED_PAPER_MODEL
