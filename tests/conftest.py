"""Fixtures shared by the test modules."""

import json
from pathlib import Path

import pytest
from fakes import ConstantDetector, ConstantNoneDetector

SHARED_DIR = Path(__file__).resolve().parents[2] / "shared"


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The project's shared/ folder beside the repository (real recordings, spec)."""
    if not SHARED_DIR.is_dir():
        pytest.skip(f"shared data folder {SHARED_DIR} is absent")
    return SHARED_DIR


@pytest.fixture(scope="session")
def validator(shared_dir):
    """A validator of SPEC reports (``stair_report.schema.json``)."""
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((shared_dir / "spec" / "stair_report.schema.json").read_text())
    return jsonschema.Draft202012Validator(schema)


@pytest.fixture
def fake_methods(monkeypatch) -> tuple[str, str]:
    """Registers the test doubles ``fake-up`` and ``fake-none`` as methods; their names."""
    from stairsense.methods import METHODS

    for cls in (ConstantDetector, ConstantNoneDetector):
        monkeypatch.setitem(METHODS, cls.name, cls)
    return ConstantDetector.name, ConstantNoneDetector.name


@pytest.fixture(scope="session")
def sim_dataset(tmp_path_factory) -> Path:
    """4 simulated 640x480 frames (seed 4: truth none, none, up, down) with their truth."""
    from stairsense.sim.dataset import write_dataset

    out = tmp_path_factory.mktemp("eval") / "set"
    write_dataset(out, 4, seed=4, preset="mixed", camera="d435-640x480", progress=False)
    return out
