"""The documentation site: the README's build command (Sphinx, warnings as errors, every lesson
executed) into tmp_path, the generated pages checked against their sources, and the built site
opened in headless Chromium: pages render, math is typeset, the search finds "damping ratio",
and no page asks for anything outside the site."""

import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs"))

from screenshots import offline_page, serve  # noqa: E402  (docs/screenshots.py)

from buildtools.variable_table import read_variables  # noqa: E402
from slingctl.cli import build_parser  # noqa: E402

BUILD_COMMAND = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "docs"]
LESSONS = sorted(p.stem for p in (ROOT / "docs" / "lessons").glob("[0-9][0-9]-*.md"))
PAGES = ["index", "getting-started", "model", "fmu", "metrics", "cli", "api", "benchmarks",
         "references", "lessons/index", *(f"lessons/{name}" for name in LESSONS)]
WAIT_MS = 60_000


@pytest.fixture(scope="module")
def site(fmu_paths, tmp_path_factory):
    """The site built by the README's command into a temporary folder; its html/ folder."""
    out = tmp_path_factory.mktemp("docs") / "html"
    proc = subprocess.run([*BUILD_COMMAND, str(out)], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, f"the docs build failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}"
    assert "build succeeded" in proc.stdout
    return out


def text_of(path: Path) -> str:
    """The visible text of an HTML page (tags stripped, whitespace collapsed)."""
    class Text(HTMLParser):
        def __init__(self):
            super().__init__()
            self.parts, self.skip = [], 0

        def handle_starttag(self, tag, attrs):
            self.skip += tag in ("script", "style")

        def handle_endtag(self, tag):
            self.skip -= tag in ("script", "style")

        def handle_data(self, data):
            if not self.skip:
                self.parts.append(data)

    parser = Text()
    parser.feed(path.read_text())
    return re.sub(r"\s+", " ", " ".join(parser.parts))


def test_every_documented_build_command_writes_where_the_dashboard_serves():
    """Issue 26 item 9: the Getting started page built the site into build/docs, the dashboard's
    /docs/ serves build/docs/html (404). Every docs build command the README and docs show must
    write where :data:`slingctl.dashboard.docsite.SITE` looks."""
    from slingctl.dashboard import docsite
    texts = [ROOT / "README.md", ROOT / "docs" / "conf.py", *sorted((ROOT / "docs").glob("*.md"))]
    served = docsite.SITE.relative_to(ROOT).as_posix()
    found = []
    for path in texts:
        for match in re.finditer(r"sphinx -W --keep-going -b html docs (\S+)", path.read_text()):
            found.append((path.name, match.group(1)))
    assert len(found) >= 3
    assert all(target == served for _, target in found), found
    assert served in docsite.BUILD_COMMAND


def test_every_page_is_built(site):
    missing = [page for page in PAGES if not (site / f"{page}.html").is_file()]
    assert not missing, f"pages not built: {missing}"
    assert len(LESSONS) == 5, f"expected five lessons: {LESSONS}"


def test_fmu_page_lists_every_variable_from_the_table(site):
    variables = read_variables(ROOT / "fmu_src" / "variables.h")
    html = (site / "fmu.html").read_text()
    tables = "".join(re.findall(r'<table class="[^"]*fmu-variables.*?</table>', html, re.S))
    rows = re.findall(r'<code class="docutils literal notranslate"><span class="pre">([^<]+)</span></code></p>\s*</td>', tables)
    assert sorted(rows) == sorted(v.name for v in variables), "the FMU page must list each variable once"
    text = text_of(site / "fmu.html")
    for v in variables:
        assert v.description in text, f"description of {v.name} missing"


def test_cli_page_is_the_parser_help(site):
    text = (site / "cli.html").read_text()
    parser = build_parser()
    commands = next(a for a in parser._actions if hasattr(a, "choices") and a.choices).choices
    for name, sub in commands.items():
        assert f'id="slingctl-{name}"' in text, f"no section for slingctl {name}"
        for action in sub._actions:
            for option in action.option_strings:
                assert option in text, f"slingctl {name} {option} not documented"


def test_api_page_documents_every_public_name(site):
    import slingctl

    html = (site / "api.html").read_text()
    for name in slingctl.__all__:
        module = f"slingctl.{slingctl._EXPORTS[name]}"     # where the lazy export lives
        assert f'id="{module}.{name}"' in html, f"{module}.{name} is not in the API reference"


def test_lessons_ran_with_every_solution_checked_right(site):
    for name in LESSONS:
        text = text_of(site / "lessons" / f"{name}.html")
        source = (ROOT / "docs" / "lessons" / f"{name}.md").read_text()
        exercises = source.count(":tags: [answer]")
        assert exercises >= 2, f"{name} has {exercises} exercises"
        assert text.count("NO ANSWER YET") == exercises, f"{name}: a check cell did not run"
        assert text.count("RIGHT:") == exercises, f"{name}: a solution was not checked right"
        assert "WRONG" not in text and "Traceback" not in text, f"{name}: a check failed"


def test_every_figure_of_a_lesson_is_shown(site):
    """Each code cell that draws (pyplot or a slingctl figure builder) leaves an image."""
    for name in LESSONS:
        source = (ROOT / "docs" / "lessons" / f"{name}.md").read_text()
        cells = re.findall(r"```\{code-cell\}.*?```", source, re.S)
        drawing = [c for c in cells if "plt.show()" in c or "display(fig)" in c]
        html = (site / "lessons" / f"{name}.html").read_text()
        images = re.findall(r'<img[^>]+src="(\.\./_images/[^"]+\.png)"', html)
        assert len(images) == len(drawing), f"{name}: {len(drawing)} figures drawn, {len(images)} shown"
        for image in images:
            assert (site / "lessons" / image).stat().st_size > 5000, f"{name}: {image} is empty"


def test_dashboard_serves_the_lessons_it_links(site, tmp_path):
    """The Teaching tab's link resolves on the dashboard's own server to the built lessons; a
    missing site answers 404 with the build command."""
    from flask import Flask

    from slingctl.dashboard import docsite, teachview

    server = Flask("dashboard")
    docsite.register(server, site)
    client = server.test_client()
    page = client.get(teachview.LESSONS_URL)
    assert page.status_code == 200
    assert "Lesson 1: the launch as a step response" in page.get_data(as_text=True)
    assert client.get(docsite.PREFIX + "_static/mathjax/tex-chtml.js").status_code == 200
    assert client.get(docsite.PREFIX + "no-such-page.html").status_code == 404

    empty = Flask("no docs")
    docsite.register(empty, tmp_path)
    missing = empty.test_client().get(teachview.LESSONS_URL)
    assert missing.status_code == 404 and "sphinx" in missing.get_data(as_text=True)


def test_no_page_references_an_outside_asset(site):
    """No <script src>, <link href>, <img src> or CSS url() points off the site."""
    outside = re.compile(r"""(?:<script[^>]+src|<link[^>]+href|<img[^>]+src|url\()\s*=?\s*["']?(https?:)?//""")
    offenders = [str(p.relative_to(site)) for p in site.rglob("*.html")
                 if outside.search(p.read_text())]
    offenders += [str(p.relative_to(site)) for p in site.rglob("*.css")
                  if re.search(r"url\(\s*['\"]?(https?:)?//", p.read_text())]
    assert not offenders, f"pages loading outside assets: {offenders}"


@pytest.fixture(scope="module")
def browser_page(site):
    with serve(site) as base, offline_page(base) as (page, blocked):
        yield base, page, blocked


def test_pages_render_in_chromium_offline(browser_page):
    base, page, blocked = browser_page
    errors = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    for name in PAGES:
        response = page.goto(f"{base}{name}.html", wait_until="networkidle")
        assert response.ok, f"{name}: HTTP {response.status}"
        heading = page.locator("article h1").first
        heading.wait_for(timeout=WAIT_MS)
        assert heading.inner_text().strip(), f"{name}: empty title"
        assert page.locator(".bd-sidebar-primary, .bd-header").count() > 0, f"{name}: no theme"
    assert not errors, f"JavaScript errors: {errors}"
    assert not blocked, f"pages asked for outside URLs: {blocked}"


def test_math_is_typeset_by_the_bundled_mathjax(browser_page):
    base, page, blocked = browser_page
    page.goto(f"{base}model.html", wait_until="networkidle")
    page.locator("mjx-container").first.wait_for(timeout=WAIT_MS)
    assert page.locator("mjx-container").count() > 10
    assert not blocked, f"MathJax asked for outside URLs: {blocked}"


def test_search_finds_damping_ratio(browser_page):
    base, page, blocked = browser_page
    page.goto(f"{base}search.html?q=damping+ratio", wait_until="networkidle")
    results = page.locator("#search-results ul.search li")
    results.first.wait_for(timeout=WAIT_MS)
    found = " ".join(results.all_inner_texts())
    assert "Metrics and conventions" in found, found
    assert "Lesson 2: poles and damping" in found, found
    assert not blocked, f"the search asked for outside URLs: {blocked}"
