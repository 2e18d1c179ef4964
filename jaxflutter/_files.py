"""Writing files so that a killed process never leaves a half-written one."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO


def write_atomically(target: str | os.PathLike, write: Callable[[BinaryIO], object]) -> None:
    """``write(f)`` into a file beside ``target``, then rename it onto ``target``.

    The rename is atomic on one file system, so readers see the old file, no
    file, or the whole new one. Raises ``OSError`` as ``open`` does.
    """
    target = Path(target)
    partial = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    with open(partial, "wb") as f:
        write(f)
    os.replace(partial, target)
