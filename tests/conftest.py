"""Fixtures shared across the test folders."""

from __future__ import annotations

import os
import pty
import select
import subprocess
from collections.abc import Callable, Sequence

import pytest


def read_terminal(
    cmd: Sequence[str], timeout: float = 120, **popen_kwargs
) -> tuple[str, subprocess.Popen]:
    """Run ``cmd`` with its stderr on a pseudo-terminal (so it believes it writes to a
    screen); return everything written there and the finished-writing process."""
    master, slave = pty.openpty()
    proc = subprocess.Popen(list(cmd), stderr=slave, **popen_kwargs)
    os.close(slave)
    chunks = []
    while True:
        ready, _, _ = select.select([master], [], [], timeout)
        if not ready:
            break
        try:
            data = os.read(master, 4096)
        except OSError:  # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return b"".join(chunks).decode(), proc


@pytest.fixture
def on_terminal() -> Callable[..., tuple[str, subprocess.Popen]]:
    """:func:`read_terminal` as a fixture."""
    return read_terminal
