"""The gallery of the studies and the reproduction table of the swimopt docs.

Each study ``studies/NAME.py`` becomes a sphinx-gallery example ``docs/gallery/NAME.py``
(generated, so the gallery follows the studies): its docstring, then the study run as
``python studies/NAME.py --quick``, with the figures it writes, then its source. The studies
in :data:`CACHED` are too slow in quick mode to run at every build: their example is not
executed and shows the figures of a recorded quick run (``docs/gallery_figures/NAME/``).
sphinx-gallery keeps the executed examples' results and runs an example again only when its
file changed.
"""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

__all__ = [
    "CACHED",
    "gallery_conf",
    "reset_clock",
    "scrape_study_figures",
    "write_examples",
    "write_reproduction_table",
]

#: studies whose quick mode is too slow for every build (seconds measured in quick mode on
#: the project's 2-core machine): shown with the figures of a recorded quick run
CACHED: dict[str, str] = {
    "optimal_gaits": "432 s in quick mode: a dozen gait and turn NLPs, and the gaits on the foil",
    "mpc_vs_integral": "58 s in quick mode: one MPC solve per sample over two turns",
    "monte_carlo_turn": "59 s in quick mode: 50 sleighs, two of them under MPC",
}

_CLOCK = {"start": 0.0}
_SEEN: set[tuple[str, float]] = set()


def _title_and_body(doc: str) -> tuple[str, str]:
    first, _, rest = doc.strip().partition("\n\n")  # the title: the first paragraph
    title = re.sub(r"^Study:\s*", "", " ".join(first.split())).rstrip(".")
    title = title[:1].upper() + title[1:]
    return title, rest.strip()


def write_examples(root: Path, gallery: Path) -> list[str]:
    """Write one example per study into ``gallery``; return the study names."""
    gallery.mkdir(parents=True, exist_ok=True)
    header = (
        "Gallery of the studies\n======================\n\n"
        "Each study of ``studies/`` answers one question; here each runs as\n"
        "``python studies/NAME.py --quick`` when the docs are built, with the figures it\n"
        "writes (the full-length runs: the same command without ``--quick``).\n"
    )
    if CACHED:
        header += (
            "\nThe studies marked *recorded run* take too long in quick mode for every build\n"
            "(over 50 s each on two cores): their pages show the code and the figures of a\n"
            "recorded quick run.\n"
        )
    _write_if_changed(gallery / "GALLERY_HEADER.rst", header)
    names = []
    for study in sorted((root / "studies").glob("*.py")):
        name = study.stem
        doc = ast.get_docstring(ast.parse(study.read_text(encoding="utf-8"))) or name
        title, body = _title_and_body(doc)
        text = _example(name, title, body)
        _write_if_changed(gallery / f"{name}.py", text)
        names.append(name)
    for stale in gallery.glob("*.py"):  # a study removed or renamed
        if stale.stem not in names:
            stale.unlink()
    return names


def _example(name: str, title: str, body: str) -> str:
    cached = name in CACHED
    head = title + (" (recorded run)" if cached else "")
    body = body.replace("\\", "\\\\").replace("|", "\\\\|")  # literal backslashes, no |subst|
    lines = ['"""', head, "=" * len(head), "", body, '"""', ""]
    if cached:
        lines += [
            "# %%",
            f"# Not run at build time ({CACHED[name]}). The command:",
            "#",
            "# .. code-block:: bash",
            "#",
            f"#    python studies/{name}.py --quick",
            "#",
            "# and the figures of a recorded quick run:",
            "#",
        ]
        pngs = sorted((Path(__file__).parents[1] / "gallery_figures" / name).glob("*.png"))
        for png in pngs:
            lines += [f"# .. image:: /gallery_figures/{name}/{png.name}", "#    :width: 90%", "#"]
        # the gallery's thumbnail: the recorded run's first figure (relative to docs/)
        lines += ["", f"# sphinx_gallery_thumbnail_path = 'gallery_figures/{name}/{pngs[0].name}'"]
        lines += [""]
    else:
        lines += [
            "# %%",
            f"# The study in its quick mode, as ``python studies/{name}.py --quick`` runs it",
            "# (its figures are the PNG files it writes into ``runs/``).",
            "import runpy",
            "import sys",
            "from pathlib import Path",
            "",
            f'study = Path("../../studies/{name}.py").resolve()  # from docs/gallery/',
            'sys.argv = [str(study), "--quick"]',
            '_ = runpy.run_path(str(study), run_name="__main__")',
            "",
        ]
    lines += [
        "# %%",
        "# The study's source",
        "# ------------------",
        "#",
        f"# .. literalinclude:: /../studies/{name}.py",
        "#    :language: python",
        "",
    ]
    return "\n".join(lines)


def reset_clock(gallery_conf, fname, when=None) -> None:
    """Before each example: figures written from now on belong to it."""
    _CLOCK["start"] = time.time() - 1.0


def scrape_study_figures(block, block_vars, gallery_conf, **kwargs) -> str:
    """The PNG files the study wrote into ``runs/`` during this block (sphinx-gallery scraper)."""
    from sphinx_gallery.scrapers import figure_rst

    here = Path(block_vars["src_file"]).parent
    found = []
    pngs = [p for runs in (here / "runs", here.parents[1] / "runs") for p in runs.rglob("*.png")]
    for png in sorted(pngs):
        key = (str(png), png.stat().st_mtime)
        if key[1] >= _CLOCK["start"] and key not in _SEEN:
            _SEEN.add(key)
            found.append(png)
    rst = []
    for png, dest in zip(found, block_vars["image_path_iterator"], strict=False):
        shutil.copyfile(png, dest)
        # one figure per row at the page's width (figure_rst would put several side by side
        # as thumbnails)
        rst.append(figure_rst([dest], gallery_conf["src_dir"]))
    return "".join(rst)


def gallery_conf(root: Path, docs: Path) -> dict:
    """The ``sphinx_gallery_conf`` of conf.py."""
    run = "|".join(re.escape(n) for n in _study_names(root) if n not in CACHED)
    return {
        "examples_dirs": str(docs / "gallery"),
        "gallery_dirs": "auto_gallery",
        "filename_pattern": rf"/({run})\.py$" if run else r"^$",
        "ignore_pattern": r"__init__\.py",
        "image_scrapers": ("swimopt_gallery.scrape_study_figures",),
        "reset_modules": ("swimopt_gallery.reset_clock",),
        "reset_modules_order": "before",
        "download_all_examples": False,
        "remove_config_comments": True,
        "abort_on_example_error": True,
        "show_memory": False,
        "min_reported_time": 1,
        "capture_repr": (),
        "within_subsection_order": "FileNameSortKey",
    }


def _study_names(root: Path) -> list[str]:
    return sorted(p.stem for p in (root / "studies").glob("*.py"))


# ---------------------------------------------------------------------------------------------
def write_reproduction_table(root: Path, path: Path) -> Path:
    """The table of ``runs/reproduce/report.md`` (run ``swimopt reproduce`` if it is missing)."""
    report = root / "runs" / "reproduce" / "report.md"
    if not report.exists():
        print("docs: runs/reproduce/report.md missing, running `swimopt reproduce`", flush=True)
        subprocess.run(
            [sys.executable, "-m", "swimopt", "reproduce", "--no-progress"], cwd=root, check=True
        )
    text = report.read_text(encoding="utf-8")
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| problem |"))
    table = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        table.append(line)
    intro = next((line for line in lines if line.startswith("Every problem of")), "")
    out = [
        "<!-- generated from runs/reproduce/report.md by docs/_ext/swimopt_gallery.py -->",
        "",
        intro,
        "",
        *table,
        "",
    ]
    path.parent.mkdir(parents=True, exist_ok=True)
    _write_if_changed(path, "\n".join(out))
    return path


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")
