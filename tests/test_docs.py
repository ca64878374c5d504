"""The documentation site: the guide's code runs as written, the reference lists every public
name, the problem-file reference every kind and key, the gallery every study, and the built
site's internal links resolve.

The tests of the built HTML need ``docs/_build/html`` (the README's docs command); they are
skipped without it, unless ``SWIMOPT_DOCS_BUILT=1`` (set by .ci/run after the build) makes
its absence a failure.
"""

from __future__ import annotations

import dataclasses
import html.parser
import os
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
from doc_blocks import blocks, run_python

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
HTML = DOCS / "_build" / "html"
GUIDE = sorted((DOCS / "guide").glob("*.md"))
sys.path.insert(0, str(DOCS / "_ext"))

import swimopt_api  # noqa: E402
import swimopt_gallery  # noqa: E402

#: the blocks of the guide that are shown but not run (each says why beside it)
NOT_RUN = {"sweeps.md": 2}


def _built() -> Path:
    if not (HTML / "index.html").exists():
        if os.environ.get("SWIMOPT_DOCS_BUILT") == "1":
            pytest.fail(f"{HTML} is missing: the docs build did not run")
        pytest.skip("the site is not built (the README's docs command)")
    return HTML


# ---------------------------------------------------------------------------------------------
# the guide's code
@pytest.mark.parametrize("page", [*GUIDE, DOCS / "index.md"], ids=lambda p: p.name)
def test_guide_python_blocks_run_as_written(page, monkeypatch):
    monkeypatch.chdir(ROOT)  # the pages name files as in a checkout: problems/...
    monkeypatch.setenv("MPLBACKEND", "Agg")
    run_python(page)


def test_guide_bash_blocks_run_as_written(tmp_path):
    """The commands of the guide, in a fresh folder holding the checkout's problems/."""
    (tmp_path / "problems").symlink_to(ROOT / "problems")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    ran = 0
    for page in GUIDE:
        for b in blocks(page):
            if b.language == "bash" and b.not_run is None:
                subprocess.run(["bash", "-euo", "pipefail", "-c", b.code], cwd=tmp_path,
                               env=env, check=True, capture_output=True)  # fmt: skip
                ran += 1
    assert ran >= 1
    assert (tmp_path / "runs" / "fig2_homogeneous" / "report.md").exists()


def test_guide_blocks_not_run_are_the_listed_ones():
    found = {}
    for page in [*GUIDE, DOCS / "index.md"]:
        n = sum(b.not_run is not None for b in blocks(page))
        if n:
            found[page.name] = n
    assert found == NOT_RUN
    for page in GUIDE:
        assert all(b.language in ("python", "bash") for b in blocks(page)), page


# ---------------------------------------------------------------------------------------------
# the API reference
def test_every_public_name_has_a_documented_place():
    modules = swimopt_api.public_modules()
    canon = swimopt_api.canonical_names(modules)
    import swimopt

    assert set(swimopt.__all__) <= {n for (m, n) in canon if m == "swimopt"}
    assert len(canon) == sum(len(names) for names in modules.values())
    for (module, name), target in canon.items():
        target_module, target_name = target.rsplit(".", 1)
        assert target_module in modules and target_name in modules[target_module]
        # the same object (classes and functions) wherever it is exported
        here = getattr(sys.modules[module], name)
        there = getattr(sys.modules[target_module], target_name)
        if swimopt_api._documentable(here):
            assert here is there, (module, name, target)


def test_the_built_reference_documents_every_public_name():
    html = _built()
    from sphinx.util.inventory import InventoryFile

    with open(html / "objects.inv", "rb") as f:
        inventory = InventoryFile.load(f, "", lambda a, b: b)
    documented = {name for kind, items in inventory.items() if kind.startswith("py:")
                  for name in items}  # fmt: skip
    modules = swimopt_api.public_modules()
    canon = swimopt_api.canonical_names(modules)
    missing = sorted({t for t in canon.values() if t not in documented})
    assert not missing, f"not in the reference: {missing}"
    assert not [m for m in modules if m not in documented]
    for (module, name), target in canon.items():  # every exporting page names it
        page = (html / "api" / f"{module}.html").read_text(encoding="utf-8")
        assert f"#{target}" in page or f'id="{target}"' in page, (module, name)


# ---------------------------------------------------------------------------------------------
# the problem-file reference
def test_problem_reference_has_every_kind_and_key(tmp_path):
    from swimopt.app.kinds import KINDS, runner_for

    out = tmp_path / "kinds.rst"
    keys = swimopt_api.write_problem_reference(out)
    text = out.read_text()
    assert set(KINDS) <= set(keys)
    for kind in KINDS:
        fields = {f.name for f in dataclasses.fields(runner_for(kind).Settings) if f.init}
        fields -= {"path", "name", "quick"} if kind == "sweep" else set()  # not table keys
        assert set(keys[kind]) == fields, kind
        assert f"``{kind}``" in text
        for table, cls in runner_for(kind).TABLES.items():  # the further tables too
            assert set(keys[f"{kind}:{table}"]) == {f.name for f in dataclasses.fields(cls)}
            assert f"``[{table}]`` (optional)" in text
    for kind in KINDS:  # every key is explained
        cls = runner_for(kind).Settings
        for key, _, meaning in swimopt_api.settings_rows(cls, skip=("path", "name")):
            assert meaning.strip(), f"[{kind}] {key} has no description in {cls.__module__}"


# ---------------------------------------------------------------------------------------------
# the gallery
def test_gallery_has_every_study(tmp_path):
    names = swimopt_gallery.write_examples(ROOT, tmp_path)
    studies = sorted(p.stem for p in (ROOT / "studies").glob("*.py"))
    assert names == studies
    for name in studies:
        text = (tmp_path / f"{name}.py").read_text()
        compile(text, name, "exec")
        assert f"studies/{name}.py" in text
    for name in swimopt_gallery.CACHED:  # the recorded figures are there
        assert sorted((DOCS / "gallery_figures" / name).glob("*.png")), name
    conf = swimopt_gallery.gallery_conf(ROOT, DOCS)
    import re

    run = re.compile(conf["filename_pattern"])
    assert [n for n in studies if run.search(f"/{n}.py")] == [
        n for n in studies if n not in swimopt_gallery.CACHED
    ]


def test_reproduction_table_comes_from_the_report(tmp_path):
    report = tmp_path / "runs" / "reproduce" / "report.md"
    report.parent.mkdir(parents=True)
    report.write_text(
        "# r\n\nEvery problem of `problems/`, run in 1.0 s.\n\n| problem | quantity |\n|---|---|\n"
        "| fig2 | u0 |\n\n## fig2\n| not | this |\n"
    )
    out = swimopt_gallery.write_reproduction_table(tmp_path, tmp_path / "t.md")
    text = out.read_text()
    assert "| fig2 | u0 |" in text and "| not | this |" not in text
    assert "run in 1.0 s" in text


# ---------------------------------------------------------------------------------------------
# the built site
class _Links(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.links: list[str] = []
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        for key in ("href", "src"):
            if a.get(key) and tag in ("a", "img", "link", "script"):
                self.links.append(a[key])


def _parse(path: Path) -> _Links:
    p = _Links()
    p.feed(path.read_text(encoding="utf-8"))
    return p


def test_internal_links_of_the_built_site_resolve():
    html = _built()
    pages = {p: _parse(p) for p in html.rglob("*.html")}
    broken = []
    for page, parsed in pages.items():
        for link in parsed.links:
            parts = urlsplit(link)
            if parts.scheme or link.startswith("//"):
                continue  # external: not checked (no network)
            target = (page.parent / unquote(parts.path)).resolve() if parts.path else page
            if not target.exists():
                broken.append(f"{page.relative_to(html)} -> {link}")
            elif parts.fragment and target.suffix == ".html":
                ids = pages[target].ids if target in pages else _parse(target).ids
                if unquote(parts.fragment) not in ids:
                    broken.append(f"{page.relative_to(html)} -> {link} (no anchor)")
    assert not broken, "\n".join(broken[:50])
    assert len(pages) > 50


#: the studies that write a table and no figure (their pages show the printed table)
TABLE_ONLY = {"fig11_wake_velocity", "realtime_mpc"}


def test_built_gallery_shows_figures_of_every_study():
    html = _built()
    for name in sorted(p.stem for p in (ROOT / "studies").glob("*.py")):
        page = html / "auto_gallery" / f"{name}.html"
        imgs = [s for s in _parse(page).links if s.endswith(".png")]
        if name in TABLE_ONLY:
            assert "savefig" not in (ROOT / "studies" / f"{name}.py").read_text()
            assert "sphx-glr-script-out" in page.read_text(encoding="utf-8"), name
        else:
            assert imgs, f"no figure on {page.name}"
