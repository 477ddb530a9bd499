"""mkdocs hook: the checks that make the build fail (``--strict``) where the site would be wrong.

- A public object of the API pages without a docstring. mkdocstrings renders what the docstrings
  say and stays silent about what they leave out; this hook reads the modules named by the
  ``::: module`` lines of ``docs/api/*.md`` with griffe (the loader mkdocstrings uses) and logs a
  warning for every public module, class, function and method defined there without a docstring.
  Names starting with ``_`` are private and not checked.
- A reST role (``:func:`name```, ``:class:`~a.B```) in any docstring of the package or in a
  page: mkdocstrings shows it as raw text. A cross-reference is written ``[`name`][swarmscout.path]``
  (mkdocs-autorefs turns it into a link; a target that is not on the site fails the build).
- A chapter of the nav that the home page (``docs/index.md``) does not link to (see
  ``unlisted_chapters``).
"""

from __future__ import annotations

import logging
import posixpath
import re
from pathlib import Path
from typing import Any, Iterator

log = logging.getLogger("mkdocs.hooks.docstrings")

DIRECTIVE = re.compile(r"^:::\s+([\w.]+)", re.MULTILINE)
#: A Markdown link whose target leaves the docs folder, e.g. ``[claims](../python/x.py)``.
OUTSIDE = re.compile(r"\[([^\]]+)\]\((\.\./[^)#\s]+)\)")
#: A reST/Sphinx role with its target: ``:func:`x```, ``:py:class:`~a.B```, ``:data:`X```.
ROLE = re.compile(r"(?<![\w`]):(?:[a-z]+:)?[a-z]+:`[^`\n]+`")
#: A fenced code block of a page (where a role-like text is an example, not a role).
FENCE = re.compile(r"^(```|~~~).*?^\1", re.MULTILINE | re.DOTALL)
#: The target of a Markdown link, e.g. ``model.md`` in ``[The model](model.md#intro)``.
LINK = re.compile(r"\]\(([^)#\s]+)")


def _public(name: str) -> bool:
    return not name.startswith("_")


def _missing(obj: Any, seen: set[str]) -> list[str]:
    """Paths of the public objects under ``obj`` (itself included) that lack a docstring."""
    if obj.is_alias or obj.path in seen:
        return []
    seen.add(obj.path)
    out = [] if obj.docstring and obj.docstring.value.strip() else [obj.path]
    if obj.is_module or obj.is_class:
        for name, member in obj.members.items():
            if not _public(name) or member.is_alias or member.is_attribute or member.is_module:
                continue
            if member.is_function and "overload" in {getattr(d.value, "name", str(d.value)) for d in member.decorators}:
                continue
            out += _missing(member, seen)
    return out


def rest_roles(text: str) -> list[str]:
    """The reST roles in ``text`` (a docstring, or a page without its fenced code blocks)."""
    return ROLE.findall(text)


def _docstrings(obj: Any, seen: set[str]) -> Iterator[tuple[str, str]]:
    """(path, docstring) of ``obj`` and of every object defined under it, private ones included:
    ``help()`` shows them all."""
    if obj.is_alias or obj.path in seen:
        return
    seen.add(obj.path)
    if obj.docstring is not None:
        yield obj.path, obj.docstring.value
    for member in obj.members.values():
        yield from _docstrings(member, seen)


def _nav_pages(item: Any) -> list[str]:
    """The pages (``docs/``-relative paths) of a nav entry, a section's in order; no external links."""
    if isinstance(item, str):
        return [] if "://" in item else [item]
    values = item.values() if isinstance(item, dict) else item
    return [page for value in values for page in _nav_pages(value)]


def unlisted_chapters(nav: list[Any], home: str) -> list[str]:
    """The pages of ``nav`` (mkdocs.yml's, as loaded) that the home page's Markdown ``home`` should
    link to and does not. Every page counts, except in a reference section: a section whose pages
    all sit in one folder of their own (``api/``, ``dev/``) is listed by its first page."""
    linked = {posixpath.normpath(target) for target in LINK.findall(home)}
    missing = []
    for entry in nav:
        pages = _nav_pages(entry)
        section = isinstance(entry, dict) and any(isinstance(v, list) for v in entry.values())
        folders = {posixpath.dirname(page) for page in pages}
        if section and len(folders) == 1 and "" not in folders:
            pages = pages[:1]
        missing += [page for page in pages if page != "index.md" and page not in linked]
    return missing


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Links to files of the repository outside docs/ (source files, scripts) become their path
    in the repository, since the site does not carry them; a link to a file that does not exist
    is left alone, so that the build reports it."""
    root = Path(config["config_file_path"]).parent
    here = (Path(config["docs_dir"]) / page.file.src_path).parent

    def repl(m: re.Match[str]) -> str:
        target = (here / m.group(2)).resolve()
        if target.is_relative_to(Path(config["docs_dir"]).resolve()) or not target.exists():
            return m.group(0)
        return f"{m.group(1)} (`{target.relative_to(root.resolve()).as_posix()}` in the repository)"

    for role in rest_roles(FENCE.sub("", markdown)):
        log.warning(f"{page.file.src_path}: the reST role {role} shows as raw text (write a Markdown link)")
    return OUTSIDE.sub(repl, markdown)


def on_pre_build(config: Any) -> None:
    """Load the package; warn about every missing docstring of the API pages, every reST role
    left in a docstring and every chapter the home page leaves out."""
    import griffe

    docs = Path(config["docs_dir"])
    modules = sorted({m for page in sorted((docs / "api").glob("*.md")) for m in DIRECTIVE.findall(page.read_text())})
    root = Path(config["config_file_path"]).parent
    loader = griffe.GriffeLoader(search_paths=[str(root / "python")])
    package = loader.load("swarmscout")
    loader.resolve_aliases(implicit=False, external=False)
    seen: set[str] = set()
    for name in modules:
        obj = package if name == "swarmscout" else package[name.removeprefix("swarmscout.")]
        if name == "swarmscout":  # the package page lists no members: its docstring is what shows
            missing = [] if obj.docstring else [name]
        else:
            missing = _missing(obj, seen)
        for path in missing:
            log.warning(f"{path} has no docstring (it is on the API pages: say what it does)")
    for path, text in _docstrings(package, set()):
        for role in rest_roles(text):
            log.warning(f"{path}: the reST role {role} in its docstring shows as raw text"
                        " (a cross-reference is written [`name`][swarmscout.path])")
    home = (docs / "index.md").read_text()
    for page in unlisted_chapters(config["nav"] or [], home):
        log.warning(f"index.md does not list the chapter {page} of the nav (add a line to its Chapters)")
