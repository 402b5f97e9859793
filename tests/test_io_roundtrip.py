"""Write-then-read round trips of every file format in stairsense.io."""

import cv2
import numpy as np
import pytest

from stairsense.geometry import depth_to_points
from stairsense.io import (
    PointCloud,
    intrinsics_from_organized,
    read_camera,
    read_color,
    read_depth,
    read_point_cloud,
    write_camera,
    write_color,
    write_depth_npy,
    write_depth_png,
    write_point_cloud,
)
from stairsense.types import CameraIntrinsics

CAMERA = CameraIntrinsics(48, 32, 40.0, 41.0, 23.5, 15.5, 0.001)


def random_depth(rng, shape=(32, 48), low=0.3, high=6.0) -> np.ndarray:
    """(H, W) float32 metres with about a tenth of the pixels NaN."""
    depth = rng.uniform(low, high, shape).astype(np.float32)
    depth[rng.random(shape) < 0.1] = np.nan
    return depth


def random_cloud(rng, organized: bool, colored: bool) -> PointCloud:
    shape = (6, 8) if organized else None
    n = 48 if organized else 50
    points = rng.integers(-40, 40, (n, 3)) * np.float32(0.05)  # LZF can compress the grid
    if organized:
        points[rng.random(n) < 0.2] = np.nan
    colors = rng.integers(0, 256, (n, 3), dtype=np.uint8) if colored else None
    return PointCloud(points, colors, shape)


@pytest.mark.parametrize("depth_scale", [0.001, 0.0001])
def test_depth_png_round_trip_within_half_a_raw_unit(tmp_path, depth_scale):
    rng = np.random.default_rng(0)
    high = 6.0 if depth_scale == 0.001 else 6.5
    depth = random_depth(rng, high=high)
    camera = CameraIntrinsics(48, 32, 40.0, 40.0, 24.0, 16.0, depth_scale)
    path = tmp_path / "d.depth.png"
    write_depth_png(path, depth, depth_scale)
    back = read_depth(path, camera)
    assert back.dtype == np.float32 and back.shape == depth.shape
    np.testing.assert_array_equal(np.isnan(back), np.isnan(depth))
    assert np.nanmax(np.abs(back - depth)) <= depth_scale / 2 + 1e-6
    assert cv2.imread(str(path), cv2.IMREAD_UNCHANGED).dtype == np.uint16


def test_depth_png_writes_invalid_as_zero_and_clips(tmp_path):
    depth = np.array([[np.nan, -1.0, 0.0, 70.0, 1.2344]], dtype=np.float32)
    path = tmp_path / "d.png"
    write_depth_png(path, depth)
    raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(raw, [[0, 0, 0, 65535, 1234]])
    back = read_depth(path)
    assert np.isnan(back[0, :3]).all() and back[0, 3] == pytest.approx(65.535)


def test_depth_npy_round_trip_is_exact(tmp_path):
    depth = random_depth(np.random.default_rng(1))
    depth[0, :3] = [0.0, -2.0, np.inf]
    path = tmp_path / "d.depth.npy"
    write_depth_npy(path, depth)
    back = read_depth(path, CAMERA)
    expected = np.where(np.isfinite(depth) & (depth > 0), depth, np.nan)
    np.testing.assert_array_equal(back, expected)
    assert np.load(path, allow_pickle=False).dtype == np.float32


@pytest.mark.parametrize("gravity", [None, (0.0, 0.94, 0.3411744)])
def test_camera_json_round_trip(tmp_path, gravity):
    camera = CameraIntrinsics(848, 480, 421.5, 420.25, 424.1, 239.7, 0.00025).with_gravity(
        None if gravity is None else np.array(gravity) / np.linalg.norm(gravity))
    path = tmp_path / "c.camera.json"
    write_camera(path, camera)
    back = read_camera(path)
    assert back.to_dict().keys() == camera.to_dict().keys()
    for key, value in camera.to_dict().items():
        assert back.to_dict()[key] == pytest.approx(value, abs=1e-12)


def test_camera_json_depth_scale_defaults_to_a_millimetre(tmp_path):
    path = tmp_path / "c.json"
    path.write_text('{"width": 4, "height": 3, "fx": 2, "fy": 2, "cx": 2, "cy": 1.5}')
    assert read_camera(path).depth_scale == 0.001


def gradient_image(shape=(32, 48)) -> np.ndarray:
    """(H, W, 3) uint8 RGB with smooth, distinct channels."""
    v, u = np.mgrid[0:shape[0], 0:shape[1]]
    return np.stack([u * 5, v * 7, 255 - u * 3], axis=-1).astype(np.uint8)


def test_color_png_round_trip_is_exact_and_rgb(tmp_path):
    rgb = gradient_image()
    path = tmp_path / "c.color.png"
    write_color(path, rgb)
    np.testing.assert_array_equal(read_color(path, (32, 48)), rgb)
    bgr_on_disk = cv2.imread(str(path))
    np.testing.assert_array_equal(bgr_on_disk[..., ::-1], rgb)


@pytest.mark.parametrize("suffix", [".jpg", ".jpeg"])
def test_color_jpeg_round_trip_is_close(tmp_path, suffix):
    rgb = gradient_image()
    path = tmp_path / f"c.color{suffix}"
    write_color(path, rgb)
    back = read_color(path)
    assert back.shape == rgb.shape and back.dtype == np.uint8
    assert np.abs(back.astype(int) - rgb).mean() < 3


def test_color_reads_grey_and_rgba_as_rgb(tmp_path):
    grey = np.arange(12, dtype=np.uint8).reshape(3, 4) * 20
    cv2.imwrite(str(tmp_path / "g.png"), grey)
    np.testing.assert_array_equal(read_color(tmp_path / "g.png"), np.repeat(grey[..., None], 3, 2))
    rgba = np.zeros((3, 4, 4), dtype=np.uint8)
    rgba[..., 0], rgba[..., 3] = 200, 10  # red, nearly transparent
    cv2.imwrite(str(tmp_path / "a.png"), cv2.cvtColor(rgba, cv2.COLOR_RGBA2BGRA))
    np.testing.assert_array_equal(read_color(tmp_path / "a.png")[0, 0], [200, 0, 0])


def assert_clouds_equal(back: PointCloud, cloud: PointCloud, atol: float = 0.0):
    assert back.organized_shape == cloud.organized_shape
    assert back.points_m.dtype == np.float32
    np.testing.assert_allclose(back.points_m, cloud.points_m, rtol=0, atol=atol)
    if cloud.colors is None:
        assert back.colors is None
    else:
        np.testing.assert_array_equal(back.colors, cloud.colors)


@pytest.mark.parametrize("colored", [False, True])
@pytest.mark.parametrize("organized", [False, True])
@pytest.mark.parametrize("encoding", ["ascii", "binary", "binary_compressed"])
def test_pcd_round_trip(tmp_path, encoding, organized, colored):
    cloud = random_cloud(np.random.default_rng(2), organized, colored)
    path = tmp_path / "c.pcd"
    write_point_cloud(path, cloud, encoding)
    assert f"DATA {encoding}".encode() in path.read_bytes()[:400]
    assert_clouds_equal(read_point_cloud(path), cloud, atol=1e-7 if encoding == "ascii" else 0)


@pytest.mark.parametrize("colored", [False, True])
@pytest.mark.parametrize("organized", [False, True])
@pytest.mark.parametrize("encoding", ["ascii", "binary"])
def test_ply_round_trip(tmp_path, encoding, organized, colored):
    cloud = random_cloud(np.random.default_rng(3), organized, colored)
    if organized and colored:  # pixels without a point come back black
        cloud.colors[np.isnan(cloud.points_m).any(axis=1)] = 0
    path = tmp_path / "c.ply"
    write_point_cloud(path, cloud, encoding)
    assert_clouds_equal(read_point_cloud(path), cloud)


PACKED = np.array([0xFF102030, 0xFFFFFFFF, 0x00000000, 0x0000FF01], dtype=np.uint32)
PACKED_RGB = [[0x10, 0x20, 0x30], [255, 255, 255], [0, 0, 0], [0, 255, 1]]


@pytest.mark.parametrize("style", ["integer", "float"])
def test_ascii_pcd_float_rgb_in_either_pcl_style(tmp_path, style):
    """Newer PCL prints an F-typed rgb as its uint32 bits; old PCL prints the float."""
    if style == "integer":
        values = [str(int(p)) for p in PACKED]
    else:
        values = [f"{f:.8e}" for f in PACKED[2:].view(np.float32)]  # finite floats only
    header = ("VERSION .7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
              f"WIDTH {len(values)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(values)}\n"
              "DATA ascii\n")
    path = tmp_path / "old.pcd"
    path.write_text(header + "".join(f"1 2 3 {v}\n" for v in values))
    expected = PACKED_RGB if style == "integer" else PACKED_RGB[2:]
    np.testing.assert_array_equal(read_point_cloud(path).colors, expected)


def test_pinhole_fit_recovers_intrinsics_of_a_camera_frame_cloud():
    depth = random_depth(np.random.default_rng(4))
    grid = depth_to_points(depth, CAMERA)
    fitted, rms_px = intrinsics_from_organized(grid)
    assert rms_px < 1e-3
    for key in ("fx", "fy", "cx", "cy"):
        assert getattr(fitted, key) == pytest.approx(getattr(CAMERA, key), abs=1e-3)
    assert fitted.shape == CAMERA.shape


def test_pinhole_fit_of_a_rotated_cloud_has_a_large_rms():
    grid = depth_to_points(random_depth(np.random.default_rng(5)), CAMERA)
    angle = np.radians(60.0)
    rotation = np.array([[1, 0, 0], [0, np.cos(angle), -np.sin(angle)],
                         [0, np.sin(angle), np.cos(angle)]], dtype=np.float32)
    _, rms_px = intrinsics_from_organized(grid @ rotation.T + np.float32([0, 0, 3]))
    assert rms_px > 1.0


def test_pinhole_fit_needs_points():
    assert intrinsics_from_organized(np.full((4, 5, 3), np.nan)) == (None, float("inf"))
