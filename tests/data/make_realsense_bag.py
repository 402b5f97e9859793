"""Write ``realsense_ramp.bag``: a RealSense Viewer-style ROS 1 recording, made by
librealsense itself (a software device recorded by ``rs.recorder``), for the playback test.

librealsense 2.56 and later record ``.db3`` only, so this needs an older pyrealsense2:

    python -m venv /tmp/rs255 && /tmp/rs255/bin/pip install 'pyrealsense2<2.56' numpy
    /tmp/rs255/bin/python tests/data/make_realsense_bag.py tests/data/realsense_ramp.bag

Three 160x120 depth frames (Z16, 1 mm units, fx = fy = 150, principal point at the centre),
frame k holding ``ramp_mm(k)``; ``tests/test_realsense.py`` holds the same formula.
"""

import sys
import time

import numpy as np
import pyrealsense2 as rs

WIDTH, HEIGHT, FRAMES = 160, 120, 3


def ramp_mm(k: int) -> np.ndarray:
    y, x = np.mgrid[0:HEIGHT, 0:WIDTH]
    return (800 + 10 * y + x + 100 * k).astype(np.uint16)


def main(path: str) -> None:
    device = rs.software_device()
    sensor = device.add_sensor("Stereo Module")
    intrinsics = rs.intrinsics()
    intrinsics.width, intrinsics.height = WIDTH, HEIGHT
    intrinsics.fx = intrinsics.fy = 150.0
    intrinsics.ppx, intrinsics.ppy = (WIDTH - 1) / 2, (HEIGHT - 1) / 2
    intrinsics.model, intrinsics.coeffs = rs.distortion.none, [0.0] * 5
    stream = rs.video_stream()
    stream.type, stream.index, stream.uid, stream.fps = rs.stream.depth, 0, 0, 30
    stream.width, stream.height, stream.bpp, stream.fmt = WIDTH, HEIGHT, 2, rs.format.z16
    stream.intrinsics = intrinsics
    profile = sensor.add_video_stream(stream)
    sensor.add_read_only_option(rs.option.depth_units, 0.001)
    recorder = rs.recorder(path, device)
    sensor.open(profile)
    sensor.start(rs.frame_queue())
    for k in range(FRAMES):
        frame = rs.software_video_frame()
        frame.pixels, frame.bpp, frame.stride = ramp_mm(k), 2, 2 * WIDTH
        frame.timestamp, frame.frame_number = k * 1000 / 30, k
        frame.domain = rs.timestamp_domain.hardware_clock
        frame.profile = profile.as_video_stream_profile()
        sensor.on_video_frame(frame)
        time.sleep(0.05)
    sensor.stop()
    sensor.close()
    del recorder  # writes and closes the file


if __name__ == "__main__":
    main(sys.argv[1])
