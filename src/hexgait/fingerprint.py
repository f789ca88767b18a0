"""The source fingerprint: a hash that changes whenever the code that produces hexgait's numbers changes.

``__version__`` names a release and stays the same across commits, so it cannot tell a stored result computed by
older physics or metrics code from a current one. The fingerprint hashes every Python source file and data file of
the installed package (the shipped robot descriptions included) and the versions of the numerical libraries the
numbers depend on (MuJoCo, NumPy). A results row records it; a row with another fingerprint is never reused.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

_PACKAGE = Path(__file__).parent
_SOURCE_SUFFIXES = (".py", ".toml")
_NUMERICAL_LIBRARIES = ("mujoco", "numpy")


@lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """16 hex digits of SHA-256 over the package's sources and the numerical libraries' versions."""
    digest = hashlib.sha256()
    files = sorted(p for p in _PACKAGE.rglob("*") if p.suffix in _SOURCE_SUFFIXES and "__pycache__" not in p.parts)
    for path in files:
        digest.update(path.relative_to(_PACKAGE).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    for library in _NUMERICAL_LIBRARIES:
        try:
            digest.update(f"{library}=={version(library)}\0".encode())
        except PackageNotFoundError:
            digest.update(f"{library} missing\0".encode())
    return digest.hexdigest()[:16]
