"""Importing the libraries of the optional extras, with an error that says what to install."""

from __future__ import annotations

import importlib
from types import ModuleType


def require(module: str, purpose: str, extra: str, hint: str = "") -> ModuleType:
    """``import module``, or ImportError (the CLI prints it as one line, exit 1): ``purpose``
    needs it, install ``stairsense[extra]`` (and ``hint``)."""
    try:
        return importlib.import_module(module)
    except ImportError as err:
        raise ImportError(f"{purpose} needs {module.split('.')[0]}: pip install "
                          f"'stairsense[{extra}]'{hint} ({err})") from None
