"""The documentation site: the build's own checks, and the built site in headless Chromium.

The site is built here as ``make docs`` builds it (``mkdocs build --strict``, into a temporary
folder), so the test needs no earlier step. In Chromium (Debian's ``chromium``, installed by
scripts/ensure-chromium, driven over the DevTools protocol with the helpers of the viewer's
browser test): opened from ``file://`` with the network switched off, a query typed into the
search box finds its pages, and no page asks for anything but files of the site; served over
http, search works too and every request goes to the server. The API pages show their
cross-references as links, and no page shows a reST role.
"""

from __future__ import annotations

import functools
import importlib.util
import os
import subprocess
import sys
import threading
import time
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from types import ModuleType
from urllib.parse import urlsplit

import pytest
import yaml

from .test_viewer_browser import DevTools, _page_ws, browser  # noqa: F401 (browser: the fixture)

ROOT = Path(__file__).resolve().parents[1]


def _hooks() -> ModuleType:
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "scripts" / "docs_hooks.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


hooks = _hooks()


def _nav() -> list:
    class Loader(yaml.SafeLoader):  # mkdocs.yml may hold mkdocs' !ENV / !relative tags
        pass

    Loader.add_multi_constructor("!", lambda loader, suffix, node: None)
    return yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=Loader)["nav"]


# --- the build's checks ----------------------------------------------------------------------


def test_rest_roles_are_found_and_crossrefs_are_not() -> None:
    text = "Runs :func:`simulate`, then :class:`~swarmscout.Scenario` and :py:data:`X`; sees [`Mission`][swarmscout.Mission]."
    assert hooks.rest_roles(text) == [":func:`simulate`", ":class:`~swarmscout.Scenario`", ":py:data:`X`"]
    assert hooks.rest_roles("a [`sweep`][swarmscout.sweeps.runner.sweep], ``a:b``, time: `t_d`") == []


def test_no_docstring_of_the_package_has_a_rest_role() -> None:
    import griffe

    package = griffe.GriffeLoader(search_paths=[str(ROOT / "python")]).load("swarmscout")
    docstrings = dict(hooks._docstrings(package, set()))
    assert len(docstrings) > 300  # private objects too: help() shows them
    assert any("._" in path for path in docstrings)
    left = {path: hooks.rest_roles(text) for path, text in docstrings.items() if hooks.rest_roles(text)}
    assert left == {}


def test_unlisted_chapters() -> None:
    nav = [{"Home": "index.md"},
           {"Chapters": [{"The model": "model.md"}, {"Limits": "limits.md"}, {"ns-3": "ns3.md"}]},
           {"API reference": [{"The package": "api/index.md"}, {"Scenarios": "api/scenario.md"}]},
           {"Elsewhere": "https://example.org/"}]
    assert hooks.unlisted_chapters(nav, "- [The model](model.md): ...\n- [API](api/index.md)") == ["limits.md", "ns3.md"]
    assert hooks.unlisted_chapters(nav, "[m](model.md#x) [l](./limits.md) [n](ns3.md) [a](api/index.md)") == []
    assert hooks.unlisted_chapters(nav, "[m](model.md) [l](limits.md) [n](ns3.md)") == ["api/index.md"]


def test_home_page_lists_every_chapter_of_the_nav() -> None:
    nav = _nav()
    chapters = [page for entry in nav if "Chapters" in entry for page in hooks._nav_pages(entry)]
    assert {"limits.md", "rl.md", "ns3.md"} <= set(chapters)
    assert hooks.unlisted_chapters(nav, (ROOT / "docs" / "index.md").read_text()) == []


# --- the built site in Chromium --------------------------------------------------------------


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"}, capture_output=True, text=True, timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (out / "search" / "search_index.js").exists()  # the offline plugin's index, for file://
    return out


@pytest.fixture
def tab(browser: int):  # noqa: F811 (the fixture imported above)
    """Opens a page in Chromium (``tab(url, offline=...)``, the network switched off or not);
    its DevTools connection is closed at the end of the test, passed or failed."""
    opened: list[DevTools] = []

    def open_tab(url: str, *, offline: bool) -> DevTools:
        dt = DevTools(_page_ws(browser))
        opened.append(dt)
        for domain in ("Runtime.enable", "Log.enable", "Page.enable", "Network.enable"):
            dt.call(domain)
        if offline:
            dt.call("Network.emulateNetworkConditions", offline=True, latency=0, downloadThroughput=-1,
                    uploadThroughput=-1)
        _goto(dt, url)
        return dt

    yield open_tab
    for dt in opened:
        dt.ws.close()


def _goto(dt: DevTools, url: str) -> None:
    dt.call("Page.navigate", url=url)
    deadline = time.time() + 60
    while dt.eval("document.readyState") != "complete" or dt.eval("location.href").split("#")[0] != url.split("#")[0]:
        assert time.time() < deadline, f"{url} did not load"
        time.sleep(0.1)


def _search(dt: DevTools, query: str) -> tuple[str, list[str]]:
    """Type ``query`` into the search box; the result count line and the results' addresses."""
    assert dt.eval("!!document.querySelector('input.md-search__input')"), "the page has no search box"
    dt.eval("document.querySelector('input.md-search__input').focus()")
    for ch in query:  # typed key by key, as a reader does
        dt.call("Input.dispatchKeyEvent", type="keyDown", text=ch, key=ch, unmodifiedText=ch)
        dt.call("Input.dispatchKeyEvent", type="keyUp", key=ch)
    deadline = time.time() + 60
    while True:
        meta = dt.eval("document.querySelector('.md-search-result__meta')?.textContent || ''")
        links = dt.eval("[...document.querySelectorAll('.md-search-result__item > a')].map(a => a.href)")
        # the results are listed a moment before the count line says how many
        if (links and "matching" in meta) or time.time() > deadline:
            return meta, links
        time.sleep(0.1)


def _requests(dt: DevTools) -> list[str]:
    return [e["params"]["request"]["url"] for e in dt.events if e.get("method") == "Network.requestWillBeSent"]


def _failed(dt: DevTools) -> list[str]:
    return [str(e["params"])[:200] for e in dt.events if e.get("method") == "Network.loadingFailed"]


def _check_search(dt: DevTools, base: str) -> None:
    assert dt.eval("document.querySelector('input.md-search__input').value") == ""
    meta, links = _search(dt, "bonnmotion")
    assert links, f"no search results (the search says {meta!r})"
    assert meta.endswith("matching documents") and int(meta.split()[0]) >= 1, meta
    pages = {urlsplit(link).path.rsplit("/", 1)[-1] for link in links}
    assert "ns3.html" in pages, pages  # the ns-3 chapter is where BonnMotion is described
    assert all(link.startswith(base) for link in links), links


@pytest.mark.browser
def test_search_from_file_with_the_network_off(tab, site: Path) -> None:
    dt = tab((site / "index.html").as_uri(), offline=True)
    _check_search(dt, site.as_uri())
    requests = _requests(dt)
    assert any(url.endswith("/search/search_index.js") for url in requests), requests  # the index came from a file
    assert [url for url in requests if urlsplit(url).scheme not in ("file", "data")] == []
    assert _failed(dt) == []
    assert dt.errors() == [], dt.errors()


@pytest.mark.browser
def test_every_page_loads_only_its_own_files_and_shows_no_rest_role(tab, site: Path) -> None:
    pages = sorted(p for p in site.rglob("*.html") if p.name != "404.html")
    assert len(pages) >= 20 and site / "api" / "scenario.html" in pages
    dt = tab(pages[0].as_uri(), offline=True)
    for page in pages:
        _goto(dt, page.as_uri())
        text = dt.eval("document.querySelector('article').innerText")
        assert hooks.rest_roles(text) == [], (page.relative_to(site), hooks.rest_roles(text))
        if page.parent.name == "api" and page.name != "index.html":
            # cross-references between the API pages are links
            assert dt.eval("document.querySelectorAll('article a.autorefs-internal').length") > 0, page
    foreign = [url for url in _requests(dt) if urlsplit(url).scheme not in ("file", "data")]
    assert foreign == []
    assert _failed(dt) == []
    assert dt.errors() == [], dt.errors()


@pytest.fixture
def served(site: Path):
    class Quiet(SimpleHTTPRequestHandler):
        def log_message(self, *args) -> None:
            pass

    server = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=str(site)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


@pytest.mark.browser
def test_search_over_http(tab, served: str) -> None:
    dt = tab(f"{served}/index.html", offline=False)
    _check_search(dt, served)
    requests = _requests(dt)
    assert any(url.endswith("/search/search_index.json") for url in requests), requests
    own = urlsplit(served).netloc
    assert [url for url in requests if urlsplit(url).scheme != "data" and urlsplit(url).netloc != own] == []
    assert _failed(dt) == []
    assert dt.errors() == [], dt.errors()
