"""``stairsense detect`` end to end, and the one-line errors of detect, eval and bench."""

import json
import shutil

import pytest

from stairsense.cli import main
from stairsense.eval.bench import SINGLE_THREAD_ENV
from stairsense.geometry import depth_to_points
from stairsense.io import PointCloud, load_frame, write_point_cloud


def depth_paths(sim_dataset):
    return sorted(sim_dataset.glob("*.depth.png"))


def detect(capsys, *argv):
    """Run ``stairsense detect ARGV``: exit code, report dicts, stderr lines."""
    code = main(["detect", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, [json.loads(line) for line in out.splitlines()], err.splitlines()


def test_reports_in_input_order(sim_dataset, fake_methods, validator, capsys):
    paths = depth_paths(sim_dataset)[::-1]
    code, reports, err = detect(capsys, "--method", fake_methods[0], *paths)
    assert code == 0 and err == []
    assert [r["source"] for r in reports] == [str(p) for p in paths]
    assert [r["frame"] for r in reports] == list(range(len(paths)))
    for report in reports:
        validator.validate(report)
        assert report["method"] == fake_methods[0] and report["timing_ms"]["total"] == 2.0


def test_list_file(sim_dataset, fake_methods, tmp_path, capsys):
    first, second, third = depth_paths(sim_dataset)[:3]
    # A depth image without its camera beside it: the list line names the camera.
    lonely = tmp_path / "inputs" / "lonely.depth.png"
    lonely.parent.mkdir()
    shutil.copy(second, lonely)
    camera = second.with_name(second.name.replace(".depth.png", ".camera.json"))
    listing = tmp_path / "inputs" / "frames.txt"
    listing.write_text(f"# frames to detect\n\n{third}\n"
                       f"lonely.depth.png   {camera}  # relative to the list\n"
                       f"'{first}'\n")
    code, reports, err = detect(capsys, "--method", fake_methods[1], first, "--list", listing)
    assert code == 0 and err == []
    assert [r["source"] for r in reports] == [str(first), str(third), str(lonely), str(first)]
    assert all(r["label"] == "none" and r["stairs"] is None for r in reports)


def test_explicit_camera(sim_dataset, fake_methods, tmp_path, capsys):
    depth = depth_paths(sim_dataset)[0]
    shutil.copy(depth, tmp_path / "d.png")
    shutil.copy(depth.with_name(depth.name.replace(".depth.png", ".camera.json")),
                tmp_path / "rig.json")
    code, reports, _ = detect(capsys, "--method", fake_methods[0], "--camera",
                              tmp_path / "rig.json", tmp_path / "d.png")
    assert code == 0 and [r["source"] for r in reports] == [str(tmp_path / "d.png")]


def test_point_clouds(sim_dataset, fake_methods, tmp_path, capsys):
    frame = load_frame(depth_paths(sim_dataset)[0])
    points = depth_to_points(frame.depth_m, frame.intrinsics)[::4, ::4]  # still a pinhole
    write_point_cloud(tmp_path / "organized.ply", PointCloud(points.reshape(-1, 3), None,
                                                             points.shape[:2]))
    write_point_cloud(tmp_path / "points.pcd", PointCloud(points[::10, ::10].reshape(-1, 3)))
    code, reports, _ = detect(capsys, "--method", fake_methods[0], tmp_path / "organized.ply",
                              tmp_path / "points.pcd")
    assert code == 0
    assert [r["source"] for r in reports] == [str(tmp_path / "organized.ply"),
                                              str(tmp_path / "points.pcd")]


def test_geometric_method_reports_follow_the_schema(sim_dataset, validator, capsys):
    pytest.importorskip("stairsense.methods.geometric")
    code, reports, _ = detect(capsys, *depth_paths(sim_dataset)[2:])
    assert code == 0 and len(reports) == 2
    for report in reports:
        validator.validate(report)
        assert report["method"] == "geometric" and report["timing_ms"]["total"] > 0


def test_stops_at_the_first_bad_input(sim_dataset, fake_methods, tmp_path, capsys):
    good = depth_paths(sim_dataset)[0]
    code, reports, err = detect(capsys, "--method", fake_methods[0], good,
                                tmp_path / "absent.depth.png", good)
    assert code == 2 and len(reports) == 1
    assert len(err) == 1 and str(tmp_path / "absent.depth.png") in err[0]


def _camera_beside_missing(tmp, sim_dataset):
    shutil.copy(depth_paths(sim_dataset)[0], tmp / "nocam.depth.png")
    return ["detect", tmp / "nocam.depth.png"]


def _list_with(text):
    def make(tmp, sim_dataset):
        (tmp / "frames.txt").write_text(f"{depth_paths(sim_dataset)[0]}\n{text}\n")
        return ["detect", "--list", tmp / "frames.txt"]
    return make


def _folder_without_truth(tmp, sim_dataset):
    shutil.copy(depth_paths(sim_dataset)[0], tmp / "a.depth.png")
    return ["eval", "--data", tmp, "--method", "fake-up"]


BAD_INPUTS = {
    # name: (argv, given a tmp folder and the data set; what the one stderr line holds)
    "missing depth": (lambda tmp, ds: ["detect", tmp / "gone.depth.png"],
                      ["gone.depth.png", "no such file"]),
    "missing camera": (_camera_beside_missing, ["nocam.depth.png", "camera"]),
    "missing --camera file": (lambda tmp, ds: ["detect", "--camera", tmp / "rig.json",
                                               depth_paths(ds)[0]], ["rig.json"]),
    "list line of three fields": (_list_with("a.png b.json c"), ["frames.txt", "line 2"]),
    "list line unquoted": (_list_with("'a.png"), ["frames.txt", "line 2", "quotation"]),
    "missing list": (lambda tmp, ds: ["detect", "--list", tmp / "none.txt"], ["none.txt"]),
    "no inputs": (lambda tmp, ds: ["detect"], ["no inputs"]),
    "detect unknown method": (lambda tmp, ds: ["detect", "--method", "magic",
                                               depth_paths(ds)[0]],
                              ["magic", "fake-up", "geometric"]),
    "eval missing folder": (lambda tmp, ds: ["eval", "--data", tmp / "gone"], ["gone"]),
    "eval folder without truth": (_folder_without_truth, ["truth.json", "{tmp}"]),
    "eval unknown method": (lambda tmp, ds: ["eval", "--data", ds, "--methods", "fake-up,magic"],
                            ["magic", "choose from"]),
    "eval empty method name": (lambda tmp, ds: ["eval", "--data", ds, "--methods", "a,,b"],
                               ["--method"]),
    "eval method twice": (lambda tmp, ds: ["eval", "--data", ds, "--methods", "a,a"],
                          ["twice"]),
    "eval limit zero": (lambda tmp, ds: ["eval", "--data", ds, "--limit", "0"], ["--limit"]),
    "bench missing folder": (lambda tmp, ds: ["bench", "--data", tmp / "gone", "--method",
                                              "fake-up"], ["gone"]),
    "bench unknown method": (lambda tmp, ds: ["bench", "--data", ds, "--method", "magic"],
                             ["magic"]),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_is_one_line_and_exit_2(case, sim_dataset, fake_methods, tmp_path,
                                          monkeypatch, capsys):
    for name, value in SINGLE_THREAD_ENV.items():  # bench runs here, not in a subprocess
        monkeypatch.setenv(name, value)
    monkeypatch.delenv("STAIRSENSE_TRACEBACK", raising=False)
    make_argv, named = BAD_INPUTS[case]
    code = main([str(a) for a in make_argv(tmp_path, sim_dataset)])
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    assert out == ""
    assert len(err.splitlines()) == 1, err
    for text in named:
        assert text.format(tmp=tmp_path) in err, (text, err)
