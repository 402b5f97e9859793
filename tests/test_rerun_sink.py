"""The Rerun recording sink, read back with rerun-sdk's own .rrd reader."""

import json
from collections import Counter

import numpy as np
import pytest

pytest.importorskip("rerun")

from rerun.chunk import RrdReader

from stairsense.cli import main
from stairsense.geometry.frames import floor_from_camera_rotation


def test_rrd_holds_frames_and_the_stair_model_where_the_detector_put_it(tmp_path, capsys):
    rrd, out = tmp_path / "walk.rrd", tmp_path / "run"
    assert main(["run", "sim:walk-up", "--n", "3", "--rrd", str(rrd), "--out", str(out),
                 "--no-progress"]) == 0
    reports = [json.loads(line) for line in (out / "reports.jsonl").read_text().splitlines()]
    rows, by_entity = Counter(), {}
    for chunk in RrdReader(rrd).stream():
        rows[chunk.entity_path] += chunk.num_rows
        batch = chunk.to_record_batch()
        if "frame" in batch.schema.names:
            for i, frame in enumerate(batch.column("frame").to_pylist()):
                by_entity.setdefault(chunk.entity_path, {})[frame] = {
                    name: batch.column(name)[i].as_py() for name in batch.schema.names
                    if ":" in name}  # the components (Archetype:field), not the times
    for entity in ("/world/camera/image/depth", "/world/camera/image/color",
                   "/world/camera/points", "/world/stairs", "/report"):
        assert rows[entity] == 3, entity
    checked = 0
    for index, report in enumerate(reports):
        assert json.loads(by_entity["/report"][index]["TextDocument:text"][0]) == report
        if report["label"] == "none":
            continue
        camera = by_entity["/world/camera"][index]
        assert camera["Transform3D:translation"][0][2] == pytest.approx(report["camera_height_m"])
        np.testing.assert_allclose(np.reshape(camera["Transform3D:mat3x3"][0], (3, 3)).T,
                                   floor_from_camera_rotation(report["gravity_camera"]),
                                   atol=1e-6)
        strips = by_entity["/world/stairs"][index]["LineStrips3D:strips"]
        np.testing.assert_allclose(strips, report["edges_floor_m"], atol=1e-6)
        checked += 1
    assert checked >= 2


def test_viewer_without_a_display_is_a_clear_error(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", "sim:walk-up", "--n", "1", "--viewer", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "--viewer: no display" in err and len(err.strip().splitlines()) == 1
