"""Errors that name a user's mistake (a bad file, a bad argument).

The CLI prints them as one line on stderr and exits with code 2; anything else is a bug.
"""

from __future__ import annotations

from pathlib import Path


class InputError(ValueError):
    """Bad user input: a missing or malformed file, an impossible parameter.

    ``str(err)`` is a single line that names the file (when there is one) and the problem.
    """

    def __init__(self, problem: str, path: str | Path | None = None):
        self.path = None if path is None else str(path)
        self.problem = " ".join(str(problem).split())
        super().__init__(self.problem if self.path is None else f"{self.path}: {self.problem}")
