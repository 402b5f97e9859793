"""``stairsense run``: sources (folder, list, file, sim:PRESET), the JSONL and summary
sinks, and what a bad input or Ctrl-C leaves behind."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from stairsense.cli import main
from stairsense.cli.run import sigint_deferred
from stairsense.io.sources import FileSource, is_frame_file, open_source


def run(capsys, *argv):
    code = main(["run", *map(str, argv), "--no-progress"])
    out, err = capsys.readouterr()
    return code, [json.loads(line) for line in out.splitlines()], err


def test_folder_source_matches_detect(sim_dataset, capsys, validator):
    code, reports, err = run(capsys, sim_dataset)
    assert code == 0
    depths = sorted(str(p) for p in sim_dataset.glob("*.depth.png"))
    assert main(["detect", *depths]) == 0
    detected = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["frame"] for r in reports] == list(range(len(depths)))
    assert [r["source"] for r in reports] == depths
    for report, same in zip(reports, detected):
        validator.validate(report)
        assert {k: v for k, v in report.items() if k != "timing_ms"} == \
            {k: v for k, v in same.items() if k != "timing_ms"}
    assert f"{len(depths)} frames" in err and "| frames up" in err


def test_folder_takes_depth_images_not_colour_or_labels(sim_dataset):
    names = [p.name for p in sim_dataset.iterdir() if is_frame_file(p)]
    assert names and all(n.endswith(".depth.png") for n in names)
    source = FileSource.from_folder(sim_dataset)
    assert source.frames_total == len(names)


def test_sim_source_and_out_folder(tmp_path, capsys):
    out = tmp_path / "run"
    code, reports, err = run(capsys, "sim:walk-down", "--n", 4, "--method", "hough-profile",
                             "--out", out)
    assert code == 0 and reports == []  # the reports went to the file
    lines = (out / "reports.jsonl").read_text().splitlines()
    assert [json.loads(line)["frame"] for line in lines] == [0, 1, 2, 3]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 4 and summary["method"] == "hough-profile"
    assert summary["source"] == "sim:walk-down (seed 0)" and not summary["interrupted"]
    assert sum(summary["labels"].values()) == 4
    assert "reports.jsonl" in err


def test_list_source_stops_at_a_bad_file_and_keeps_the_reports(tmp_path, sim_dataset, capsys):
    good = min(sim_dataset.glob("*.depth.png"))
    listing = tmp_path / "inputs.txt"
    listing.write_text(f"{good}\n{tmp_path / 'missing.depth.png'}\n")
    code, reports, err = run(capsys, listing)
    assert code == 2 and len(reports) == 1 and reports[0]["source"] == str(good)
    assert "missing.depth.png: cannot read file (no such file)" in err
    assert "1 frames" in err  # the summary of what was done


@pytest.mark.parametrize("source, message", [
    ("sim:nosuch", "unknown simulator preset 'nosuch'"),
    ("/nonexistent/folder", "no such file or folder"),
])
def test_bad_sources(source, message, capsys):
    code, reports, err = run(capsys, source)
    assert code == 2 and reports == []
    assert message in err and len(err.strip().splitlines()) == 1


def test_empty_folder_is_refused(tmp_path, capsys):
    code, _, err = run(capsys, tmp_path)
    assert code == 2 and "holds no depth images" in err


def test_open_source_kinds(sim_dataset):
    one = min(sim_dataset.glob("*.depth.png"))
    assert open_source(str(one)).frames_total == 1
    assert open_source("sim:mixed", n=3).frames_total == 3


def test_ctrl_c_stops_cleanly(tmp_path):
    """SIGINT during a long run: exit 130, every report line whole, the summary written."""
    out = tmp_path / "run"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    # A shell's background job starts with SIGINT ignored, which a child inherits (and
    # Python then installs no KeyboardInterrupt handler); a handled SIGINT is reset to the
    # default across exec, so the child gets Python's handler whoever runs the tests.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        process = subprocess.Popen([sys.executable, "-m", "stairsense", "run", "sim:walk-up",
                                    "--n", "500", "--out", str(out), "--no-progress"],
                                   stderr=subprocess.PIPE, text=True, env=env)
    finally:
        signal.signal(signal.SIGINT, previous)
    reports = out / "reports.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (reports.exists() and
                                               reports.read_text().count("\n") >= 2):
        time.sleep(0.1)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    lines = reports.read_text().splitlines()
    assert len(lines) >= 2 and all(json.loads(line)["method"] == "geometric" for line in lines)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] and summary["frames"] == len(lines)
    assert "(interrupted)" in err


def test_ctrl_c_is_held_back_until_every_sink_has_the_frame():
    """A SIGINT while a frame goes to the sinks is raised only once the block is done (it
    had come between the reports file and the summary, which then counted one frame
    less than the file held)."""
    done = []
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt), sigint_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # a signal not held back has arrived by now
            done.append("every sink")
    finally:
        signal.signal(signal.SIGINT, previous)
    assert done == ["every sink"]


def test_overlay_video_and_pictures(tmp_path, capsys):
    import cv2

    video, pictures = tmp_path / "run.mp4", tmp_path / "pictures"
    for target in (video, pictures):
        code, reports, _ = run(capsys, "sim:walk-up", "--n", 4, "--overlay", target)
        assert code == 0 and len(reports) == 4
    capture = cv2.VideoCapture(str(video))
    count = 0
    while capture.read()[0]:
        count += 1
    assert count == 4
    assert sorted(p.name for p in pictures.iterdir()) == [f"{i:06d}.png" for i in range(4)]
    assert cv2.imread(str(pictures / "000000.png")).shape[2] == 3


def test_drawn_edges_lie_on_the_stairs():
    """The geometric reports' step edges, projected back into the image, run along the
    foot of the simulator's true risers, within 12 px (first steps within 3 m, where the detector's
    heading and distance targets apply; closed risers, so that the riser is there to see)."""
    from stairsense.io.sinks import stair_edges_px
    from stairsense.methods import get_detector
    from stairsense.sim.generate import iter_frames
    from stairsense.sim.truth import LABEL_RISER_BASE

    detector, checked = get_detector("geometric"), 0
    for sim in iter_frames(3, 50, "up"):
        report = detector.detect(sim.frame)
        if (report.label != "up" or report.stairs.num_steps < 3
                or report.stairs.first_step.distance_m > 3.0
                or not sim.truth.extra["truth"]["build"]["closed_risers"]):
            continue
        (p, q), *_ = stair_edges_px(sim.frame, report)
        for t in np.linspace(0.2, 0.8, 5):  # points along the first edge, off its ends
            u, v = np.rint(p + t * (q - p)).astype(int)
            window = sim.labels[max(v - 12, 0):v + 13, max(u - 12, 0):u + 13]
            assert np.any(window >= LABEL_RISER_BASE + 1), (sim.frame.index, u, v)
        checked += 1
    assert checked >= 6


def test_demo_writes_reports_and_overlays(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--n", "3", "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "| walk-up " in printed and "| walk-down " in printed
    assert "| zhao_0001.depth.png " in printed and "ATTRIBUTION.md" in printed
    for part in ("walk-up", "walk-down"):
        lines = (out / f"{part}.jsonl").read_text().splitlines()
        assert [json.loads(line)["frame"] for line in lines] == [0, 1, 2]
        assert (out / f"{part}.mp4").stat().st_size > 0
        assert (out / f"{part}.mcap").stat().st_size > 0
    real = [json.loads(line) for line in (out / "real.jsonl").read_text().splitlines()]
    assert [r["label"] for r in real] == ["up", "up", "none"]  # Zhao's stairs; PCL's office
    assert len(list((out / "real").glob("*.png"))) == 3


def test_live_sources_print_a_status_line(monkeypatch, capsys):
    """A source of unknown length (a live camera) reports its progress on stderr."""
    from stairsense.cli import run as run_command
    from stairsense.io.sinks import SummarySink
    from stairsense.methods import get_detector
    from stairsense.sim.generate import iter_frames

    monkeypatch.setattr(run_command, "STATUS_EVERY_S", 0.0)
    frames = (sim.frame for sim in iter_frames(0, 3, "walk-up"))
    interrupted, _ = run_command.process(get_detector("geometric"), frames, [SummarySink()],
                                         None, "live", progress=False)
    err = capsys.readouterr().err
    assert not interrupted
    assert [line.split(",")[0] for line in err.splitlines() if "frames/s" in line] == [
        "live: 1 frames", "live: 2 frames", "live: 3 frames"]
    assert "latest stairs up at" in err or "latest no stairs" in err


def test_demo_with_a_classifying_method(tmp_path, capsys):
    """A method that gives only the direction: the table shows "-" for what it lacks."""
    assert main(["demo", "--method", "pointnet", "--out", str(tmp_path / "demo"), "--n", "2",
                 "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "pointnet: real sample frames" in printed and "None" not in printed


def test_report_caption_says_what_a_user_hears():
    """Captions (overlay, MCAP, Rerun) name the label, the steps (one step singular), the
    distance and the riser only where the report has one."""
    from stairsense.io.sinks import report_caption
    from stairsense.types import FirstStep, StairModel, StairReport

    drop = StairReport(label="down", method="geometric", confidence=0.81,
                       stairs=StairModel(direction="down", num_steps=1,
                                         first_step=FirstStep(3.95, 2.0)))
    flight = StairReport(label="up", method="geometric", confidence=0.93,
                         stairs=StairModel(direction="up", num_steps=6, riser_height_m=0.17,
                                           first_step=FirstStep(2.1, -7.5)))
    assert report_caption(drop) == "stairs down, 1 step, 3.95 m (0.81)"
    assert report_caption(flight) == "stairs up, 6 steps, 2.10 m, riser 17.0 cm (0.93)"
    assert report_caption(StairReport(label="none", method="geometric")) == "no stairs"
