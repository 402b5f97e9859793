"""Keeping C libraries' own stderr chatter out of the one-line error messages."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile


@contextlib.contextmanager
def native_stderr_captured():
    """Collect everything written to file descriptor 2 while the block runs.

    libpng and libjpeg (inside OpenCV) print messages such as ``libpng error: PNG input
    buffer is incomplete`` straight to fd 2 before the reader raises its own
    :class:`~stairsense.errors.InputError`. Yields a list that receives the captured text
    when the block ends; the caller drops it when it reports the error itself and replays it
    otherwise. Without a usable fd 2 nothing is captured.
    """
    captured: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        yield captured
        return
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield captured
        finally:
            with contextlib.suppress(OSError, ValueError):
                sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            captured.append(sink.read().decode("utf-8", errors="replace"))
