"""Lazy attributes of a package (PEP 562): a name is imported from its module on first use.

Why: ``import swimopt`` used to import every subpackage, and with them scipy.integrate,
scipy.optimize, scipy.sparse (through scipy's array-API layer, which imports all of numpy's
submodules: about 0.5 s here), python-control's neighbours and the app's helpers, whatever
the caller went on to use. A package ``__init__`` that names its exports in a mapping
``{name: module}`` and calls :func:`attach` defers each import to the first attribute
access, while ``__all__``, ``dir()`` and ``from package import *`` stay complete (the docs
build and the tests enumerate ``__all__``). Type checkers read the same names from an
``if TYPE_CHECKING:`` block of explicit imports beside the mapping.
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Callable, Iterable, Mapping
from typing import Any

__all__ = ["attach", "names_from"]


def names_from(module: str, names: Iterable[str]) -> dict[str, str]:
    """``{name: module}`` for each of ``names``: one group of a lazy mapping."""
    return dict.fromkeys(names, module)


def attach(
    package: str, namespace: dict[str, Any], lazy: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of ``package`` for the names of ``lazy``.

    Parameters
    ----------
    package
        The package's ``__name__`` (named in the ``AttributeError`` of an unknown name).
    namespace
        The package's ``globals()``: a loaded name is stored there, so each import runs
        once and later accesses are plain attribute lookups.
    lazy
        ``{name: absolute module name}``: where each exported name is defined.

    Returns
    -------
    tuple
        ``(__getattr__, __dir__)``, to bind at the package's top level.
    """
    # a submodule that shares its name with the function it defines (periodic.continuation,
    # sleigh.simulate, ...): importing it would rebind the package's attribute to the module,
    # where the eager ``from .simulate import simulate`` left the function
    sys.modules[package].__class__ = _LazyPackage
    namespace["_lazy_names"] = lazy

    def __getattr__(name: str) -> Any:
        module = lazy.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(lazy))

    return __getattr__, __dir__


class _LazyPackage(types.ModuleType):
    """A package module whose exported names are not rebound to same-named submodules."""

    def __setattr__(self, name: str, value: Any) -> None:
        lazy = self.__dict__.get("_lazy_names", {})
        if isinstance(value, types.ModuleType) and lazy.get(name) == value.__name__:
            # the import system binding ``package.name`` to the submodule ``name``: bind
            # the exported object instead, as the eager import did
            value = getattr(value, name)
        super().__setattr__(name, value)
