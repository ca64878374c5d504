"""Compile CasADi Functions to a shared library once, cached on disk across processes.

The generated C is hashed (with the compiler command); the library goes to
``<user cache>/swimopt/rti/<hash>/`` and is reused by every later process, so the
compilation (~2-5 s with ``cc -O2`` on the loaded machine) is paid once per structure.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca

from .._ccompile import cache_directory
from ..errors import InvalidParameterError, SwimoptError

__all__ = ["CFLAGS", "cache_root", "compile_functions"]

#: no FMA contraction: the compiled code does the same floating-point operations
CFLAGS = ("-O2", "-ffp-contract=off")


def cache_root() -> Path:
    """``$XDG_CACHE_HOME/swimopt/rti`` (default ``~/.cache/swimopt/rti``)."""
    return cache_directory() / "rti"


def compile_functions(
    functions: list[ca.Function], stem: str, *, cc: str = "cc"
) -> tuple[list[ca.Function], float]:
    """The ``functions`` loaded from a compiled shared library (``ca.external``).

    Returns
    -------
    (functions, seconds)
        The compiled Functions, same names and signatures, and the compilation's wall
        time (0 when the library was in the cache) [s].
    """
    exe = shutil.which(cc)
    if exe is None:
        raise InvalidParameterError("cc", cc, "a C compiler on the PATH")
    with tempfile.TemporaryDirectory(prefix="swimopt_cc_") as tmp:
        cg = ca.CodeGenerator(f"{stem}.c")
        for f in functions:
            cg.add(f)
        cg.generate(tmp + os.sep)
        source = Path(tmp) / f"{stem}.c"
        args = [*CFLAGS, "-fPIC", "-shared"]
        digest = hashlib.sha256(" ".join([cc, *args]).encode() + source.read_bytes())
        target = cache_root() / digest.hexdigest()[:32] / f"lib{stem}.so"
        seconds = 0.0
        if not target.is_file():
            target.parent.mkdir(parents=True, exist_ok=True)
            part = target.with_suffix(f".{os.getpid()}.tmp")
            wall = time.perf_counter()
            proc = subprocess.run(
                [exe, *args, "-o", str(part), str(source), "-lm"], capture_output=True, text=True
            )
            seconds = time.perf_counter() - wall
            if proc.returncode != 0:
                raise SwimoptError(f"cc failed on {stem}.c: {proc.stderr[-2000:]}")
            os.replace(part, target)  # atomic: concurrent builders never see half a library
    return [ca.external(f.name(), str(target)) for f in functions], seconds
