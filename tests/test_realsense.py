"""RealSense input through the real pyrealsense2: no camera here, and recordings that
librealsense itself wrote from a software device, played back: a .db3 (librealsense 2.59,
written by the test) and a RealSense Viewer-style .bag (librealsense 2.55, tests/data)."""

import json
import time
from pathlib import Path

import numpy as np
import pytest

rs = pytest.importorskip("pyrealsense2")

from stairsense.cli import main
from stairsense.io import load_frame
from stairsense.io.realsense import RealSenseSource, is_librealsense_recording


def record_db3(path, frames):
    """``frames`` (depth, 1 mm units) recorded by librealsense from a software device."""
    first = frames[0].intrinsics
    device = rs.software_device()
    sensor = device.add_sensor("Stereo Module")
    intrinsics = rs.intrinsics()
    intrinsics.width, intrinsics.height = first.width, first.height
    intrinsics.fx, intrinsics.fy, intrinsics.ppx, intrinsics.ppy = (first.fx, first.fy,
                                                                    first.cx, first.cy)
    intrinsics.model, intrinsics.coeffs = rs.distortion.none, [0.0] * 5
    stream = rs.video_stream()
    stream.type, stream.index, stream.uid, stream.fps = rs.stream.depth, 0, 0, 30
    stream.width, stream.height, stream.bpp, stream.fmt = first.width, first.height, 2, rs.format.z16
    stream.intrinsics = intrinsics
    profile = sensor.add_video_stream(stream)
    sensor.add_read_only_option(rs.option.depth_units, 0.001)
    recorder = rs.recorder(str(path), device)
    sensor.open(profile)
    sensor.start(rs.frame_queue())
    for k, frame in enumerate(frames):
        pixels = np.nan_to_num(np.round(frame.depth_m * 1000), nan=0).astype(np.uint16)
        video = rs.software_video_frame()
        video.pixels, video.bpp, video.stride = pixels, 2, 2 * first.width
        video.timestamp, video.frame_number = k * 1000 / 30, k
        video.domain, video.profile = rs.timestamp_domain.hardware_clock, \
            profile.as_video_stream_profile()
        sensor.on_video_frame(video)
        time.sleep(0.02)
    sensor.stop()
    sensor.close()
    del recorder  # closes the file
    return path


@pytest.fixture(scope="module")
def frames(sim_dataset):
    return [load_frame(p) for p in sorted(sim_dataset.glob("*.depth.png"))]


def test_no_camera_is_a_clear_error(capsys):
    if len(rs.context().query_devices()):
        pytest.skip("a RealSense camera is plugged in")
    assert main(["run", "realsense", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "no RealSense device found" in err and len(err.strip().splitlines()) == 1


def test_recording_plays_back_with_its_depth_and_intrinsics(tmp_path, frames):
    same_size = [f for f in frames if f.intrinsics.shape == frames[0].intrinsics.shape]
    db3 = record_db3(tmp_path / "walk.db3", same_size)
    assert is_librealsense_recording(db3)
    read = list(RealSenseSource(recording=db3))
    assert len(read) == len(same_size)
    recorded = same_size[0].intrinsics  # one stream profile for the whole recording
    for original, got in zip(same_size, read):
        assert got.intrinsics.fx == pytest.approx(recorded.fx, rel=1e-5)
        assert got.intrinsics.cx == pytest.approx(recorded.cx, rel=1e-5)
        np.testing.assert_allclose(got.depth_m, original.depth_m, atol=6e-4, equal_nan=True)


def test_run_on_a_recording_and_bad_recordings(tmp_path, frames, capsys):
    db3 = record_db3(tmp_path / "walk.db3", frames[:2])
    assert main(["run", str(db3), "--no-progress"]) == 0
    out, err = capsys.readouterr()
    assert [json.loads(line)["frame"] for line in out.splitlines()] == [0, 1]
    assert "librealsense recording" in err  # which reader the .db3 went to
    broken = tmp_path / "broken.bag"
    broken.write_bytes(b"#ROSBAG V2.0\n" + bytes(64))
    assert main(["run", str(broken), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "broken.bag" in err and len(err.strip().splitlines()) == 1


def test_realsense_viewer_bag_plays_back(capsys):
    """A ROS 1 ``.bag`` that librealsense 2.55 recorded (tests/data/make_realsense_bag.py):
    three 160x120 depth frames of a known ramp."""
    bag = Path(__file__).parent / "data" / "realsense_ramp.bag"
    frames = list(RealSenseSource(recording=bag))
    assert len(frames) == 3
    y, x = np.mgrid[0:120, 0:160]
    for k, frame in enumerate(frames):
        assert frame.index == k
        assert (frame.intrinsics.fx, frame.intrinsics.cx, frame.intrinsics.cy) == \
            pytest.approx((150.0, 79.5, 59.5))
        np.testing.assert_allclose(frame.depth_m, (800 + 10 * y + x + 100 * k) * 0.001,
                                   rtol=1e-6)
    assert main(["run", str(bag), "--no-progress"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 3
