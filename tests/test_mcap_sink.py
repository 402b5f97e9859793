"""The Foxglove MCAP sink, read back with the mcap library and its protobuf decoder."""

import json
from collections import Counter

import numpy as np
import pytest

pytest.importorskip("foxglove")
pytest.importorskip("mcap_protobuf")

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from stairsense.cli import main
from stairsense.geometry.frames import floor_from_camera_rotation

TOPICS = {"/camera/depth": "foxglove.RawImage", "/camera/color": "foxglove.RawImage",
          "/camera/calibration": "foxglove.CameraCalibration",
          "/camera/points": "foxglove.PointCloud", "/tf": "foxglove.FrameTransform",
          "/stairs": "foxglove.SceneUpdate", "/report": "foxglove.Log"}


def read_mcap(path):
    """[(topic, schema name, log time, decoded message)] in file order."""
    with open(path, "rb") as f:
        return [(channel.topic, schema.name, message.log_time, decoded)
                for schema, channel, message, decoded
                in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()]


def test_mcap_holds_frames_and_the_stair_model_where_the_detector_put_it(tmp_path, capsys):
    mcap, out = tmp_path / "walk.mcap", tmp_path / "run"
    assert main(["run", "sim:walk-up", "--n", "3", "--mcap", str(mcap), "--out", str(out),
                 "--no-progress"]) == 0
    reports = [json.loads(line) for line in (out / "reports.jsonl").read_text().splitlines()]
    messages = read_mcap(mcap)
    assert {t: s for t, s, _, _ in messages} == TOPICS
    counts = Counter(t for t, _, _, _ in messages)
    assert counts["/camera/depth"] == counts["/report"] == counts["/stairs"] == 3

    by_time = {}
    for topic, _, log_time, msg in messages:
        by_time.setdefault(log_time, {})[topic] = msg
    assert len(by_time) == 3  # one log time per frame, 30 fps walk timestamps
    checked = 0
    for report, (_, frame) in zip(reports, sorted(by_time.items())):
        assert json.loads(frame["/report"].message) == report
        depth = frame["/camera/depth"]
        assert depth.encoding == "32FC1" and len(depth.data) == 4 * depth.width * depth.height
        assert len(frame["/camera/points"].data) % 12 == 0
        if report["label"] == "none":
            continue
        tf = frame["/tf"]
        assert tf.translation.z == pytest.approx(report["camera_height_m"])
        q = tf.rotation  # floor <- camera rotation, the one the report's gravity gives
        from scipy.spatial.transform import Rotation

        np.testing.assert_allclose(Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix(),
                                   floor_from_camera_rotation(report["gravity_camera"]),
                                   atol=1e-6)
        entity = frame["/stairs"].entities[0]
        assert entity.frame_id == "floor"
        drawn = [[p.x, p.y, p.z] for line in entity.lines for p in line.points]
        np.testing.assert_allclose(drawn, np.reshape(report["edges_floor_m"], (-1, 3)),
                                   atol=1e-9)
        assert entity.texts[0].text.startswith(f"stairs {report['label']}")
        checked += 1
    assert checked >= 2


def test_mcap_of_a_lidar_run_holds_its_points(tmp_path, capsys):
    pytest.importorskip("open3d")
    scans, mcap = tmp_path / "scans", tmp_path / "scans.mcap"
    assert main(["sim", "--out", str(scans), "--n", "2", "--seed", "2026", "--sensor",
                 "os1-128"]) == 0
    assert main(["run", str(scans), "--mcap", str(mcap), "--no-progress"]) == 0
    from stairsense.io import load_frame

    messages = read_mcap(mcap)
    assert {t for t, _, _, _ in messages} == {"/camera/points", "/tf", "/stairs", "/report"}
    clouds = [m for t, _, _, m in messages if t == "/camera/points"]
    for k, cloud in enumerate(clouds):  # every 4th return of each scan, in order
        points = np.frombuffer(cloud.data, "<f4").reshape(-1, 3)
        np.testing.assert_array_equal(
            points, load_frame(scans / f"mixed_{k:05d}.pcd").points_m[::4])
