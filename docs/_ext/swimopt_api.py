"""Generate the API reference and the problem-file reference of the swimopt docs.

Run from ``conf.py`` before Sphinx reads the sources, so that what is documented is what
the package exports today: every module of :mod:`swimopt` whose path has no private part and
that defines ``__all__`` gets a page, and every name of every such ``__all__`` is documented
once, at its *canonical* place (the public module it is defined in, else the shortest public
module that exports it); the other places that export it link to it. The problem-file keys
come from the runners' ``Settings`` dataclasses and their numpydoc ``Parameters`` sections.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re
import sys
from pathlib import Path

__all__ = [
    "ALIASES",
    "canonical_names",
    "public_modules",
    "resolve_alias",
    "setup",
    "write_api",
    "write_problem_reference",
]


def _public(name: str) -> bool:
    return not any(part.startswith("_") for part in name.split("."))


def public_modules() -> dict[str, list[str]]:
    """Every public module of swimopt: name -> its ``__all__`` (empty without one: such a
    module's page has its docstring only)."""
    import swimopt

    out = {"swimopt": list(swimopt.__all__)}
    for info in pkgutil.walk_packages(swimopt.__path__, "swimopt."):
        if not _public(info.name):
            continue
        module = importlib.import_module(info.name)
        out[info.name] = list(getattr(module, "__all__", []))
    return dict(sorted(out.items()))


def canonical_names(modules: dict[str, list[str]]) -> dict[tuple[str, str], str]:
    """(module, name) -> the full name it is documented under, for every exported name."""
    exporters: dict[tuple, list[str]] = {}
    objects: dict[tuple, object] = {}
    for module, names in modules.items():
        mod = importlib.import_module(module)
        for name in names:
            obj = getattr(mod, name)
            key = ("object", id(obj)) if _documentable(obj) else ("data", module, name)
            exporters.setdefault(key, []).append(f"{module}.{name}")
            objects[key] = obj
    out: dict[tuple[str, str], str] = {}
    for key, places in exporters.items():
        obj = objects[key]
        home = getattr(obj, "__module__", None) if _documentable(obj) else None
        at_home = [p for p in places if home and p.rsplit(".", 1)[0] == home]
        best = at_home[0] if at_home else min(places, key=lambda p: (p.count("."), p))
        for place in places:
            module, name = place.rsplit(".", 1)
            out[(module, name)] = best
    return out


def _documentable(obj: object) -> bool:
    """Classes and functions are documented once wherever exported; data per place."""
    return inspect.isclass(obj) or inspect.isroutine(obj)


def _directive(obj: object) -> str:
    if inspect.isclass(obj):
        if issubclass(obj, BaseException):
            return "autoexception"
        return "autoclass"
    if inspect.isroutine(obj):
        return "autofunction"
    return "autodata"


def _title(text: str, char: str = "=") -> list[str]:
    return [text, char * len(text), ""]


def write_api(out_dir: Path) -> list[str]:
    """Write ``out_dir/index.rst`` and one page per public module; return the page names."""
    modules = public_modules()
    canon = canonical_names(modules)
    _fill_aliases(canon, modules)
    out_dir.mkdir(parents=True, exist_ok=True)
    pages = []
    for module, names in modules.items():
        mod = importlib.import_module(module)
        here = [n for n in names if canon[(module, n)] == f"{module}.{n}"]
        elsewhere = [n for n in names if n not in here]
        lines = _title(f"``{module}``")
        lines += [f".. automodule:: {module}", "   :no-members:", ""]
        lines += [f".. currentmodule:: {module}", ""]
        if here:
            lines += [".. autosummary::", ""]
            lines += [f"   {n}" for n in sorted(here, key=str.lower)]
            lines += [""]
        if elsewhere:
            lines += [
                "Also exported here (documented where they are defined):",
                "",
                ".. list-table::",
                "   :widths: 40 60",
                "",
            ]
            for n in sorted(elsewhere, key=str.lower):
                target = canon[(module, n)]
                obj = getattr(mod, n)
                lines += [
                    f"   * - :py:{_role(obj)}:`{n} <{target}>`",
                    f"     - {_summary(obj) or ' '}",
                ]
            lines += [""]
        for n in sorted(here, key=str.lower):
            obj = getattr(mod, n)
            directive = _directive(obj)
            lines += [f".. {directive}:: {n}"]
            if directive in ("autoclass", "autoexception"):
                lines += ["   :members:", "   :show-inheritance:"]
            elif directive == "autodata":
                lines += ["   :no-value:"] if _long_value(obj) else []
            lines += [""]
        page = module
        _write_if_changed(out_dir / f"{page}.rst", "\n".join(lines) + "\n")
        pages.append(page)
    index = _title("API reference")
    index += [
        "Every public name of swimopt, generated from ``swimopt.__all__`` and the ``__all__``",
        "of every public module (names added later appear here by themselves). A name is",
        "documented once, in the module that defines it; the modules that re-export it (the",
        "flat ``swimopt`` namespace first of all) link to it. Equation numbers such as (15) or",
        "(39) are those of the paper (:doc:`../guide/model`).",
        "",
        ".. toctree::",
        "   :maxdepth: 1",
        "",
    ]
    index += [f"   {p}" for p in pages]
    _write_if_changed(out_dir / "index.rst", "\n".join(index) + "\n")
    return pages


def _summary(obj: object) -> str:
    """The first sentence of a class's or function's docstring (as autosummary shows it)."""
    if not _documentable(obj):
        return ""
    first = (inspect.getdoc(obj) or "").split("\n\n")[0]
    text = " ".join(first.split())
    end = re.search(r"\.\s+(?=[A-Z])", text)  # not at "eq. (21)", "Sect. 3"
    text = text[: end.start() + 1] if end else text
    # a reference relative to the object's module keeps pointing there from another page
    module = getattr(obj, "__module__", "swimopt")
    home = importlib.import_module(module)

    def qualify(m: re.Match) -> str:
        head = getattr(home, m[2].split(".")[0], None)
        if head is None or (inspect.ismodule(head) and not head.__name__.startswith("swimopt")):
            return m[0]  # not a name of that module (a third-party one such as control.X)
        return f"{m[1]}`~{module}.{m[2]}`"

    return re.sub(r"(:[a-z:]+:)`~?(?!swimopt\.)([\w.]+)`", qualify, text)


def _long_value(obj: object) -> bool:
    return len(repr(obj)) > 80


def _role(obj: object) -> str:
    if inspect.isclass(obj):
        return "exc" if issubclass(obj, BaseException) else "class"
    if inspect.isroutine(obj):
        return "func"
    return "data"


def _write_if_changed(path: Path, text: str) -> None:
    """Write only when the text changed, so an unchanged rebuild reads nothing anew."""
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


# ---------------------------------------------------------------------------------------------
# problem files
def _field_docs(cls: type) -> dict[str, str]:
    """Parameter name -> its description, from the numpydoc ``Parameters`` of ``cls`` and of
    the settings classes it extends (the nearest description wins)."""
    from numpydoc.docscrape import NumpyDocString

    out: dict[str, str] = {}
    for klass in cls.__mro__:
        if klass is object or "__doc__" not in vars(klass) or not klass.__doc__:
            continue
        for param in NumpyDocString(inspect.cleandoc(klass.__doc__))["Parameters"]:
            text = " ".join(" ".join(param.desc).split())
            for name in param.name.split(","):
                out.setdefault(name.strip(), text)
    return out


def _default(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
    else:
        return "required"
    if isinstance(value, tuple):
        value = list(value)
    if isinstance(value, str):
        return f'``"{value}"``'
    return f"``{value!r}``"


def _cell(text: str) -> str:
    return text.replace("\n", " ") or " "


def settings_rows(cls: type, *, skip: tuple[str, ...] = ()) -> list[tuple[str, str, str]]:
    """(key, default, description) of every field of a settings dataclass."""
    docs = _field_docs(cls)
    return [
        (f.name, _default(f), docs.get(f.name, ""))
        for f in dataclasses.fields(cls)
        if f.init and f.name not in skip
    ]


def _table(rows: list[tuple[str, str, str]]) -> list[str]:
    lines = [".. list-table::", "   :header-rows: 1", "   :widths: 20 15 65", ""]
    lines += ["   * - key", "     - default", "     - meaning"]
    for key, default, text in rows:
        lines += [f"   * - ``{key}``", f"     - {_cell(default)}", f"     - {_cell(text)}"]
    return [*lines, ""]


def _shown_name(cls: type) -> str:
    """The documented (exported) name of a settings class, else its module path."""
    full = f"{cls.__module__}.{cls.__qualname__}"
    return resolve_alias(cls.__qualname__) or resolve_alias(full) or full


def write_problem_reference(path: Path) -> dict[str, list[str]]:
    """Write the problem-file reference (every kind, every key, and every further table a kind
    declares in ``Runner.TABLES``); return kind (or ``kind:table``) -> keys."""
    from swimopt.app.kinds import KINDS, runner_for
    from swimopt.app.problems import TOP_KEYS
    from swimopt.sleigh.params import CosineTorque, SleighParams, Slip

    lines = [
        ".. This file is generated by docs/_ext/swimopt_api.py from the runners' Settings",
        "   classes at every build; do not edit.",
        "",
        "Top-level keys and shared tables",
        "--------------------------------",
        "",
        "Top-level keys: " + ", ".join(f"``{k}``" for k in sorted(TOP_KEYS)) + ". The shared",
        "tables are the constructors of :class:`~swimopt.sleigh.params.SleighParams`",
        "(``[sleigh]``), :class:`~swimopt.sleigh.params.CosineTorque` (``[forcing]``) and",
        ":class:`~swimopt.sleigh.params.Slip` (``[slip]``); ``[paper]`` holds printed",
        "reference values by name.",
        "",
    ]
    keys: dict[str, list[str]] = {}
    path.parent.mkdir(parents=True, exist_ok=True)
    for table, cls in (("sleigh", SleighParams), ("forcing", CosineTorque), ("slip", Slip)):
        rows = settings_rows(cls)
        keys[table] = [r[0] for r in rows]
        lines += [f"``[{table}]``", "", *_table(rows)]
    lines += ["Kinds", "-----", ""]
    for kind in sorted(KINDS):
        module = sys.modules[type(runner_for(kind)).__module__]
        cls = runner_for(kind).Settings
        skip = ("path", "name", "base", "quick") if kind == "sweep" else ()
        rows = settings_rows(cls, skip=skip)
        if kind == "sweep":
            rows = [("base", "required", _field_docs(cls).get("base", "")), *rows]
        keys[kind] = [r[0] for r in rows]
        summary = (inspect.getdoc(module) or "").split("\n\n")[0]
        lines += [f"``{kind}``", "~" * (len(kind) + 4), ""]
        lines += [" ".join(summary.split()), ""]
        lines += [f"Table ``[{kind}]``: the fields of :class:`{_shown_name(cls)}`.", ""]
        lines += _table(rows)
        for table, table_cls in runner_for(kind).TABLES.items():
            table_rows = settings_rows(table_cls)
            keys[f"{kind}:{table}"] = [r[0] for r in table_rows]
            lines += [
                f"Table ``[{table}]`` (optional): the fields of :class:`{_shown_name(table_cls)}`.",
                "",
                *_table(table_rows),
            ]
    _write_if_changed(path, "\n".join(lines) + "\n")
    return keys


# ---------------------------------------------------------------------------------------------
# cross-references by any exported name
#: every exported full name (``swimopt.sleigh.Trajectory``) and every unambiguous short name
#: (``Trajectory``) -> the full name it is documented under; filled by :func:`write_api`
ALIASES: dict[str, str] = {}


def _fill_aliases(canon: dict[tuple[str, str], str], modules) -> None:
    ALIASES.clear()
    ALIASES.update({m: m for m in modules})
    short: dict[str, set[str]] = {}
    for (module, name), target in canon.items():
        ALIASES[f"{module}.{name}"] = target
        short.setdefault(name, set()).add(target)
    for name, targets in short.items():
        if len(targets) == 1 and name not in ALIASES:
            ALIASES[name] = next(iter(targets))


def resolve_alias(target: str) -> str | None:
    """The documented full name of ``target``, an exported name or a member of one, or None."""
    target = target.lstrip("~.")
    parts = target.split(".")
    for cut in range(len(parts), 0, -1):
        head = ".".join(parts[:cut])
        if head in ALIASES:
            return ".".join([ALIASES[head], *parts[cut:]])
    return None


def _private(target: str) -> bool:
    return any(part.startswith("_") and not part.startswith("__") for part in target.split("."))


def _lookup(target: str):
    """The object a dotted name inside swimopt names (a module, then attributes), or None."""
    parts = target.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for part in parts[cut:]:
                obj = getattr(obj, part)
        except AttributeError:
            return None
        return obj
    return None


def _internal(names: list[str]) -> bool:
    """Whether one of ``names`` is a swimopt name outside every ``__all__`` (a module's
    helper, a constant it keeps to itself): such names have no entry in the reference."""
    return any(n.startswith("swimopt.") and _lookup(n) is not None for n in names)


def _missing_reference(app, env, node, contnode):
    """Resolve a Python cross-reference written with any exported name (the docstrings say
    ``swimopt.sleigh.Trajectory`` or ``Trajectory`` as often as the defining module's
    ``swimopt.sleigh.trajectory.Trajectory``); a reference to a private name (not part of the
    reference by design) becomes its text, without a link."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "").lstrip("~.")
    domain = env.get_domain("py")
    module, cls = node.get("py:module"), node.get("py:class")
    scopes = [target]
    if module and not target.startswith("swimopt"):
        scopes += [f"{module}.{cls}.{target}"] if cls else []
        scopes += [f"{module}.{target}"]
    candidates = [full for full in map(resolve_alias, scopes) if full]
    # a member that has no entry of its own (a dataclass field, a method without a
    # docstring): the class that describes it in its Attributes section
    owners = [full.rsplit(".", 1)[0] for full in candidates if "." in full]
    owners += [c for c in map(resolve_alias, [s.rsplit(".", 1)[0] for s in scopes]) if c]
    candidates += [o for o in owners if inspect.isclass(_lookup(o))]
    for full in candidates:
        for reftype in (node["reftype"], "obj", "class"):
            found = domain.resolve_xref(
                env, node["refdoc"], app.builder, reftype, full, node, contnode
            )
            if found is not None:
                return found
    if any(s.startswith("swimopt") and _private(s) for s in scopes) or _internal(scopes):
        UNLINKED.add(target)
        return contnode
    return None


#: the references to swimopt names outside the reference seen in this build (shown as text)
UNLINKED: set[str] = set()


def _report_unlinked(app, exception) -> None:
    from sphinx.util import logging

    if exception is None and UNLINKED:
        logging.getLogger(__name__).info(
            "swimopt_api: %d names outside every __all__ referenced as text: %s",
            len(UNLINKED),
            ", ".join(sorted(UNLINKED)),
        )


def setup(app):
    """The Sphinx extension: the alias resolution of cross-references."""
    app.connect("missing-reference", _missing_reference)
    app.connect("build-finished", _report_unlinked)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
