"""The README stays true to the code: quick start, CI, simulator presets and cameras."""

import re
from pathlib import Path

from stairsense.sim.generate import CAMERA_PRESETS, PRESETS
from stairsense.sim.truth import LABEL_LEGEND

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _section(title: str) -> str:
    match = re.search(rf"^#+ {re.escape(title)}\n(.*?)(?=^#+ )", README, re.DOTALL | re.MULTILINE)
    assert match, f"README lacks the section {title!r}"
    return match.group(1)


def _table_rows(text: str) -> list[list[str]]:
    """The body rows of every Markdown table in ``text`` (headers and rulers left out)."""
    lines = [line.strip() for line in text.splitlines()]
    rows = []
    for i, line in enumerate(lines):
        ruler = set(line) <= set("|-: ")
        header = i + 1 < len(lines) and lines[i + 1].startswith("|---")
        if line.startswith("|") and not ruler and not header:
            rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def test_quick_start_is_the_two_dev_sh_commands():
    blocks = re.findall(r"```sh\n(.*?)```", _section("Quick start"), re.DOTALL)
    assert blocks[0].split("\n")[:-1] == ["./dev.sh demo", "./dev.sh test"]


def test_ci_runs_the_readme_test_command():
    commands = [line for line in (ROOT / ".ci/run").read_text().splitlines()
                if line and not line.startswith("#")]
    assert commands[-1] == "./dev.sh test"
    assert all(c.startswith(("set ", "cd ")) for c in commands[:-1])


def test_presets_table_matches_the_code():
    rows = _table_rows(_section("Presets"))
    presets = {r[0].strip("`"): r[1] for r in rows if r[0].startswith("`") and len(r) == 2}
    assert presets == {name: p.description for name, p in PRESETS.items()}
    cameras = {r[0].strip("`"): r for r in rows if len(r) == 4}
    assert set(cameras) == set(CAMERA_PRESETS)
    for name, row in cameras.items():
        camera = CAMERA_PRESETS[name]
        assert row[1] == f"{camera.width} x {camera.height}"
        assert row[2] == f"{camera.fx:.1f}" and camera.fx == camera.fy
        assert row[3] == f"{camera.cx}, {camera.cy}"


def test_label_legend_matches_the_code():
    rows = dict(r[:2] for r in _table_rows(_section("Files per frame")) if r[0][:1].isdigit())
    for value, name in LABEL_LEGEND.items():
        if value.isdigit():
            assert name in rows[value], (value, name)
    assert "100 + k (101..170)" in rows and "180 + k (181..250)" in rows
    assert {"101..170", "181..250"} <= set(LABEL_LEGEND)
