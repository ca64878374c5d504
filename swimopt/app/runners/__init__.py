"""Runners: what ``swimopt run`` does for each kind of problem.

A kind is a subclass of :class:`~swimopt.app.runners.base.Runner` (the contract: its
``KIND``, its ``Settings``, ``settings_from_table``, ``run``/``execute``, its ``quick``
variant and the sweep hooks), in a module of this package, registered by name in
:data:`swimopt.app.kinds.KINDS`.
"""

from __future__ import annotations

from .base import Comparison, Runner, RunOutput

__all__ = ["Comparison", "RunOutput", "Runner"]
