"""Every data file of shared/realdata loads, with the properties its SOURCE.md states."""

from pathlib import Path

import numpy as np
import pytest

from stairsense.geometry import depth_to_points
from stairsense.io import (
    intrinsics_from_organized,
    load_frame,
    read_color,
    read_depth,
    read_pclzf_color,
    read_pclzf_depth,
    read_point_cloud,
    write_camera,
)
from stairsense.types import CameraIntrinsics

PCL = "realdata/PointCloudLibrary__pcl/test"
SHIAOMING = "realdata/Shiaoming__stair-perception/samples"
MOATAZ = "realdata/moatazelmasry2__stair_perception/pcds"
GRABBER_FRAMES = ["frame_20121214T142255.814212", "frame_20121214T142256.068683",
                  "frame_20121214T142256.332395"]

# (file, organized (H, W), z range in metres from INDEX.md / SOURCE.md) of camera-frame clouds.
CAMERA_FRAME_CLOUDS = [
    (f"{PCL}/five_people.pcd", (480, 640), (1.8, 9.8)),
    (f"{PCL}/office1.pcd", (480, 640), (1.8, 5.4)),
    (f"{PCL}/table_scene_mug_stereo_textured.pcd", (480, 640), (0.7, 2.6)),
    (f"{PCL}/milk_cartoon_all_small_clorox.pcd", (480, 640), (0.5, 2.1)),
    *[(f"{PCL}/grabber_sequences/pcd/{f}.pcd", (480, 640), (0.67, 1.7)) for f in GRABBER_FRAMES],
    (f"{MOATAZ}/1347691665.301914845.pcd", (240, 320), (0.59, 0.80)),
    (f"{MOATAZ}/1347691665.569951841.pcd", (240, 320), (0.59, 0.80)),
]
Z_RANGE_TOLERANCE_M = 0.05
# SOURCE.md: our fit of the Kinect V2 depth camera of Shiaoming's samples.
SHIAOMING_CAMERA = CameraIntrinsics(512, 424, 365.3, 365.3, 254.7, 208.6, 0.001)


def z_values(cloud) -> np.ndarray:
    z = cloud.points_m[:, 2]
    return z[np.isfinite(z)]


@pytest.mark.parametrize("name, shape, z_range", CAMERA_FRAME_CLOUDS,
                         ids=[Path(c[0]).stem for c in CAMERA_FRAME_CLOUDS])
def test_camera_frame_pcd_becomes_a_depth_frame(shared_dir, name, shape, z_range):
    cloud = read_point_cloud(shared_dir / name)
    assert cloud.organized_shape == shape and cloud.colors is not None
    z = z_values(cloud)
    assert abs(z.min() - z_range[0]) <= Z_RANGE_TOLERANCE_M
    assert abs(z.max() - z_range[1]) <= Z_RANGE_TOLERANCE_M
    intrinsics, rms_px = intrinsics_from_organized(cloud.points_m.reshape(*shape, 3))
    assert rms_px < 0.01
    frame = load_frame(shared_dir / name)
    assert frame.is_organized and frame.depth_m.shape == shape
    assert frame.intrinsics.fx == pytest.approx(intrinsics.fx)
    assert np.isfinite(frame.depth_m).sum() == len(z)
    assert frame.color.shape == (*shape, 3)


def test_moatazelmasry_clouds_are_qvga_kinect(shared_dir):
    """SOURCE.md: OpenNI QVGA, 76800 points of which ~67100 finite."""
    for name in ("1347691665.301914845.pcd", "1347691665.569951841.pcd"):
        cloud = read_point_cloud(shared_dir / MOATAZ / name)
        assert len(cloud.points_m) == 76800
        assert abs(np.isfinite(cloud.points_m).all(axis=1).sum() - 67100) < 200
        intrinsics, rms_px = intrinsics_from_organized(cloud.points_m.reshape(240, 320, 3))
        assert rms_px < 1e-3
        assert intrinsics.fx == pytest.approx(262.5, abs=0.01)  # 525 / 2
        assert (intrinsics.cx, intrinsics.cy) == pytest.approx((159.5, 119.5), abs=0.01)
        assert len(np.unique(cloud.colors, axis=0)) > 1000


@pytest.mark.parametrize("sample", ["0000", "0001"])
def test_shiaoming_cloud_is_rotated_so_it_stays_unorganized(shared_dir, sample):
    """SOURCE.md: organized 512x424, ~216979 points measured, gravity-rotated frame."""
    cloud = read_point_cloud(shared_dir / SHIAOMING / f"{sample}_cloud.pcd")
    assert cloud.organized_shape == (424, 512) and cloud.colors is not None
    intrinsics, rms_px = intrinsics_from_organized(cloud.points_m.reshape(424, 512, 3))
    assert intrinsics is None and rms_px > 50
    frame = load_frame(shared_dir / SHIAOMING / f"{sample}_cloud.pcd")
    assert not frame.is_organized
    assert abs(len(frame.points_m) - 216979) < 100


@pytest.mark.parametrize("sample, max_z", [("0000", 1.3), ("0001", 4.6)])
def test_shiaoming_depth_png_matches_its_cloud(shared_dir, sample, max_z):
    """Depth PNG in mm with SOURCE.md's intrinsics: |ray * z| equals the rotated cloud's |p|."""
    depth = read_depth(shared_dir / SHIAOMING / f"{sample}_depth.png", SHIAOMING_CAMERA)
    assert depth.shape == (424, 512)
    valid = np.isfinite(depth)
    assert valid.sum() > 150_000
    assert 0.45 < depth[valid].min() and depth[valid].max() < max_z
    cloud = read_point_cloud(shared_dir / SHIAOMING / f"{sample}_cloud.pcd")
    cloud_range = np.linalg.norm(cloud.points_m, axis=1)
    depth_range = np.linalg.norm(depth_to_points(depth, SHIAOMING_CAMERA), axis=2).ravel()
    both = np.isfinite(depth_range) & (cloud_range > 0)
    assert np.median(np.abs(depth_range[both] - cloud_range[both])) < 0.001


def test_shiaoming_depth_png_loads_as_a_frame(shared_dir, tmp_path):
    camera = tmp_path / "kinect_v2.camera.json"
    write_camera(camera, SHIAOMING_CAMERA)
    frame = load_frame(shared_dir / SHIAOMING / "0001_depth.png", camera_path=camera, index=1)
    assert frame.is_organized and frame.index == 1 and frame.color is None


@pytest.mark.parametrize("sample", ["0000", "0001"])
def test_shiaoming_color_png_is_rgba_full_hd(shared_dir, sample):
    rgb = read_color(shared_dir / SHIAOMING / f"{sample}_color.png")
    assert rgb.shape == (1080, 1920, 3) and rgb.dtype == np.uint8
    assert rgb.std() > 10


@pytest.mark.parametrize("frame", GRABBER_FRAMES)
def test_pclzf_decodes_to_the_pcd_exactly(shared_dir, frame):
    """SOURCE.md: pclzf depth decodes to the PCD z exactly; the rgb24 planes to its colours."""
    pclzf = shared_dir / PCL / "grabber_sequences/pclzf"
    depth, intrinsics = read_pclzf_depth(pclzf / f"{frame}_depth.pclzf", pclzf / f"{frame}.xml")
    assert intrinsics == CameraIntrinsics(640, 480, 525.0, 525.0, 320.0, 240.0, 0.001)
    cloud = read_point_cloud(shared_dir / PCL / f"grabber_sequences/pcd/{frame}.pcd")
    np.testing.assert_array_equal(depth, cloud.points_m[:, 2].reshape(480, 640))
    rgb = read_pclzf_color(pclzf / f"{frame}_rgb.pclzf", depth.shape)
    np.testing.assert_array_equal(rgb, cloud.colors.reshape(480, 640, 3))
    loaded = load_frame(pclzf / f"{frame}_depth.pclzf")
    np.testing.assert_array_equal(loaded.depth_m, depth)
    np.testing.assert_array_equal(loaded.color, rgb)
    assert loaded.intrinsics == intrinsics
