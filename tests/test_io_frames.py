"""load_frame: which files make up a frame, and what kind of Frame each input gives."""

import numpy as np
import pytest

from stairsense.geometry import depth_to_points
from stairsense.io import (
    PointCloud,
    frame_stem,
    load_frame,
    write_camera,
    write_color,
    write_depth_npy,
    write_depth_png,
    write_point_cloud,
)
from stairsense.types import CameraIntrinsics, Frame

GRAVITY = (0.0, 0.8, 0.6)
CAMERA = CameraIntrinsics(16, 12, 14.0, 14.0, 7.5, 5.5, 0.001, GRAVITY)


def scene_depth() -> np.ndarray:
    rng = np.random.default_rng(7)
    depth = rng.uniform(0.5, 3.0, CAMERA.shape).astype(np.float32)
    depth[2, 3] = np.nan
    return depth


def scene_color() -> np.ndarray:
    return np.random.default_rng(8).integers(0, 256, (*CAMERA.shape, 3), dtype=np.uint8)


@pytest.mark.parametrize("name, stem", [("d/scene_0007.depth.png", "d/scene_0007"),
                                        ("d/scene.png", "d/scene"),
                                        ("d/scene.depth.npy", "d/scene"),
                                        ("d/cloud.pcd", "d/cloud")])
def test_frame_stem(name, stem):
    assert frame_stem(name).as_posix() == stem


@pytest.mark.parametrize("depth_name, color_name", [("scene_0007.depth.png", "scene_0007.color.png"),
                                                    ("scene.png", "scene.color.jpg"),
                                                    ("scene.depth.npy", None)])
def test_depth_image_frame_picks_up_its_companions(tmp_path, depth_name, color_name):
    stem = frame_stem(tmp_path / depth_name)
    depth = scene_depth()
    if depth_name.endswith(".png"):
        write_depth_png(tmp_path / depth_name, depth, CAMERA.depth_scale)
    else:
        write_depth_npy(tmp_path / depth_name, depth)
    write_camera(stem.with_name(stem.name + ".camera.json"), CAMERA)
    if color_name:
        write_color(tmp_path / color_name, scene_color())
    frame = load_frame(tmp_path / depth_name, index=3)
    assert frame.index == 3 and frame.source == str(tmp_path / depth_name)
    assert frame.intrinsics == CAMERA
    np.testing.assert_allclose(frame.depth_m, depth, atol=CAMERA.depth_scale / 2 + 1e-6)
    np.testing.assert_allclose(frame.gravity, GRAVITY)
    assert (frame.color is not None) == bool(color_name)
    if color_name and color_name.endswith(".png"):
        np.testing.assert_array_equal(frame.color, scene_color())


def test_explicit_camera_and_colour_paths(tmp_path):
    write_depth_png(tmp_path / "a.png", scene_depth())
    write_camera(tmp_path / "rig.json", CAMERA)
    write_color(tmp_path / "rgb.png", scene_color())
    frame = load_frame(tmp_path / "a.png", tmp_path / "rig.json", tmp_path / "rgb.png")
    np.testing.assert_array_equal(frame.color, scene_color())


@pytest.mark.parametrize("suffix", [".pcd", ".ply"])
def test_organized_camera_frame_cloud_becomes_a_depth_frame(tmp_path, suffix):
    depth = scene_depth()
    points = depth_to_points(depth, CAMERA).reshape(-1, 3)
    colors = scene_color().reshape(-1, 3)
    path = tmp_path / f"cloud{suffix}"
    write_point_cloud(path, PointCloud(points, colors, CAMERA.shape))
    write_camera(tmp_path / "cloud.camera.json", CAMERA)
    frame = load_frame(path)
    assert frame.is_organized
    for key in ("fx", "fy", "cx", "cy"):
        assert getattr(frame.intrinsics, key) == pytest.approx(getattr(CAMERA, key), abs=1e-3)
    np.testing.assert_allclose(frame.depth_m, depth, rtol=1e-6)
    np.testing.assert_allclose(frame.gravity, GRAVITY)
    expected_color = scene_color()
    if suffix == ".ply":  # the range grid stores no colour for a pixel without a point
        expected_color[2, 3] = 0
    np.testing.assert_array_equal(frame.color, expected_color)


def test_unorganized_cloud_frame_keeps_only_valid_points(tmp_path):
    points = np.array([[0, 0, 1], [np.nan, 0, 1], [0, 0, 0], [1, 2, 3]], dtype=np.float32)
    write_point_cloud(tmp_path / "c.ply", PointCloud(points), "ascii")
    frame = load_frame(tmp_path / "c.ply")
    assert not frame.is_organized and frame.gravity is None
    np.testing.assert_array_equal(frame.points_m, points[[0, 3]])


def test_cloud_frames_take_no_colour_file(tmp_path):
    write_point_cloud(tmp_path / "c.pcd", PointCloud(np.ones((2, 3))))
    with pytest.raises(ValueError, match=r"x\.png.*carries its own colours"):
        load_frame(tmp_path / "c.pcd", color_path=tmp_path / "x.png")


def test_an_imu_that_reads_nothing_gives_no_gravity():
    camera = CameraIntrinsics(4, 3, 2.0, 2.0, 1.5, 1.0)
    depth = np.ones((3, 4), np.float32)
    for reading in ([0.0, 0.0, 0.0], [np.nan, 0.0, 9.8]):
        assert Frame(depth_m=depth, intrinsics=camera, gravity=reading).gravity is None
    g = Frame(depth_m=depth, intrinsics=camera, gravity=[0.0, 9.8, 0.0]).gravity
    np.testing.assert_allclose(g, [0.0, 1.0, 0.0])
