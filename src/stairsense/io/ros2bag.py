"""Depth frames from ROS 2 bags, read with rosbags (the ``ros`` extra; no ROS installation).

A bag is a rosbag2 folder (``metadata.yaml`` with sqlite3 ``.db3`` or ``.mcap`` storage)
or a single ``.mcap`` / ``.db3`` file. Frames come from a ``sensor_msgs/msg/Image`` depth
topic (encoding ``16UC1``: millimetres, or ``32FC1``: metres; 0 or NaN = no measurement)
with the latest ``sensor_msgs/msg/CameraInfo`` before each image (intrinsics from ``k``)
and, when the bag has one, gravity from its ``sensor_msgs/msg/Imu`` messages up to the
image: the opposite of their ``linear_acceleration`` (an accelerometer at rest reads +g
upwards), steadied by their ``angular_velocity`` where they carry one (a united IMU
topic, or a separate Imu topic named "gyro" as realsense-ros publishes;
:class:`~stairsense.io.imu.GravityFilter`), taken in the camera frame (as in a
RealSense's IMU optical frame, which is aligned with its depth optical frame), and the
latest rgb8 / bgr8 ``Image`` of the depth image's size as its registered colour (e.g.
realsense-ros with ``align_depth``). Topics not given are found by type (an Image topic
of a depth encoding, preferring names with "depth"; the CameraInfo topic of the same
namespace; any Imu, preferring "accel", and another named "gyro"; a colour Image,
preferring "color").

A bag without a depth Image topic (or with ``cloud_topic`` given) gives the point clouds
of a ``sensor_msgs/msg/PointCloud2`` topic instead (a LiDAR's, preferring names with
"points"): unorganized frames of their finite ``x y z`` points (float32 or float64
fields). Their axes follow ROS REP 103 by ``header.frame_id``: a frame named
``*_optical_frame`` is a camera's (x right, y down, z forward, as SPEC), any other a
body's (x forward, y left, z up, as LiDAR drivers publish), turned to the camera frame.
Gravity comes from the latest Imu whose ``frame_id`` is the cloud's (the same axes; a
LiDAR's IMU in its own frame is not, and without one the detector finds the floor itself).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from stairsense._extras import require
from stairsense.errors import InputError
from stairsense.geometry.frames import camera_from_lidar
from stairsense.io.imu import GravityFilter
from stairsense.types import CameraIntrinsics, Frame

IMAGE, CAMERA_INFO, IMU = "sensor_msgs/msg/Image", "sensor_msgs/msg/CameraInfo", "sensor_msgs/msg/Imu"
CLOUD = "sensor_msgs/msg/PointCloud2"
CLOUD_FIELD_TYPES = {7: "f4", 8: "f8"}  # PointField FLOAT32, FLOAT64
OPTICAL_FRAME_SUFFIX = "_optical_frame"  # ROS REP 103: camera axes; other frames body axes
DEPTH_ENCODINGS = {"16UC1": (np.uint16, 0.001), "mono16": (np.uint16, 0.001),
                   "32FC1": (np.float32, 1.0)}
COLOR_ENCODINGS = ("rgb8", "bgr8")
BAG_SUFFIXES = (".mcap", ".db3")


def is_ros2_bag(path: Path) -> bool:
    """A rosbag2 folder (with ``metadata.yaml``) or an ``.mcap`` / ``.db3`` file."""
    path = Path(path)
    return ((path.is_dir() and (path / "metadata.yaml").is_file())
            or (path.is_file() and path.suffix.lower() in BAG_SUFFIXES))


def _namespace(topic: str) -> str:
    return topic.rsplit("/", 1)[0]


def depth_image(msg, where: str) -> tuple[np.ndarray, float]:
    """(H, W) depth in the message's units and the metres per unit of a depth ``Image``;
    InputError for another encoding or a data size that does not match."""
    if msg.encoding not in DEPTH_ENCODINGS:
        raise InputError(f"depth image encoding {msg.encoding!r} is not a depth encoding "
                         f"({', '.join(DEPTH_ENCODINGS)})", where)
    dtype, scale = DEPTH_ENCODINGS[msg.encoding]
    dtype = np.dtype(dtype).newbyteorder(">" if msg.is_bigendian else "<")
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if h == 0 or w == 0 or step < w * dtype.itemsize or data.size < h * step:
        raise InputError(f"depth image {w}x{h} (step {step}) holds {data.size} bytes", where)
    rows = data[: h * step].reshape(h, step)[:, : w * dtype.itemsize]
    return np.ascontiguousarray(rows).view(dtype).astype(dtype.newbyteorder("=")), scale


def cloud_points(msg, where: str) -> np.ndarray:
    """(N, 3) float32 finite points of a ``PointCloud2`` in its own axes (the origin, as some
    drivers write for no return, left out); InputError without float x, y, z fields or for
    a data size that does not match."""
    fields = {f.name: f for f in msg.fields}
    if any(name not in fields or fields[name].datatype not in CLOUD_FIELD_TYPES
           for name in "xyz"):
        raise InputError("point cloud has no float32 / float64 x, y, z fields (fields: "
                         f"{', '.join(fields) or 'none'})", where)
    order = ">" if msg.is_bigendian else "<"
    h, w = int(msg.height), int(msg.width)
    step, row_step = int(msg.point_step), int(msg.row_step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if step <= 0 or row_step < w * step or data.size < h * row_step:
        raise InputError(f"point cloud {w}x{h} (point step {step}, row step {row_step}) "
                         f"holds {data.size} bytes", where)
    dtype = np.dtype({"names": list("xyz"),
                      "formats": [order + CLOUD_FIELD_TYPES[fields[n].datatype] for n in "xyz"],
                      "offsets": [int(fields[n].offset) for n in "xyz"], "itemsize": step})
    rows = np.ascontiguousarray(data[: h * row_step].reshape(h, row_step)[:, : w * step])
    records = rows.view(dtype).reshape(-1)
    points = np.stack([records[n].astype(np.float32) for n in "xyz"], axis=1)
    return points[np.isfinite(points).all(axis=1) & (points != 0).any(axis=1)]


def color_image(msg, depth_msg) -> np.ndarray | None:
    """(H, W, 3) uint8 RGB of a colour ``Image`` (rgb8 / bgr8) registered to the depth image
    ``depth_msg`` (same size), else None: colour of another size is not registered."""
    if msg is None or msg.encoding not in COLOR_ENCODINGS or (msg.width, msg.height) != (
            depth_msg.width, depth_msg.height):
        return None
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if step < 3 * w or data.size < h * step:
        return None
    rgb = data[: h * step].reshape(h, step)[:, : 3 * w].reshape(h, w, 3)
    return np.ascontiguousarray(rgb[..., ::-1] if msg.encoding == "bgr8" else rgb)


class Ros2BagSource:
    """The depth frames of a ROS 2 bag (see the module docstring), in time order."""

    def __init__(self, path, depth_topic: str | None = None, info_topic: str | None = None,
                 imu_topic: str | None = None, color_topic: str | None = None,
                 cloud_topic: str | None = None, gyro_topic: str | None = None):
        self.path = Path(path)
        self._any_reader = require("rosbags.highlevel", "ROS 2 bags", "ros").AnyReader
        typesys = require("rosbags.typesys", "ROS 2 bags", "ros")
        self._typestore = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
        with self._open() as reader:
            topics = {c.topic: c.msgtype for c in reader.connections if c.msgcount > 0}
            encodings = self._image_encodings(reader, topics)
            clouds = [t for t, m in topics.items() if m == CLOUD]
            self.cloud_topic = cloud_topic or (
                min(clouds, key=lambda t: ("points" not in t.lower(), t))
                if clouds and depth_topic is None
                and not any(e in DEPTH_ENCODINGS for e in encodings.values()) else None)
            if self.cloud_topic is not None:
                # Point cloud mode: the clouds and an Imu.
                self.depth_topic = self.info_topic = self.color_topic = None
                self.imu_topic = imu_topic or self._find(topics, IMU, None, required=False)
                frames_topic = self.cloud_topic
                expected = ((self.cloud_topic, CLOUD), (self.imu_topic, IMU))
            else:
                self.depth_topic = depth_topic or self._find_depth(encodings)
                self.color_topic = color_topic or min(
                    (t for t, e in encodings.items()
                     if e in COLOR_ENCODINGS and t != self.depth_topic),
                    key=lambda t: ("color" not in t.lower(), t), default=None)
                self.info_topic = info_topic or self._find(topics, CAMERA_INFO,
                                                          _namespace(self.depth_topic))
                self.imu_topic = imu_topic or self._find(topics, IMU, None, "accel",
                                                         required=False)
                frames_topic = self.depth_topic
                expected = ((self.depth_topic, IMAGE), (self.info_topic, CAMERA_INFO),
                            (self.imu_topic, IMU), (self.color_topic, IMAGE))
            # A separate gyroscope topic (realsense-ros without unite_imu_method).
            self.gyro_topic = gyro_topic or min(
                (t for t, m in topics.items()
                 if m == IMU and t != self.imu_topic and "gyro" in t.lower()), default=None)
            for topic, msgtype in (*expected, (self.gyro_topic, IMU)):
                if topic is not None and topics.get(topic) != msgtype:
                    found = topics.get(topic)
                    raise InputError(f"topic {topic} is {'missing' if found is None else found}"
                                     f", expected {msgtype}", self.path)
            self.frames_total = sum(c.msgcount for c in reader.connections
                                    if c.topic == frames_topic)
        self.name = f"ROS 2 bag {self.path} ({frames_topic})"

    @contextmanager
    def _open(self):
        """The opened rosbags reader, closed on leaving; InputError for an unreadable bag."""
        from rosbags.highlevel import AnyReaderError

        try:
            reader = self._any_reader([self.path], default_typestore=self._typestore)
            reader.open()
        except (AnyReaderError, OSError, ValueError, KeyError) as err:
            raise InputError(f"cannot read ROS 2 bag ({type(err).__name__}: "
                             f"{' '.join(str(err).split())})", self.path) from None
        try:
            yield reader
        finally:
            reader.close()

    @staticmethod
    def _image_encodings(reader, topics: dict[str, str]) -> dict[str, str]:
        """The encoding of the first message of each Image topic."""
        encodings = {}
        for connection in (c for c in reader.connections if topics.get(c.topic) == IMAGE):
            for _, _, raw in reader.messages(connections=[connection]):
                encodings[connection.topic] = reader.deserialize(raw, IMAGE).encoding
                break
        return encodings

    def _find_depth(self, encodings: dict[str, str]) -> str:
        depth = [t for t, e in encodings.items() if e in DEPTH_ENCODINGS]
        if not depth:
            raise InputError(f"no {IMAGE} topic with a depth encoding "
                             f"({', '.join(DEPTH_ENCODINGS)}) and no {CLOUD} topic; give "
                             "--depth-topic", self.path)
        return min(depth, key=lambda t: ("depth" not in t.lower(), t))

    def _find(self, topics: dict[str, str], msgtype: str, namespace: str | None,
              prefer: str = "", required: bool = True) -> str | None:
        found = sorted((t for t, m in topics.items() if m == msgtype),
                       key=lambda t: (namespace is not None and _namespace(t) != namespace,
                                      prefer not in t.lower(), t))
        if not found and required:
            raise InputError(f"no {msgtype} topic: the bag holds no intrinsics for its depth "
                             "images", self.path)
        return found[0] if found else None

    def __iter__(self) -> Iterator[Frame]:
        topics = {self.depth_topic, self.info_topic, self.imu_topic, self.gyro_topic,
                  self.color_topic, self.cloud_topic} - {None}
        camera, gravity, color, index = None, None, None, 0
        imu_frame, imu = None, GravityFilter()
        with self._open() as reader:
            connections = [c for c in reader.connections if c.topic in topics]
            try:
                for connection, _, raw in reader.messages(connections=connections):
                    msg = reader.deserialize(raw, connection.msgtype)
                    if connection.topic == self.info_topic:
                        camera = msg
                    elif connection.topic in (self.imu_topic, self.gyro_topic):
                        t_s = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
                        w = msg.angular_velocity
                        rate = np.array([w.x, w.y, w.z], dtype=float)
                        if rate.any():  # exactly zero: an accelerometer's message
                            imu.gyro(t_s, rate)
                        if connection.topic == self.imu_topic:
                            a = msg.linear_acceleration
                            imu.accel(t_s, [a.x, a.y, a.z])
                            gravity = imu.gravity
                            imu_frame = msg.header.frame_id
                    elif connection.topic == self.color_topic:
                        color = msg
                    elif connection.topic == self.cloud_topic:
                        yield self._cloud_frame(
                            msg, gravity if imu_frame == msg.header.frame_id else None, index)
                        index += 1
                    else:
                        yield self._frame(msg, camera, gravity, color, index)
                        index += 1
            except InputError:
                raise
            except Exception as err:  # noqa: BLE001 - any decoding error of a broken bag
                raise InputError(f"broken message after frame {index} "
                                 f"({type(err).__name__}: {err})", self.path) from None

    def _cloud_frame(self, msg, gravity, index: int) -> Frame:
        where = f"{self.path} ({self.cloud_topic}, frame {index})"
        points = cloud_points(msg, where)
        if not msg.header.frame_id.endswith(OPTICAL_FRAME_SUFFIX):
            points = camera_from_lidar(points)  # body axes: x forward, y left, z up
            gravity = None if gravity is None else camera_from_lidar(gravity)
        if not len(points):
            raise InputError("point cloud has no valid points", where)
        stamp = msg.header.stamp
        return Frame(points_m=points, gravity=gravity,
                     timestamp_s=stamp.sec + stamp.nanosec * 1e-9,
                     source=f"{self.path.name}:{self.cloud_topic}", index=index)

    def _frame(self, msg, info, gravity, color_msg, index: int) -> Frame:
        where = f"{self.path} ({self.depth_topic}, frame {index})"
        if info is None:
            raise InputError(f"no {self.info_topic} message before the depth image: no "
                             "intrinsics", where)
        depth, scale = depth_image(msg, where)
        k = np.asarray(info.k, dtype=float)
        try:
            intrinsics = CameraIntrinsics(int(msg.width), int(msg.height), k[0], k[4], k[2],
                                          k[5], scale)
            intrinsics.validate(where)
        except (ValueError, IndexError) as err:
            raise InputError(f"bad CameraInfo: {err}", where) from None
        stamp = msg.header.stamp
        return Frame(depth_m=depth.astype(np.float32) * np.float32(scale),
                     intrinsics=intrinsics, gravity=gravity, color=color_image(color_msg, msg),
                     timestamp_s=stamp.sec + stamp.nanosec * 1e-9,
                     source=f"{self.path.name}:{self.depth_topic}", index=index)
