"""The documentation: no in-progress leftovers, the site builds under ``mkdocs build
--strict``, and every page of it works in a real browser (Debian's Chromium through
Playwright): no console error, every image and video loaded, no broken internal link, and
the search finds a robot by name."""

from __future__ import annotations

import functools
import http.server
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import threading
import urllib.error
import urllib.request
from pathlib import Path
from urllib.parse import urldefrag, urljoin, urlparse

import pytest

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = Path("/usr/bin/chromium")  # Debian's package: Playwright downloads none here

#: Wording of work in progress, which the README and the site must not carry now that the
#: work is done (each was once in the README).
LEFTOVERS = (
    "so far (babyb",
    "by run 40",
    "not a preset yet",
    "Until then",
    "while the preset's step was still",
    "the first version",
    "the comparison study, below",
    "about 45 minutes",
)


def documents() -> list[Path]:
    return [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]


def test_no_page_carries_wording_of_work_in_progress():
    found = [
        f"{path.relative_to(REPO)}: {phrase!r}"
        for path in documents()
        for phrase in LEFTOVERS
        if phrase.lower() in path.read_text().lower()
    ]
    assert not found, "in-progress wording left over:\n" + "\n".join(found)


def test_the_readmes_relative_links_and_images_exist():
    text = (REPO / "README.md").read_text()
    targets = re.findall(r"\]\(([^)\s]+)\)", text)
    assert "docs/zoo.png" in targets
    missing = [
        target
        for target in targets
        if not urlparse(target).scheme
        and not (REPO / urldefrag(target).url).exists()
        and not target.startswith("#")
    ]
    assert not missing, f"README links to missing files: {missing}"


def test_the_readme_reads_in_five_minutes():
    assert len((REPO / "README.md").read_text().splitlines()) <= 170  # the rest: docs/


def test_the_command_line_reference_covers_every_command():
    spec = importlib.util.spec_from_file_location(
        "cli_reference", REPO / "docs_hooks" / "cli_reference.py"
    )
    hook = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hook)
    listed = {module for _, modules in hook.COMMANDS for module in modules}
    commands = set()  # every module that runs as ``python -m``, but the private ones
    for package in ("baselines", "zoo", "modbot_gym", "benchmarks"):
        for path in (REPO / package).rglob("*.py"):
            if re.search(r'^if __name__ == "__main__":', path.read_text(), re.M):
                parts = path.relative_to(REPO).with_suffix("").parts
                parts = parts[:-1] if parts[-1] == "__main__" else parts
                if not parts[-1].startswith("_"):
                    commands.add(".".join(parts))
    assert commands == listed


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site, built by ``mkdocs build --strict`` into a temporary folder."""
    pytest.importorskip("mkdocs", reason='mkdocs is not installed: pip install -e ".[docs]"')
    pytest.importorskip("material", reason='mkdocs-material is not installed: ".[docs]"')
    pytest.importorskip("mkdocstrings", reason='mkdocstrings is not installed: ".[docs]"')
    out = tmp_path_factory.mktemp("site")
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=900,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-5000:]
    return out


def test_the_site_builds_under_strict(site):
    assert (site / "index.html").is_file()
    assert (site / "search" / "search_index.json").is_file()
    cli = (site / "cli.html").read_text()
    # the command-line reference is the parsers' own help, generated as the site builds
    for command in ("baselines.train", "baselines.study run", "zoo.generate"):
        assert f"python -m {command}" in cli
    assert "--evaluations" in cli and "<!-- cli-reference -->" not in cli


@pytest.fixture(scope="module")
def server(site):
    """The built site over HTTP on localhost; yields its root URL."""
    handler = functools.partial(
        type("Quiet", (http.server.SimpleHTTPRequestHandler,), {"log_message": lambda *a: None}),
        directory=str(site),
    )
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.shutdown()
    httpd.server_close()


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip(
        "playwright.sync_api", reason='playwright is not installed: pip install -e ".[docs]"'
    )
    if not CHROMIUM.exists() and shutil.which("chromium") is None:
        pytest.skip("no browser: Debian's chromium is not installed (apt-get install chromium)")
    with sync_api.sync_playwright() as playwright:
        launched = playwright.chromium.launch(
            executable_path=str(CHROMIUM if CHROMIUM.exists() else shutil.which("chromium"))
        )
        yield launched
        launched.close()


def pages(site: Path) -> list[str]:
    return sorted(
        path.relative_to(site).as_posix()
        for path in site.rglob("*.html")
        if path.name != "404.html"
    )


# each element's state, read in the page once everything has loaded
MEDIA = """() => ({
  images: [...document.images].map(i => ({src: i.currentSrc || i.src,
                                           ok: i.complete && i.naturalWidth > 0})),
  videos: [...document.querySelectorAll('video')].map(v => ({src: v.currentSrc || v.src,
                                                           ok: v.readyState >= 1 && !v.error})),
  links: [...document.querySelectorAll('a[href]')].map(a => a.href),
  ids: [...document.querySelectorAll('[id]')].map(e => e.id),
})"""


def test_every_page_loads_in_a_browser_with_its_images_videos_and_links(site, server, browser):
    page = browser.new_page()
    errors: list[str] = []
    page.on("console", lambda m: m.type == "error" and errors.append(f"{page.url}: {m.text}"))
    page.on("pageerror", lambda e: errors.append(f"{page.url}: {e}"))
    problems: list[str] = []
    links: dict[str, set[str]] = {}  # internal page URL -> the fragments linked to in it
    ids: dict[str, set[str]] = {}
    for name in pages(site):
        url = urljoin(server, name)
        response = page.goto(url, wait_until="load")
        if response is None or response.status != 200:
            problems.append(f"{name}: status {response and response.status}")
            continue
        for video in page.query_selector_all("video"):  # wait for each one's metadata
            video.evaluate(
                "v => v.readyState >= 1 || v.error || new Promise(r => {"
                " v.addEventListener('loadedmetadata', r, {once: true});"
                " v.addEventListener('error', r, {once: true}); v.load(); })"
            )
        state = page.evaluate(MEDIA)
        ids[url] = set(state["ids"])
        for kind in ("images", "videos"):
            problems += [
                f"{name}: {kind} {m['src']} did not load" for m in state[kind] if not m["ok"]
            ]
        for link in state["links"]:
            target, fragment = urldefrag(link)
            if target.startswith(server):
                links.setdefault(target, set()).add(fragment)
    page.close()
    assert len(ids) >= 20, f"only {len(ids)} pages"
    for target, fragments in sorted(links.items()):
        try:
            with urllib.request.urlopen(target) as response:
                status = response.status
        except urllib.error.HTTPError as exc:
            status = exc.code
        if status != 200:
            problems.append(f"broken link: {target} ({status})")
            continue
        if target.endswith(".html") and target in ids:
            problems += [
                f"broken anchor: {target}#{fragment}"
                for fragment in sorted(fragments)
                if fragment and fragment not in ids[target]
            ]
    assert not errors and not problems, "\n".join(["console errors:", *errors, *problems])


def test_the_search_finds_a_robot_by_name(server, browser):
    page = browser.new_page()
    page.goto(urljoin(server, "index.html"), wait_until="load")
    page.keyboard.press("s")  # Material's shortcut: focus the search box
    page.fill("input.md-search__input", "gecko")
    # the search index is built in a web worker: slow on a loaded machine
    page.wait_for_selector(".md-search-result__item", timeout=90_000)
    results = page.inner_text(".md-search-result")
    page.close()
    assert "gecko" in results.lower()
