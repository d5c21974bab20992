"""Sphinx configuration of the track-env documentation (MyST Markdown pages, furo theme).

Build: ``python3 -m sphinx -W --keep-going -b html docs docs/_build/html``. The pages of the
registered environment ids (``envs/ids/*.md``) are written at build start from the class
docstrings, so a page always says what the code says.
"""

from __future__ import annotations

import inspect
import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS.parent))

project = "track-env"
author = "The track-env authors"
copyright = "The track-env authors"  # noqa: A001  (Sphinx's name for it)
# the checkout's version (pyproject.toml), not the installed metadata, which an editable
# install only refreshes on reinstall
_project = (DOCS.parent / "pyproject.toml").read_text(encoding="utf-8").split("[project]", 1)[1]
release = re.search(r'^version = "([^"]+)"', _project, re.M).group(1)
version = release

extensions = ["myst_parser"]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build", "_generated", "Thumbs.db", ".DS_Store"]
myst_enable_extensions = ["colon_fence", "deflist"]
# "#1-the-iterative-procedure" style anchors for links into a page's sections
myst_heading_anchors = 3
html_theme = "furo"
html_title = f"track-env {release}"
html_static_path = ["_static"]
html_css_files = ["custom.css"]

# ``:func:`x``` in a docstring → ``{func}`x``` in MyST
_ROLE = re.compile(r":(func|class|mod|meth|attr|data|obj|exc):`")


def _docstring_markdown(doc: str) -> str:
    """A Gymnasium-style class docstring (Markdown sections, RST roles) as MyST Markdown."""
    # the docstring's sections are "## Name": on the page they sit right under the id's title
    return _ROLE.sub(lambda m: "{" + m.group(1) + "}`", doc)


def env_pages() -> dict[str, str]:
    """Page name → MyST text, one page per environment id registered by ``track_env``.

    The zone ids and the line ids alike: each page is its class docstring under the id's
    title, with the keyword arguments the id pins.

    Returns:
        The pages of every Gymnasium id whose entry point lives in ``track_env``.
    """
    import gymnasium

    import track_env  # noqa: F401  (importing registers the ids)

    pages = {}
    for env_id, spec in sorted(gymnasium.registry.items()):
        entry = spec.entry_point
        if not isinstance(entry, str) or not entry.startswith("track_env"):
            continue
        module, _, name = entry.partition(":")
        cls = getattr(__import__(module, fromlist=[name]), name)
        doc = inspect.getdoc(cls) or ""
        summary, _, body = doc.partition("\n")
        kwargs = ", ".join(f"{k}={v!r}" for k, v in sorted(spec.kwargs.items())) or "none"
        lines = [
            f"# {env_id}",
            "",
            f"{summary.strip()}",
            "",
            "| | |",
            "|---|---|",
            f"| Environment id | `{env_id}` |",
            f"| Class | `{module}.{name}` |",
            f"| Keyword arguments of the id | `{kwargs}` |",
            f'| Make | `gymnasium.make("{env_id}")` (after `import track_env`) |',
            "",
            _docstring_markdown(body.strip()),
            "",
        ]
        pages[env_id] = "\n".join(lines)
    return pages


def module_table(packages: tuple[str, ...] = ("track_env", "agents")) -> str:
    """A Markdown table: every module of the packages with the first line of its docstring.

    Read with :mod:`ast`, so nothing is imported; the table follows the code wherever modules
    move.

    Args:
        packages: top-level package folders under the repository root.

    Returns:
        The table, one row per module (``__init__`` rows stand for their package).
    """
    import ast

    rows = ["| module | what it is |", "|---|---|"]
    for package in packages:
        for path in sorted((DOCS.parent / package).rglob("*.py")):
            rel = path.relative_to(DOCS.parent).with_suffix("")
            if "zoo" in rel.parts:
                continue
            name = ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)
            doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
            first = _ROLE.sub(lambda m: "{" + m.group(1) + "}`", doc.split("\n\n")[0])
            first = " ".join(first.split()).replace("|", "\\|")
            rows.append(f"| `{name}` | {first} |")
    return "\n".join(rows) + "\n"


def _write_env_pages(app) -> None:  # noqa: ANN001  (sphinx.application.Sphinx)
    out = DOCS / "envs" / "ids"
    out.mkdir(parents=True, exist_ok=True)
    pages = env_pages()
    for old in out.glob("*.md"):
        if old.stem not in pages:
            old.unlink()
    generated = DOCS / "_generated"
    generated.mkdir(exist_ok=True)
    files = {out / f"{page}.md": text for page, text in pages.items()}
    files[generated / "modules.md"] = module_table()
    for path, text in files.items():
        # rewrite only on change, so an incremental build does not re-read every page
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")


def setup(app) -> dict[str, bool]:  # noqa: ANN001  (sphinx.application.Sphinx)
    """Sphinx hook: write the environment pages before the sources are read."""
    app.connect("builder-inited", _write_env_pages)
    return {"parallel_read_safe": True}
