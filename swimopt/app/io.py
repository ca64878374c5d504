"""How the app layer writes files: the package's atomic writers and strict JSON
(:mod:`swimopt._io`, at ground level so that the library's own ``.save`` methods use them
too)."""

from __future__ import annotations

from .._io import FILE_MODE, NON_FINITE_KEY, strict_json, write_bytes, write_json, write_text

__all__ = ["FILE_MODE", "NON_FINITE_KEY", "strict_json", "write_bytes", "write_json", "write_text"]
