"""ROS 2 bags (sqlite3 and MCAP) written with rosbags, read back as frames and run."""

import json

import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from stairsense.cli import main
from stairsense.errors import InputError
from stairsense.io import load_frame
from stairsense.io.ros2bag import Ros2BagSource

TYPESTORE = get_typestore(Stores.ROS2_HUMBLE)
T = TYPESTORE.types
DEPTH, INFO, IMU = "/camera/depth/image_rect_raw", "/camera/depth/camera_info", "/camera/imu"
COLOR = "/camera/color/image_raw"


def header(k: int):
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
        sec=100 + k // 30, nanosec=(k % 30) * 33_333_333), frame_id="camera_depth_optical_frame")


def depth_message(depth_m: np.ndarray, k: int, encoding: str):
    if encoding == "16UC1":
        raw = np.nan_to_num(np.round(depth_m * 1000), nan=0).astype("<u2")
    else:
        raw = depth_m.astype("<f4")
    h, w = depth_m.shape
    return T["sensor_msgs/msg/Image"](header=header(k), height=h, width=w, encoding=encoding,
                                      is_bigendian=0, step=w * raw.itemsize,
                                      data=raw.view(np.uint8).reshape(-1))


def color_message(rgb: np.ndarray, k: int, encoding: str = "rgb8"):
    h, w, _ = rgb.shape
    pixels = rgb if encoding == "rgb8" else rgb[..., ::-1]
    return T["sensor_msgs/msg/Image"](header=header(k), height=h, width=w, encoding=encoding,
                                      is_bigendian=0, step=3 * w,
                                      data=np.ascontiguousarray(pixels).reshape(-1))


def info_message(camera, k: int):
    K = np.array([camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1], float)
    return T["sensor_msgs/msg/CameraInfo"](
        header=header(k), height=camera.height, width=camera.width, distortion_model="plumb_bob",
        d=np.zeros(5), k=K, r=np.eye(3).reshape(-1), p=np.zeros(12), binning_x=0, binning_y=0,
        roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0,
                                                  do_rectify=False))


def imu_message(gravity, k: int):
    v3, q = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    a = -9.81 * np.asarray(gravity)  # at rest the accelerometer reads +g upwards
    return T["sensor_msgs/msg/Imu"](
        header=header(k), orientation=q(x=0, y=0, z=0, w=1), orientation_covariance=np.zeros(9),
        angular_velocity=v3(x=0, y=0, z=0), angular_velocity_covariance=np.zeros(9),
        linear_acceleration=v3(x=a[0], y=a[1], z=a[2]),
        linear_acceleration_covariance=np.zeros(9))


def write_bag(path, frames, storage=StoragePlugin.SQLITE3, encoding="16UC1", info=True,
              imu=True, color_encoding="rgb8"):
    """A rosbag2 bag of ``frames``: CameraInfo, Imu and colour before each depth Image."""
    with Writer(path, version=9, storage_plugin=storage) as writer:
        c_depth = writer.add_connection(DEPTH, "sensor_msgs/msg/Image", typestore=TYPESTORE)
        c_info = writer.add_connection(INFO, "sensor_msgs/msg/CameraInfo", typestore=TYPESTORE)
        c_imu = writer.add_connection(IMU, "sensor_msgs/msg/Imu", typestore=TYPESTORE)
        c_color = writer.add_connection(COLOR, "sensor_msgs/msg/Image", typestore=TYPESTORE)
        for k, frame in enumerate(frames):
            t = 1_000_000_000 + k * 33_333_333
            if info:
                writer.write(c_info, t, TYPESTORE.serialize_cdr(
                    info_message(frame.intrinsics, k), "sensor_msgs/msg/CameraInfo"))
            if imu and frame.gravity is not None:
                writer.write(c_imu, t + 1, TYPESTORE.serialize_cdr(
                    imu_message(frame.gravity, k), "sensor_msgs/msg/Imu"))
            if frame.color is not None:
                writer.write(c_color, t + 1, TYPESTORE.serialize_cdr(
                    color_message(frame.color, k, color_encoding), "sensor_msgs/msg/Image"))
            writer.write(c_depth, t + 2, TYPESTORE.serialize_cdr(
                depth_message(frame.depth_m, k, encoding), "sensor_msgs/msg/Image"))
    return path


@pytest.fixture(scope="module")
def frames(sim_dataset):
    frames = [load_frame(p) for p in sorted(sim_dataset.glob("*.depth.png"))]
    assert any(f.gravity is not None for f in frames)
    return frames


@pytest.mark.parametrize("storage, encoding, color_encoding", [
    (StoragePlugin.SQLITE3, "16UC1", "rgb8"), (StoragePlugin.MCAP, "32FC1", "bgr8")])
def test_bag_frames_match_the_originals(tmp_path, frames, storage, encoding, color_encoding):
    bag = write_bag(tmp_path / "bag", frames, storage, encoding, color_encoding=color_encoding)
    source = Ros2BagSource(bag)
    assert (source.depth_topic, source.info_topic, source.imu_topic, source.color_topic) == (
        DEPTH, INFO, IMU, COLOR)
    assert source.frames_total == len(frames)
    read = list(source)
    assert [f.index for f in read] == list(range(len(frames)))
    for original, got in zip(frames, read):
        assert got.intrinsics.fx == pytest.approx(original.intrinsics.fx)
        assert got.intrinsics.cy == pytest.approx(original.intrinsics.cy)
        np.testing.assert_allclose(got.depth_m, original.depth_m, atol=6e-4, equal_nan=True)
        np.testing.assert_array_equal(got.color, original.color)  # registered RGB
        if original.gravity is not None:
            np.testing.assert_allclose(got.gravity, original.gravity, atol=1e-9)
    assert read[1].timestamp_s == pytest.approx(100 + 1 / 30, abs=1e-6)


def test_run_on_a_bag_gives_the_reports_of_the_files(tmp_path, frames, sim_dataset, capsys):
    bag = write_bag(tmp_path / "bag", frames, StoragePlugin.MCAP)
    mcap = next(bag.glob("*.mcap"))
    for source in (bag, mcap):  # the rosbag2 folder, and its .mcap file alone
        assert main(["run", str(source), "--no-progress"]) == 0
        reports = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
        assert [r["frame"] for r in reports] == list(range(len(frames)))
    assert main(["run", str(sim_dataset), "--no-progress"]) == 0
    from_files = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["label"] for r in reports] == [r["label"] for r in from_files]


def test_bag_problems_are_one_line_errors(tmp_path, frames, capsys):
    no_info = write_bag(tmp_path / "no_info", frames[:1], info=False)
    with pytest.raises(InputError, match="holds no intrinsics"):
        Ros2BagSource(no_info)
    with pytest.raises(InputError, match="topic /nope is missing"):
        Ros2BagSource(write_bag(tmp_path / "ok", frames[:1]), depth_topic="/nope")
    with pytest.raises(InputError, match="topic /camera/imu is sensor_msgs/msg/Imu, expected "
                                         "sensor_msgs/msg/Image"):
        Ros2BagSource(tmp_path / "ok", depth_topic=IMU)

    rgb = tmp_path / "rgb"
    with Writer(rgb, version=9) as writer:
        c = writer.add_connection(DEPTH, "sensor_msgs/msg/Image", typestore=TYPESTORE)
        c_info = writer.add_connection(INFO, "sensor_msgs/msg/CameraInfo", typestore=TYPESTORE)
        msg = depth_message(frames[0].depth_m, 0, "16UC1")
        msg.encoding = "rgb8"
        writer.write(c_info, 1, TYPESTORE.serialize_cdr(info_message(frames[0].intrinsics, 0),
                                                        "sensor_msgs/msg/CameraInfo"))
        writer.write(c, 2, TYPESTORE.serialize_cdr(msg, "sensor_msgs/msg/Image"))
    with pytest.raises(InputError, match="no sensor_msgs/msg/Image topic with a depth encoding"):
        Ros2BagSource(rgb)
    with pytest.raises(InputError, match="encoding 'rgb8' is not a depth encoding"):
        list(Ros2BagSource(rgb, depth_topic=DEPTH))

    broken = tmp_path / "broken.mcap"
    data = next(write_bag(tmp_path / "whole", frames, StoragePlugin.MCAP).glob("*.mcap"))
    broken.write_bytes(data.read_bytes()[:200])
    assert main(["run", str(broken), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "broken.mcap" in err and len(err.strip().splitlines()) == 1


def cloud_message(points: np.ndarray, k: int, frame_id: str, dtype: str = "<f4",
                  pad: int = 4):
    """A PointCloud2 of ``points`` (N, 3), unorganized, fields x y z of ``dtype`` plus
    ``pad`` bytes of another field (an intensity) per point."""
    n, size = len(points), np.dtype(dtype).itemsize
    step = 3 * size + pad
    raw = np.zeros((n, step), np.uint8)
    raw[:, : 3 * size] = points.astype(dtype).view(np.uint8).reshape(n, 3 * size)
    field = T["sensor_msgs/msg/PointField"]
    datatype = 7 if size == 4 else 8
    fields = [field(name=a, offset=i * size, datatype=datatype, count=1)
              for i, a in enumerate("xyz")] + [field(name="intensity", offset=3 * size,
                                                     datatype=7, count=1)]
    head = header(k)
    head.frame_id = frame_id
    return T["sensor_msgs/msg/PointCloud2"](header=head, height=1, width=n, fields=fields,
                                            is_bigendian=False, point_step=step,
                                            row_step=n * step, data=raw.reshape(-1),
                                            is_dense=True)


@pytest.mark.parametrize("frame_id, dtype", [("os_sensor", "<f4"),
                                             ("camera_depth_optical_frame", "<f8")])
def test_lidar_bag_gives_the_scans_in_the_camera_frame(tmp_path, frame_id, dtype, capsys):
    from stairsense.geometry.frames import LIDAR_FROM_CAMERA
    from stairsense.sim.generate import render_frame

    scans = [render_frame(2026, i, "mixed", sensor="os1-128").frame for i in (0, 2)]
    optical = frame_id.endswith("_optical_frame")
    gravity_body = np.array([0.02, -0.01, -1.0]) / np.linalg.norm([0.02, -0.01, -1.0])
    bag = tmp_path / "lidar"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        c_cloud = writer.add_connection("/ouster/points", "sensor_msgs/msg/PointCloud2",
                                        typestore=TYPESTORE)
        c_imu = writer.add_connection(IMU, "sensor_msgs/msg/Imu", typestore=TYPESTORE)
        for k, scan in enumerate(scans):
            points = scan.points_m if optical else scan.points_m @ LIDAR_FROM_CAMERA.T
            imu = imu_message(gravity_body, k)
            imu.header.frame_id = frame_id if k == 1 else "os_imu"  # only the second shares axes
            writer.write(c_imu, 10 * k, TYPESTORE.serialize_cdr(imu, "sensor_msgs/msg/Imu"))
            writer.write(c_cloud, 10 * k + 1, TYPESTORE.serialize_cdr(
                cloud_message(points, k, frame_id, dtype), "sensor_msgs/msg/PointCloud2"))
    source = Ros2BagSource(bag)
    assert (source.cloud_topic, source.depth_topic, source.frames_total) == (
        "/ouster/points", None, 2)
    read = list(source)
    for scan, got in zip(scans, read):
        assert not got.is_organized
        np.testing.assert_allclose(got.points_m, scan.points_m, atol=1e-5)
    assert read[0].gravity is None  # the IMU of another frame
    expected = gravity_body if optical else gravity_body @ LIDAR_FROM_CAMERA
    np.testing.assert_allclose(read[1].gravity, expected, atol=1e-9)
    assert main(["run", str(bag), "--no-progress"]) == 0
    reports = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["label"] for r in reports] == ["up", "none"]


def test_point_cloud_without_xyz_floats_or_short_of_data_is_one_line_error():
    from stairsense.io.ros2bag import cloud_points

    msg = cloud_message(np.ones((5, 3)), 0, "os_sensor")
    msg.fields[2].name = "range"
    with pytest.raises(InputError, match="no float32 / float64 x, y, z fields "
                                         r"\(fields: x, y, range, intensity\)"):
        cloud_points(msg, "bag")
    short = cloud_message(np.ones((5, 3)), 0, "os_sensor")
    short.data = short.data[:-1]
    with pytest.raises(InputError, match=r"point cloud 5x1 \(point step 16, row step 80\) "
                                         "holds 79 bytes"):
        cloud_points(short, "bag")


@pytest.mark.parametrize("united, gyro_name", [(True, None), (False, "/camera/gyro/sample"),
                                               (False, "/camera/rate")])
def test_walking_imu_is_steadied_by_its_gyroscope(tmp_path, united, gyro_name):
    """8 s of a walking wearer's camera (tests/imu_motion.py): the IMU at 200 Hz, as
    realsense-ros publishes it (one united Imu topic, or accel/sample and gyro/sample
    apart; a gyroscope topic of another name is given), 30 depth frames a second. Each
    frame's gravity, from 3 s on, lies within 2 deg of the truth at its time; the latest
    accelerometer sample alone was up to 10 deg off."""
    from imu_motion import accelerometer, angle_deg, gyroscope, true_gravity

    v3 = T["geometry_msgs/msg/Vector3"]
    camera = type("Camera", (), {"width": 40, "height": 30, "fx": 30.0, "fy": 30.0,
                                 "cx": 19.5, "cy": 14.5})

    def stamped(t_s: float, msg):
        msg.header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
            sec=int(t_s), nanosec=round((t_s % 1) * 1e9)), frame_id="camera_imu_optical_frame")
        return msg

    def imu(t_s: float, accel, gyro):
        zero = [0.0, 0.0, 0.0]
        a, w = accel if accel is not None else zero, gyro if gyro is not None else zero
        return stamped(t_s, T["sensor_msgs/msg/Imu"](
            header=None, orientation=T["geometry_msgs/msg/Quaternion"](x=0, y=0, z=0, w=1),
            orientation_covariance=np.r_[-1.0, np.zeros(8)],
            angular_velocity=v3(x=w[0], y=w[1], z=w[2]),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=v3(x=a[0], y=a[1], z=a[2]),
            linear_acceleration_covariance=np.zeros(9)))

    depth = np.full((30, 40), 1.5)
    bag, frame_times = tmp_path / "walk", []
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        def add(topic: str, kind: str):
            return writer.add_connection(topic, kind, typestore=TYPESTORE)

        c_depth, c_info = add(DEPTH, "sensor_msgs/msg/Image"), add(INFO,
                                                                   "sensor_msgs/msg/CameraInfo")
        c_accel = add(IMU if united else "/camera/accel/sample", "sensor_msgs/msg/Imu")
        c_gyro = None if united else add(gyro_name, "sensor_msgs/msg/Imu")
        messages = []
        for k in range(8 * 200):
            t = 100.0 + k / 200.0
            a, w = accelerometer(t - 100.0), gyroscope(t - 100.0)
            if united:
                messages.append((t, c_accel, imu(t, a, w), "sensor_msgs/msg/Imu"))
            else:
                messages.append((t, c_gyro, imu(t, None, w), "sensor_msgs/msg/Imu"))
                messages.append((t + 1e-4, c_accel, imu(t + 1e-4, a, None), "sensor_msgs/msg/Imu"))
        for k in range(8 * 30):
            t = 100.0 + k / 30.0 + 0.001
            frame_times.append(t - 100.0)
            messages.append((t, c_info, stamped(t, info_message(camera, k)),
                             "sensor_msgs/msg/CameraInfo"))
            messages.append((t + 1e-5, c_depth, stamped(t, depth_message(depth, k, "32FC1")),
                             "sensor_msgs/msg/Image"))
        for t, connection, msg, kind in sorted(messages, key=lambda m: m[0]):
            writer.write(connection, round(t * 1e9), TYPESTORE.serialize_cdr(msg, kind))
    given = gyro_name if gyro_name is not None and "gyro" not in gyro_name else None
    source = Ros2BagSource(bag, gyro_topic=given)
    assert source.gyro_topic == gyro_name
    frames = list(source)
    assert len(frames) == len(frame_times)
    errors = [angle_deg(f.gravity, true_gravity(t)) for f, t in zip(frames, frame_times)
              if t >= 3.0]
    raw = [angle_deg(-accelerometer(t), true_gravity(t)) for t in frame_times if t >= 3.0]
    assert max(raw) > 8.0
    assert max(errors) < 2.0
    if given is not None:
        assert main(["run", str(bag), "--gyro-topic", given, "--no-progress"]) == 0
        with pytest.raises(InputError, match="topic /camera/depth/camera_info is "
                                             "sensor_msgs/msg/CameraInfo, expected "
                                             "sensor_msgs/msg/Imu"):
            Ros2BagSource(bag, gyro_topic=INFO)
