"""C sources compiled to shared libraries once per machine, cached on disk.

The one place of the build-and-cache step of swimopt's compiled paths: the sleigh's
integrators and batch lanes (:mod:`swimopt.sleigh.compiled`), the harmonic-balance kernel
(:mod:`swimopt.periodic._hb_kernel`), the foil's vortex sums (:mod:`swimopt.foil._ckernel`)
and the real-time MPC's generated code (:mod:`swimopt.controllers._ccache`). A library is
keyed by the hash of its source and flags, and of the CPU's model and feature flags when
built with ``-march=native`` (a cache shared between machines must not hand one CPU's
library to another); it is written under a temporary name and renamed into place, so a
concurrent process sees the whole library or none. Nothing here imports the rest of swimopt.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

__all__ = ["cache_directory", "compile_shared", "cpu_features"]


def cache_directory() -> Path:
    """Where compiled libraries are kept: ``$XDG_CACHE_HOME/swimopt`` or ``~/.cache/swimopt``."""
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "swimopt"


def cpu_features() -> str:
    """The CPU's model and feature flags (``/proc/cpuinfo``; elsewhere the platform's
    processor and machine names)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:  # pragma: no cover - not Linux
        import platform

        return platform.processor() + platform.machine()
    lines = text.splitlines()
    # one line per core says the same: keep each distinct line once, in order
    return "".join(dict.fromkeys(x for x in lines if x.startswith(("flags", "model name"))))


def compile_shared(
    source: str, compiler: str, tag: str, flags: tuple[str, ...], *, timeout: float = 600.0
) -> Path:
    """The shared library ``<cache>/<tag>_<hash>.so`` of the C ``source``.

    Parameters
    ----------
    source
        The C code.
    compiler
        The compiler's path (e.g. ``shutil.which("cc")``).
    tag
        The library's name stem.
    flags
        Compiler flags (``-fPIC -shared`` and ``-lm`` are added).
    timeout
        Seconds the compiler may take [s].

    Returns
    -------
    Path
        The library, built now or found in the cache.

    Raises
    ------
    OSError, subprocess.SubprocessError
        When the compiler cannot run or fails (the callers fall back to their numpy or
        CasADi path, or report it).
    """
    native = "-march=native" in flags
    key = source + " ".join(flags) + (cpu_features() if native else "")
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    target = cache_directory() / f"{tag}_{digest}.so"
    if target.exists():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        c_file = Path(tmp) / f"{tag}.c"
        c_file.write_text(source)
        so = Path(tmp) / "lib.so"
        subprocess.run(
            [compiler, *flags, "-fPIC", "-shared", "-o", str(so), str(c_file), "-lm"],
            check=True,
            capture_output=True,
            timeout=timeout,
        )
        os.replace(so, target)  # atomic: a concurrent process sees the whole library or none
    return target
