"""RealSense input through the real pyrealsense2: no camera here; recordings played back:
a RealSense Viewer-style .bag written by the test with rosbags in librealsense's layout, a
.bag that librealsense 2.55 recorded from a software device (tests/data), and a .db3 that
librealsense 2.59 records from a software device in the test."""

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

rs = pytest.importorskip("pyrealsense2")

from stairsense.cli import main
from stairsense.io import load_frame
from stairsense.io.realsense import RealSenseSource, post_processed, software_depth_sensor


def write_realsense_bag(path, frames):
    """A RealSense Viewer-style ROS 1 ``.bag`` of ``frames`` (depth, 1 mm units) written with
    rosbags in librealsense's layout (file version 4; device 0, sensor 0 "Stereo Module",
    stream Depth_0 with its StreamInfo, CameraInfo, Depth Units option and extrinsics as
    static messages at t = 1 ns; per frame an Image of encoding mono16 followed by the
    depth units as float32, as librealsense writes it, and its metadata)."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    typestore = get_typestore(Stores.ROS1_NOETIC)
    typestore.register(get_types_from_msg("uint32 fps\nstring encoding\nbool is_recommended\n",
                                          "realsense_msgs/msg/StreamInfo"))
    T = typestore.types
    camera = frames[0].intrinsics
    stream = "/device_0/sensor_0/Depth_0"

    def header(seq, stamp_ns, frame_id=""):
        return T["std_msgs/msg/Header"](seq=seq, frame_id=frame_id, stamp=T[
            "builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9))

    static = [
        ("/file_version", T["std_msgs/msg/UInt32"](data=4)),
        ("/device_0/sensor_0/info", T["diagnostic_msgs/msg/KeyValue"](key="Name",
                                                                      value="Stereo Module")),
        (f"{stream}/info", T["realsense_msgs/msg/StreamInfo"](fps=30, encoding="mono16",
                                                              is_recommended=False)),
        (f"{stream}/info/camera_info", T["sensor_msgs/msg/CameraInfo"](
            header=header(0, 0), height=camera.height, width=camera.width, distortion_model="",
            D=np.zeros(5), K=np.array([camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1],
                                      float),
            R=np.zeros(9), P=np.zeros(12), binning_x=0, binning_y=0,
            roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0,
                                                      do_rectify=False))),
        ("/device_0/sensor_0/option/Depth_Units/value", T["std_msgs/msg/Float32"](data=0.001)),
        ("/device_0/sensor_0/option/Depth_Units/description",
         T["std_msgs/msg/String"](data="Number of meters represented by a single depth unit")),
        (f"{stream}/tf/1", T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=0, y=0, z=0),
            rotation=T["geometry_msgs/msg/Quaternion"](x=0, y=0, z=0, w=1))),
    ]
    with Writer(path) as writer:
        for topic, msg in static:
            connection = writer.add_connection(topic, msg.__msgtype__, typestore=typestore)
            writer.write(connection, 1, typestore.serialize_ros1(msg, msg.__msgtype__))
        image = writer.add_connection(f"{stream}/image/data", "sensor_msgs/msg/Image",
                                      typestore=typestore)
        metadata = writer.add_connection(f"{stream}/image/metadata",
                                         "diagnostic_msgs/msg/KeyValue", typestore=typestore)
        for k, frame in enumerate(frames):
            t = 1000 + k * 33_333_333
            pixels = np.nan_to_num(np.round(frame.depth_m * 1000), nan=0).astype("<u2")
            msg = T["sensor_msgs/msg/Image"](
                header=header(k, k * 33_333_333, "1"), height=camera.height, width=camera.width,
                encoding="mono16", is_bigendian=0, step=2 * camera.width,
                data=pixels.view(np.uint8).reshape(-1))
            raw = bytes(typestore.serialize_ros1(msg, "sensor_msgs/msg/Image"))
            writer.write(image, t, raw + np.float32(0.001).tobytes())
            for key, value in (("system_time", "0.000000"), ("timestamp_domain",
                                                             "Hardware Clock")):
                writer.write(metadata, t, typestore.serialize_ros1(
                    T["diagnostic_msgs/msg/KeyValue"](key=key, value=value),
                    "diagnostic_msgs/msg/KeyValue"))
    return path


def _motion_stream(rs, sensor, stream, uid: int, fps: int):
    """A motion stream (``rs.stream.accel`` or ``gyro``) of a software sensor, identity
    intrinsics."""
    motion = rs.motion_stream()
    motion.type, motion.index, motion.uid, motion.fps = stream, 0, uid, fps
    motion.fmt = rs.format.motion_xyz32f
    intrinsics = rs.motion_device_intrinsic()
    intrinsics.data = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]
    intrinsics.noise_variances = intrinsics.bias_variances = [0, 0, 0]
    motion.intrinsics = intrinsics
    return sensor.add_motion_stream(motion)


def record_db3(path, frames, imu: bool = True, motion=None):
    """``frames`` (depth in 1 mm units; frame k at k / 30 s) recorded by librealsense from a
    software device, with ``imu`` an accelerometer sample of each frame's gravity where it
    has one, or with ``motion`` (a list of (t_s, accel m/s^2, gyro rad/s)) those samples of
    an accelerometer and a gyroscope, each before the first frame after it."""
    first = frames[0].intrinsics
    device = rs.software_device()
    sensor, profile = software_depth_sensor(rs, device, replace(first, depth_scale=0.001))
    sensors = [(sensor, [profile])]
    if imu or motion is not None:
        module = device.add_sensor("Motion Module")
        streams = [_motion_stream(rs, module, rs.stream.accel, 1, 100)]
        if motion is not None:
            streams.append(_motion_stream(rs, module, rs.stream.gyro, 2, 200))
        sensors.append((module, streams))
    recorder = rs.recorder(str(path), device)
    for s, profiles in sensors:
        s.open(profiles)
        s.start(rs.frame_queue())

    def sample(profile, xyz, t_s: float, number: int) -> None:
        reading = rs.vector()
        reading.x, reading.y, reading.z = np.asarray(xyz, float).tolist()
        frame = rs.software_motion_frame()
        frame.data, frame.timestamp, frame.frame_number = reading, t_s * 1000, number
        frame.domain = rs.timestamp_domain.hardware_clock
        frame.profile = profile.as_motion_stream_profile()
        module.on_motion_frame(frame)

    pending = list(motion or [])
    for k, frame in enumerate(frames):
        while pending and pending[0][0] < k / 30:
            n = len(motion) - len(pending)
            t_s, accel, gyro = pending.pop(0)
            sample(streams[1], gyro, t_s, n)
            sample(streams[0], accel, t_s + 1e-4, n)
            time.sleep(0.002)
        if imu and motion is None and frame.gravity is not None:
            # At rest the accelerometer reads +g upwards.
            sample(streams[0], -9.81 * np.asarray(frame.gravity), k / 30, k)
        pixels = np.nan_to_num(np.round(frame.depth_m * 1000), nan=0).astype(np.uint16)
        video = rs.software_video_frame()
        video.pixels, video.bpp, video.stride = pixels, 2, 2 * first.width
        video.timestamp, video.frame_number = k * 1000 / 30 + 1, k
        video.domain, video.profile = rs.timestamp_domain.hardware_clock, \
            profile.as_video_stream_profile()
        sensor.on_video_frame(video)
        time.sleep(0.02)
    time.sleep(0.3)  # the recorder writes on its own thread: let it take the last frame
    for s, _ in sensors:
        s.stop()
        s.close()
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
    for _ in range(3):  # every frame, every time: playback is paused until all sensors start
        read = list(RealSenseSource(recording=db3))
        assert len(read) == len(same_size) >= 3
    recorded = same_size[0].intrinsics  # one stream profile for the whole recording
    gravities = [f.gravity for f in same_size if f.gravity is not None]
    for k, (original, got) in enumerate(zip(same_size, read)):
        assert round((got.timestamp_s * 1000 - 1) * 30 / 1000) == k  # recorded at 30 fps
        assert got.intrinsics.fx == pytest.approx(recorded.fx, rel=1e-5)
        assert got.intrinsics.cx == pytest.approx(recorded.cx, rel=1e-5)
        np.testing.assert_allclose(got.depth_m, original.depth_m, atol=6e-4, equal_nan=True)
        if got.gravity is not None:  # an accelerometer sample of the recording, sign right
            assert min(np.abs(got.gravity - g).max() for g in gravities) < 1e-5
    assert any(f.gravity is not None for f in read)


def test_recording_filters_are_the_sdks_post_processing(tmp_path, frames):
    """A recording played back with decimation and the spatial filter gives, frame by
    frame, what post_processed gives on the recorded depth: the same librealsense chain
    (the spatial filter on disparity); the decimated camera is half the recorded one."""
    same_size = [f for f in frames if f.intrinsics.shape == frames[0].intrinsics.shape][:3]
    db3 = record_db3(tmp_path / "walk.db3", same_size, imu=False)
    chain = ("decimation", "spatial")
    played = list(RealSenseSource(recording=db3, filters=chain))
    recorded = list(RealSenseSource(recording=db3))
    assert len(played) == len(recorded) == len(same_size)
    for got, raw in zip(played, recorded):
        want = post_processed(raw, chain)
        assert got.intrinsics.shape == want.intrinsics.shape == (raw.intrinsics.height // 2,
                                                                 raw.intrinsics.width // 2)
        assert got.intrinsics.fx == pytest.approx(raw.intrinsics.fx / 2, rel=1e-5)
        np.testing.assert_allclose(got.depth_m, want.depth_m, atol=1e-6, equal_nan=True)
        assert 0.002 < np.nanmean(np.abs(want.depth_m - post_processed(raw, ("decimation",)).depth_m))


def test_run_on_a_recording_and_bad_recordings(tmp_path, frames, capsys):
    db3 = record_db3(tmp_path / "walk.db3", frames[:2], imu=False)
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


def test_bag_written_in_librealsense_layout_plays_back(tmp_path, frames, capsys):
    pytest.importorskip("rosbags")
    same_size = [f for f in frames if f.intrinsics.shape == frames[0].intrinsics.shape]
    bag = write_realsense_bag(tmp_path / "walk.bag", same_size)
    read = list(RealSenseSource(recording=bag))
    assert len(read) == len(same_size)
    for original, got in zip(same_size, read):
        assert got.intrinsics.fx == pytest.approx(same_size[0].intrinsics.fx, rel=1e-6)
        np.testing.assert_allclose(got.depth_m, original.depth_m, atol=6e-4, equal_nan=True)
    assert main(["run", str(bag), "--no-progress"]) == 0
    reports = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["frame"] for r in reports] == list(range(len(same_size)))


def test_walking_recording_gravity_is_steadied_by_its_gyroscope(tmp_path):
    """A D435i-like recording of a walking wearer's camera (tests/imu_motion.py; 100 Hz
    accelerometer and gyroscope, 30 depth frames a second for 6 s). librealsense's
    pipeline hands over the latest motion samples with each depth frame, so the filter
    sees a third of them: each frame's gravity, from 3 s on, lies within 2.5 deg of the
    truth; the latest accelerometer sample alone was up to 10 deg off."""
    from imu_motion import accelerometer, angle_deg, gyroscope, true_gravity

    from stairsense.types import CameraIntrinsics, Frame

    camera = CameraIntrinsics(64, 48, 50.0, 50.0, 31.5, 23.5, 0.001)
    frames = [Frame(depth_m=np.full((48, 64), 1.5, np.float32), intrinsics=camera)] * 180
    motion = [(t, accelerometer(t), gyroscope(t)) for t in np.arange(0.0, 6.0, 0.01)]
    db3 = record_db3(tmp_path / "walk.db3", frames, motion=motion)
    read = list(RealSenseSource(recording=db3))
    assert len(read) >= len(frames) - 2
    times = [f.timestamp_s - 0.001 for f in read]
    errors = [angle_deg(f.gravity, true_gravity(t)) for f, t in zip(read, times) if t >= 3.0]
    raw = [angle_deg(-accelerometer(t), true_gravity(t)) for t in times if t >= 3.0]
    assert max(raw) > 8.0
    assert max(errors) < 2.5
