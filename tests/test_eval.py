"""Evaluation: metrics on hand-built reports with known scores, the data set reader, the
tables, the benchmark's parts, and ``stairsense eval`` / ``bench`` end to end."""

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from fakes import ConstantDetector

from stairsense.cli import build_parser, main
from stairsense.cli.bench import command_line
from stairsense.errors import InputError
from stairsense.eval import bench, metrics
from stairsense.eval.dataset import find_samples, load_sample, read_truth
from stairsense.eval.tables import markdown_table, metrics_table
from stairsense.io import write_camera, write_depth_npy, write_depth_png
from stairsense.types import CameraIntrinsics, FirstStep, Frame, StairModel, StairReport


def stairs(direction, riser_m, tread_m, width_m, distance_m, heading_deg, num_steps, **report):
    model = StairModel(direction, num_steps=num_steps, riser_height_m=riser_m,
                       tread_depth_m=tread_m, width_m=width_m,
                       first_step=FirstStep(distance_m=distance_m, heading_deg=heading_deg))
    return StairReport(label=direction, method="test", stairs=model, **report)


def none(**report):
    return StairReport(label="none", method="test", **report)


def family(name):
    return {"extra": {"truth": {"family": name}}}


# (predicted, truth): up found (riser +1 cm, tread +2 cm, width +10 cm, distance +10 cm,
# heading +3 deg, steps right); down found (riser -1 cm, tread not measured, width exact,
# distance -30 cm at 3.5 m, heading -5 deg, one step short); a false alarm on a floor.
PAIRS = [
    (stairs("up", 0.18, 0.30, 1.10, 0.9, 3.0, 4, confidence=0.95,
            timing_ms={"total": 10.0, "points": 2.0}),
     stairs("up", 0.17, 0.28, 1.00, 0.8, 0.0, 4, **family("straight"))),
    (stairs("down", 0.15, None, 1.20, 3.2, -5.0, 2, confidence=0.85,
            timing_ms={"total": 20.0, "points": 4.0, "edges": 1.0}),
     stairs("down", 0.16, 0.30, 1.20, 3.5, 0.0, 3, **family("landing"))),
    (stairs("up", 0.20, 0.25, 0.90, 1.0, 0.0, 2, confidence=0.91,
            timing_ms={"total": 30.0, "points": 6.0}),
     none(**family("floor"))),
]


def test_classification_scores():
    c = metrics.classification(PAIRS)
    assert c["frames"] == 3 and c["accuracy"] == pytest.approx(2 / 3)
    assert c["confusion"]["labels"] == ["up", "down", "none"]
    assert c["confusion"]["matrix"] == [[1, 0, 0], [0, 1, 0], [1, 0, 0]]
    assert c["per_label"]["up"] == {"precision": 0.5, "recall": 1.0, "truth_frames": 1,
                                    "predicted_frames": 2}
    assert c["per_label"]["down"]["precision"] == 1.0 and c["per_label"]["down"]["recall"] == 1.0
    assert c["per_label"]["none"]["precision"] is None  # never predicted
    assert c["per_label"]["none"]["recall"] == 0.0
    assert c["false_alarm_rate"] == 1.0
    assert c["stairs_accuracy"] == 1.0  # both truth-stairs frames in the right direction
    # Confidences 0.95 (up, right), 0.85 (down, right), 0.91 (up on a floor: a false alarm).
    assert c["operating_points"] == [
        {"threshold": 0.5, "false_alarm_rate": 1.0, "stairs_recall": 1.0},
        {"threshold": 0.7, "false_alarm_rate": 1.0, "stairs_recall": 1.0},
        {"threshold": 0.9, "false_alarm_rate": 1.0, "stairs_recall": 0.5}]
    assert metrics.operating_points(PAIRS, [0.92])[0] == {
        "threshold": 0.92, "false_alarm_rate": 0.0, "stairs_recall": 0.5}
    flipped = [(none(), PAIRS[0][1]), PAIRS[1], (stairs("up", 0.15, None, 1, 3, 0, 2), PAIRS[1][1])]
    assert metrics.classification(flipped)["stairs_accuracy"] == pytest.approx(1 / 3)
    assert c["by_family"] == {"floor": {"frames": 1, "accuracy": 0.0},
                              "landing": {"frames": 1, "accuracy": 1.0},
                              "straight": {"frames": 1, "accuracy": 1.0}}
    assert list(c["by_distance"]) == ["<1 m", "3-4 m", "none"]
    assert c["by_distance"]["none"] == {"frames": 1, "accuracy": 0.0}


def test_geometry_errors_on_stairs_of_the_right_direction():
    g = metrics.geometry_errors(PAIRS)
    assert g["frames"] == 2
    assert g["riser_height_cm"]["mae"] == pytest.approx(1.0, abs=1e-9)
    assert g["riser_height_cm"]["median"] == pytest.approx(1.0, abs=1e-9)
    assert g["tread_depth_cm"]["frames"] == 1  # the down prediction measured no tread
    assert g["tread_depth_cm"]["mae"] == pytest.approx(2.0)
    assert g["width_cm"]["mae"] == pytest.approx(5.0)
    assert g["first_step_distance_cm"]["mae"] == pytest.approx(20.0)
    assert g["first_step_distance_within_3m_cm"] == pytest.approx(
        {"frames": 1, "mae": 10.0, "median": 10.0})
    assert g["heading_within_3m_deg"] == pytest.approx({"frames": 1, "mae": 3.0, "median": 3.0})
    assert g["heading_deg"]["mae"] == pytest.approx(4.0)
    assert g["heading_deg"]["median"] == pytest.approx(4.0)
    for direction in ("up", "down"):
        assert g["by_direction"][direction]["riser_height_cm"]["frames"] == 1
        assert g["by_direction"][direction]["riser_height_cm"]["mae"] == pytest.approx(1.0)
    assert g["num_steps_exact"] == {"frames": 2, "fraction": 0.5}


def test_uncertainty_coverage_counts_errors_within_the_reported_stds():
    """Riser errors of 1 cm (up) and 1 cm (down) against stds of 2 cm and 0.6 cm: one
    within one std, both within two; tread: one error of 2 cm against 0.5 cm, within
    neither; a report without a std is not scored."""
    def with_stds(report, **stds):
        return replace(report, stairs=replace(report.stairs, **stds))

    (up, up_truth), (down, down_truth), false_alarm = PAIRS
    pairs = [(with_stds(up, riser_height_std_m=0.02, tread_depth_std_m=0.005), up_truth),
             (with_stds(down, riser_height_std_m=0.006), down_truth), false_alarm]
    u = metrics.geometry_errors(pairs)["uncertainty"]
    assert u["riser_height"] == {"frames": 2, "within_one_std": 0.5, "within_two_std": 1.0}
    assert u["tread_depth"] == {"frames": 1, "within_one_std": 0.0, "within_two_std": 0.0}
    assert metrics.geometry_errors(PAIRS)["uncertainty"]["riser_height"] == {
        "frames": 0, "within_one_std": None, "within_two_std": None}


def test_geometry_skips_what_a_classifier_does_not_report():
    classifier = StairReport(label="up", method="test", stairs=StairModel("up"))
    g = metrics.geometry_errors([(classifier, PAIRS[0][1])])
    assert g["frames"] == 1
    assert g["riser_height_cm"] == {"frames": 0, "mae": None, "median": None}
    assert g["num_steps_exact"] == {"frames": 0, "fraction": None}


def test_calibration_bins_and_expected_error():
    cal = metrics.calibration([*PAIRS, (none(), none())])  # no confidence: not scored
    assert cal["frames"] == 3 and len(cal["bins"]) == 10
    assert cal["bins"][8] == pytest.approx({"low": 0.8, "high": 0.9, "frames": 1,
                                            "mean_confidence": 0.85, "accuracy": 1.0})
    assert cal["bins"][9] == pytest.approx({"low": 0.9, "high": 1.0, "frames": 2,
                                            "mean_confidence": 0.93, "accuracy": 0.5})
    assert all(b["frames"] == 0 and b["accuracy"] is None for b in cal["bins"][:8])
    assert cal["expected_calibration_error"] == pytest.approx(1 / 3 * 0.15 + 2 / 3 * 0.43)
    one = metrics.calibration([(none(confidence=1.0), none())])
    assert one["bins"][9]["frames"] == 1 and one["expected_calibration_error"] == 0.0


def test_latency_total_first_then_stages():
    latency = metrics.timing_summary([p.timing_ms for p, _ in PAIRS])
    assert list(latency) == ["total", "points", "edges"]
    assert latency["total"] == {"frames": 3, "median_ms": 20.0,
                                "p95_ms": pytest.approx(29.0)}
    assert latency["points"]["median_ms"] == 4.0
    assert latency["edges"] == {"frames": 1, "median_ms": 1.0, "p95_ms": 1.0}


@pytest.mark.parametrize(("distance_m", "band"), [
    (0.99, "<1 m"), (1.0, "1-2 m"), (2.5, "2-3 m"), (4.99, "4-5 m"), (5.0, ">=5 m"),
    (12.0, ">=5 m")])
def test_distance_bands(distance_m, band):
    assert metrics.distance_band(stairs("up", 0.17, 0.28, 1.0, distance_m, 0.0, 3)) == band


def test_groups_without_their_truth_field():
    assert metrics.distance_band(none()) == "none"
    no_first_step = StairReport(label="up", method="test", stairs=StairModel("up"))
    assert metrics.distance_band(no_first_step) == "unknown"
    assert metrics.scene_family(none()) == "unknown"
    assert metrics.scene_family(PAIRS[0][1]) == "straight"


def test_evaluate_is_strict_json_even_without_frames():
    for pairs in (PAIRS, []):
        scores = metrics.evaluate(pairs)
        assert set(scores) == {"frames", "classification", "geometry", "calibration",
                               "latency_ms"}
        assert json.loads(json.dumps(scores, allow_nan=False)) == scores
    assert metrics.evaluate([])["classification"]["accuracy"] is None


# --- the data set reader -------------------------------------------------------------

CAMERA = CameraIntrinsics(8, 6, 10.0, 10.0, 3.5, 2.5)


def write_sample(folder, stem, label="none", npy=False):
    depth = np.full(CAMERA.shape, 1.5, dtype=np.float32)
    if npy:
        write_depth_npy(folder / f"{stem}.depth.npy", depth)
    else:
        write_depth_png(folder / f"{stem}.depth.png", depth)
    write_camera(folder / f"{stem}.camera.json", CAMERA)
    truth = (none() if label == "none" else stairs(label, 0.17, 0.28, 1.0, 2.0, 0.0, 3))
    (folder / f"{stem}.truth.json").write_text(json.dumps(truth.to_dict()))


def test_dataset_frames_in_sorted_order(tmp_path):
    for stem, label in (("b", "up"), ("c", "none"), ("a", "down")):
        write_sample(tmp_path, stem, label, npy=stem == "b")
    samples = find_samples(tmp_path)
    assert [s.truth_path.name for s in samples] == ["a.truth.json", "b.truth.json",
                                                    "c.truth.json"]
    assert samples[1].depth_path.name == "b.depth.npy"
    assert [s.depth_path.name for s in find_samples(tmp_path, limit=2)] == ["a.depth.png",
                                                                            "b.depth.npy"]
    frame, truth = load_sample(samples[1], 7)
    assert frame.index == 7 and frame.depth_m.shape == CAMERA.shape
    assert truth.label == "up" and read_truth(samples[0].truth_path).label == "down"


def test_dataset_of_the_simulator(sim_dataset):
    samples = find_samples(sim_dataset / "dataset.json")  # the manifest names its folder
    stems = json.loads((sim_dataset / "dataset.json").read_text())["stems"]
    assert [s.depth_path.name for s in samples] == [f"{stem}.depth.png" for stem in stems]
    frame, truth = load_sample(samples[2], 2)
    assert frame.depth_m.shape == (480, 640) and truth.label == "up"
    assert metrics.scene_family(truth) != "unknown"


def test_dataset_errors_name_the_folder_or_file(tmp_path):
    with pytest.raises(InputError, match="no such folder") as err:
        find_samples(tmp_path / "absent")
    assert err.value.path == str(tmp_path / "absent")
    with pytest.raises(InputError, match=r"no \*\.truth\.json files") as err:
        find_samples(tmp_path)
    assert err.value.path == str(tmp_path)
    write_sample(tmp_path, "a")
    (tmp_path / "a.depth.png").unlink()
    with pytest.raises(InputError, match="no depth image or scan beside it") as err:
        find_samples(tmp_path)
    assert err.value.path == str(tmp_path / "a.truth.json")


# --- tables --------------------------------------------------------------------------

def test_markdown_table_pads_and_aligns():
    assert markdown_table(["stage", "ms"], [["total", "12.5"], ["a", "1.0"]]).splitlines() == [
        "| stage |   ms |",
        "|-------|-----:|",
        "| total | 12.5 |",
        "| a     |  1.0 |"]


def test_metrics_table_puts_methods_side_by_side():
    lines = metrics_table({"a": metrics.evaluate(PAIRS),
                           "b": metrics.evaluate(PAIRS[:1])}).splitlines()
    assert [c.strip() for c in lines[0].strip("|").split("|")] == ["metric", "a", "b"]
    cells = {row[0]: row[1:] for row in
             ([c.strip() for c in line.strip("|").split("|")] for line in lines[2:])}
    assert cells["accuracy"] == ["66.7 %", "100.0 %"]
    assert cells["riser height: MAE / median, cm"] == ["1.00 / 1.00", "1.00 / 1.00"]
    assert cells["accuracy: family floor (1 frame)"] == ["0.0 %", "-"]  # b has no floor
    assert cells["latency edges: median / p95, ms"] == ["1.0 / 1.0", "-"]


# --- the benchmark -------------------------------------------------------------------

class AllocatingDetector(ConstantDetector):
    """Allocates 8 MB per frame and counts its calls."""

    def __init__(self):
        self.calls = 0

    def detect(self, frame):
        self.calls += 1
        np.ones(2**20).sum()
        return super().detect(frame)


def frames_of(*sizes):
    return [Frame(depth_m=np.ones((h, w), np.float32),
                  intrinsics=CameraIntrinsics(w, h, 10.0, 10.0, w / 2, h / 2))
            for w, h in sizes]


def test_benchmark_per_resolution():
    detector = AllocatingDetector()
    result = bench.benchmark(detector, frames_of((8, 6), (4, 3), (8, 6)))
    assert list(result["resolutions"]) == ["4x3", "8x6"]  # smallest first
    assert detector.calls == 2 * (1 + 3)  # per resolution: a warm-up, then timed and traced
    group = result["resolutions"]["8x6"]
    assert group["frames"] == 2
    assert list(group["stages_ms"]) == ["total", bench.WALL_STAGE, "fake_stage"]
    assert group["stages_ms"]["total"]["median_ms"] == ConstantDetector.total_ms
    assert group["stages_ms"][bench.WALL_STAGE]["median_ms"] > 0
    assert group["tracemalloc_peak_mb"] >= 8.0
    assert result["peak_rss_mb"] >= result["peak_rss_before_detect_mb"] > 0
    assert result["method"] == ConstantDetector.name


class ClockedDetector(ConstantDetector):
    """Advances a fake clock by 30 ms on every third call from the second on (a busy
    machine), by 1 ms on the others."""

    def __init__(self, clock: list[float]):
        self.clock = clock
        self.calls = 0

    def detect(self, frame):
        self.calls += 1
        self.clock[0] += 0.030 if self.calls % 3 == 2 else 0.001  # the warm-up is call 1
        return super().detect(frame)


def test_benchmark_keeps_each_frames_fastest_of_its_repeats(monkeypatch):
    """Three frames timed three times each after the warm-up, on a fake clock: one run in
    three takes 30 ms, the fastest of each frame 1 ms; timed once, a frame takes 30 ms."""
    clock = [0.0]
    monkeypatch.setattr(bench.time, "perf_counter", lambda: clock[0])
    detector = ClockedDetector(clock)
    timings = bench.time_detector(detector, frames_of((4, 3), (4, 3), (4, 3)), repeats=3)
    assert detector.calls == 1 + 3 * 3
    assert [t[bench.WALL_STAGE] for t in timings] == pytest.approx([1.0, 1.0, 1.0])
    assert all(t["total"] == ConstantDetector.total_ms for t in timings)
    once = bench.time_detector(ClockedDetector(clock), frames_of((4, 3), (4, 3), (4, 3)))
    assert [t[bench.WALL_STAGE] for t in once] == pytest.approx([30.0, 1.0, 1.0])


def test_single_thread_environment():
    assert bench.is_single_threaded(bench.SINGLE_THREAD_ENV)
    assert not bench.is_single_threaded({**bench.SINGLE_THREAD_ENV, "OMP_NUM_THREADS": "4"})


def test_bench_command_line_reproduces_the_arguments(tmp_path):
    argv = ["bench", "--data", str(tmp_path), "--method", "x", "--n", "5", "--seed", "3",
            "--repeats", "4", "--json", str(tmp_path / "b.json")]
    for extra in ([], ["--model", str(tmp_path / "m.onnx")]):
        args = build_parser("bench").parse_args(argv + extra)
        assert build_parser("bench").parse_args(["bench", *command_line(args)]) == args


def test_simulator_failure_is_one_line():
    with pytest.raises(RuntimeError, match="stairsense sim failed: .*invalid choice"):
        bench.simulate("unused", 1, 0, "no-such-camera")


def test_bench_process_imports_no_simulator():
    code = ("import sys; from stairsense.cli import build_parser; build_parser('bench'); "
            "import stairsense.eval.bench; "
            "print(any(m.startswith(('open3d', 'numba', 'stairsense.sim')) for m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    assert result.stdout.strip() == "False"


# --- the commands end to end ---------------------------------------------------------

def table_cells(text: str) -> dict[str, list[str]]:
    """Row name -> cells of the pipe-table rows in ``text`` (the first row of each name)."""
    rows = {}
    for line in text.splitlines():
        if line.startswith("| "):
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows.setdefault(cells[0], cells[1:])
    return rows


def test_eval_prints_methods_side_by_side(sim_dataset, fake_methods, tmp_path, capsys,
                                          validator):
    up, nothing = fake_methods
    out = tmp_path / "metrics.json"
    assert main(["eval", "--data", sim_dataset, "--methods", f"{up},{nothing}",
                 "--json", out, "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert text.startswith(f"evaluation of 4 frames from {sim_dataset}")
    cells = table_cells(text)
    assert cells["metric"] == [up, nothing]
    # truth: none, none, up, down
    assert cells["accuracy"] == ["25.0 %", "50.0 %"]
    assert cells["false-alarm rate (truth none)"] == ["100.0 %", "0.0 %"]
    assert cells["truth none"] == ["2", "0", "0"]  # the confusion of fake-up comes first
    scores = json.loads(out.read_text())
    assert scores["frames"] == 4 and list(scores["methods"]) == [up, nothing]
    assert scores["methods"][up]["classification"]["accuracy"] == 0.25
    assert scores["methods"][up]["geometry"]["frames"] == 1
    assert scores["methods"][nothing]["latency_ms"]["total"]["median_ms"] == 2.0
    # Frame by frame: one SPEC report per truth file, in its order.
    assert scores["truth_files"] == [s.truth_path.name for s in find_samples(sim_dataset)]
    assert [r["label"] for r in scores["reports"][up]] == ["up"] * 4
    assert [r["label"] for r in scores["reports"][nothing]] == ["none"] * 4
    assert scores["reports"][up][0]["method"] == up
    for report in scores["reports"][up] + scores["reports"][nothing]:
        validator.validate(report)


def test_eval_limit(sim_dataset, fake_methods, capsys):
    assert main(["eval", "--data", sim_dataset, "--method", fake_methods[0],
                 "--limit", "2"]) == 0
    text = capsys.readouterr().out
    assert table_cells(text)["frames"] == ["2"] and table_cells(text)["accuracy"] == ["0.0 %"]


def test_bench_on_a_data_set(sim_dataset, fake_methods, monkeypatch, tmp_path, capsys):
    for name, value in bench.SINGLE_THREAD_ENV.items():  # else it reruns in a subprocess
        monkeypatch.setenv(name, value)
    out = tmp_path / "bench.json"
    assert main(["bench", "--data", sim_dataset, "--method", fake_methods[0], "--n", "3",
                 "--json", out]) == 0
    text = capsys.readouterr().out
    cells = table_cells(text)
    assert cells["stage"][:2] == ["640x480 (3 frames) median ms", "640x480 p95 ms"]
    assert cells["total"] == ["2.00", "2.00"] and cells["fake_stage"] == ["1.50", "1.50"]
    assert "peak RSS of the process: " in text
    result = json.loads(out.read_text())
    assert list(result["resolutions"]) == ["640x480"] and result["peak_rss_mb"] > 0
    assert result["data"] == str(sim_dataset) and result["simulated"] is None


def test_bench_simulates_both_resolutions(fake_methods, monkeypatch, capsys):
    for name, value in bench.SINGLE_THREAD_ENV.items():
        monkeypatch.setenv(name, value)
    assert main(["bench", "--method", fake_methods[0], "--n", "1", "--seed", "2"]) == 0
    header = table_cells(capsys.readouterr().out)["stage"]
    assert header == ["640x480 (1 frame) median ms", "640x480 p95 ms",
                      "848x480 (1 frame) median ms", "848x480 p95 ms"]


def test_bench_reruns_itself_single_threaded(sim_dataset, monkeypatch, capfd):
    pytest.importorskip("stairsense.methods.geometric")  # the child knows no test doubles
    monkeypatch.setenv("OMP_NUM_THREADS", "4")
    assert main(["bench", "--data", sim_dataset, "--n", "1"]) == 0
    out = capfd.readouterr().out  # printed by the child process
    assert out.startswith("method geometric, one thread")
    assert table_cells(out)["stage"][0] == "640x480 (1 frame) median ms"
