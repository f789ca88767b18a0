"""Output paths checked before any work starts, so that no walk is lost to a file that cannot be written: the folder
must exist and take a file, the path must not be a folder or anything but a regular file, and the extension must
be the one the file will really have."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from hexgait.errors import HexgaitError

FIGURE = (".png", ".pdf", ".svg")
RECORDING = (".npz",)
VIDEO = (".mp4",)


def output_file(text: str, option: str, suffixes: Sequence[str] | None = None) -> Path:
    """The path of a file the command will write for ``option``; refused now if it cannot be written there, or if
    its extension is not one of ``suffixes`` (the writer would add or require one)."""
    path = Path(text)
    if not text.strip():
        raise HexgaitError(f"{option} {text!r}: give a file name")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise HexgaitError(
            f"{option} {text}: the file needs the extension {' or '.join(suffixes)}"
            + (f", not {path.suffix!r}" if path.suffix else "")
        )
    if path.is_dir():
        raise HexgaitError(f"{option} {text}: is a directory; give a file name in it")
    if path.exists() and not path.is_file():
        raise HexgaitError(f"{option} {text}: is not a regular file (a device or a pipe); give a file name")
    _writable_folder(path.parent, option, text)
    return path


def output_folder(text: str, option: str) -> Path:
    """A folder the command will create (with its parents) and write into; refused now if that cannot happen."""
    path = Path(text)
    if not text.strip():
        raise HexgaitError(f"{option} {text!r}: give a folder name")
    if path.exists() and not path.is_dir():
        raise HexgaitError(f"{option} {text}: is a file, not a folder")
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise HexgaitError(f"{option} {text}: {existing} is a file, so no folder can be made under it")
    _writable_folder(existing, option, text)
    return path


def _writable_folder(folder: Path, option: str, text: str) -> None:
    """The folder exists and takes a new file (a read-only or full file system does not)."""
    folder = folder if str(folder) else Path(".")
    if not folder.exists():
        missing = folder
        while not missing.parent.exists():
            missing = missing.parent
        kind = "is a file, not a folder" if missing.parent.is_file() else "does not exist"
        raise HexgaitError(f"{option} {text}: the folder {missing} {kind}; create it first")
    if not folder.is_dir():
        raise HexgaitError(f"{option} {text}: {folder} is a file, not a folder")
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".hexgait-probe-") as probe:
            probe.write(b"\0" * 4096)
            probe.flush()
            os.fsync(probe.fileno())
    except OSError as exc:
        raise HexgaitError(f"{option} {text}: cannot write in {folder}: {exc.strerror}") from None
