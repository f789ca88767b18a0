"""The source fingerprint: a hash that changes whenever the code that produces hexgait's numbers changes.

``__version__`` names a release and stays the same across commits, so it cannot tell a stored result computed by
older physics or metrics code from a current one. The fingerprint hashes every Python source file and data file of
the installed package (the shipped robot descriptions included), the versions of the numerical libraries the
numbers depend on (MuJoCo, NumPy) and the vector instructions NumPy dispatches to on this CPU: its AVX-512 and
AVX2 paths round some of its loops differently in the last bit (1e-13 W on a flat walk, measured), which
rough ground's chaos grows into other walks. A results row records it; a row with another fingerprint is never
reused.
"""

from __future__ import annotations

import hashlib
import importlib
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

_PACKAGE = Path(__file__).parent
_SOURCE_SUFFIXES = (".py", ".toml")
_NUMERICAL_LIBRARIES = {"mujoco": "MuJoCo", "numpy": "NumPy"}  # distribution: its name in words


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
        installed = _library_version(library)
        digest.update((f"{library} missing\0" if installed is None else f"{library}=={installed}\0").encode())
    digest.update(f"numpy SIMD {' '.join(numpy_simd())}\0".encode())
    return digest.hexdigest()[:16]


def numpy_simd() -> list[str]:
    """The CPU features NumPy dispatches its vector loops to on this machine (beyond its baseline), e.g.
    ``['X86_V3', 'X86_V4', 'AVX512_ICL']``; what ``NPY_DISABLE_CPU_FEATURES`` switched off is not among them."""
    umath = importlib.import_module("numpy._core._multiarray_umath")  # where numpy.show_runtime() reads them
    enabled: dict[str, bool] = umath.__cpu_features__
    return [str(feature) for feature in umath.__cpu_dispatch__ if enabled.get(feature)]


def platform_text() -> str:
    """The numerical libraries and NumPy's vector paths, in words: what a reader needs to get the same bits."""
    versions = [f"{name} {_library_version(library) or 'missing'}" for library, name in _NUMERICAL_LIBRARIES.items()]
    return f"{', '.join(versions)} with SIMD {', '.join(numpy_simd()) or 'baseline only'}"


def _library_version(library: str) -> str | None:
    """The installed version of a distribution; None where it is not installed."""
    try:
        return version(library)
    except PackageNotFoundError:
        return None
