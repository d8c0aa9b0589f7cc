"""The documentation site: it builds with warnings as errors, every registered id has a page
whose space table is the one of ``gym.make(id)``, and the code cites the docs' paper pages."""

from __future__ import annotations

import html.parser
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import purl_gym

ROOT = pathlib.Path(__file__).resolve().parents[1]


class _SpaceTables(html.parser.HTMLParser):
    """The cell texts of the rows inside ``<div class="space-table">``."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[list[str]] = []
        self._depth = 0
        self._cell: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "div" and (self._depth or ("class", "space-table") in attrs):
            self._depth += 1
        elif self._depth and tag == "tr":
            self.rows.append([])
        elif self._depth and tag == "td":
            self._cell = []

    def handle_endtag(self, tag: str) -> None:
        if tag == "div" and self._depth:
            self._depth -= 1
        elif tag == "td" and self._cell is not None:
            self.rows[-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)


def space_table(page: str) -> list[list[str]]:
    """The data rows of a page's space table: space, entries, field, low, high, dtype, meaning."""
    parser = _SpaceTables()
    parser.feed(page)
    return [row for row in parser.rows if row]


def _values(cell: str, size: int) -> np.ndarray:
    values = [float(v) for v in cell.split(",")]
    return np.float32(values * size if len(values) == 1 else values)


def check_space_table(page: str, env: gym.Env) -> None:
    """Assert that the page's space table covers every entry of the env's spaces exactly, with
    their bounds and dtype."""
    obs = env.observation_space
    boxes = dict(obs.spaces) if isinstance(obs, gym.spaces.Dict) else {"observation": obs}
    boxes["action"] = env.action_space
    covered: dict[str, list[int]] = {name: [] for name in boxes}
    rows = space_table(page)
    assert rows, "the page has no space table"
    for space, entries, _field, low, high, dtype, _meaning in rows:
        box = boxes[space]
        first, _, last = entries.partition("-")
        sl = slice(int(first), int(last or first) + 1)
        size = sl.stop - sl.start
        np.testing.assert_array_equal(_values(low, size), box.low[sl], err_msg=f"{space}[{entries}] low")
        np.testing.assert_array_equal(_values(high, size), box.high[sl], err_msg=f"{space}[{entries}] high")
        assert dtype == str(box.dtype), (space, entries)
        covered[space] += range(sl.start, sl.stop)
    for name, box in boxes.items():
        assert covered[name] == list(range(box.shape[0])), f"{name}: entries {covered[name]}"


def registered_ids() -> list[str]:
    """Every id registered with an entry point in purl_gym, whether or not it is in ENV_IDS."""
    return [i for i, spec in gym.registry.items()
            if isinstance(spec.entry_point, str) and spec.entry_point.startswith("purl_gym")]


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    """The site, built by ``mkdocs build --strict`` (a warning fails the build)."""
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "OMP_NUM_THREADS": "1"}
    result = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q",
                             "-f", str(ROOT / "mkdocs.yml"), "-d", str(out)],
                            cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return out


def _page(site: pathlib.Path, env_id: str) -> str:
    path = site / "envs" / env_id / "index.html"
    assert path.is_file(), f"no page for {env_id}"
    return path.read_text()


def test_every_registered_id_has_a_page_with_the_spaces_of_gym_make(site):
    ids = registered_ids()
    assert set(purl_gym.ENV_IDS) <= set(ids) and len(ids) == len(purl_gym.ENV_IDS) == 9
    for env_id in ids:
        env = gym.make(env_id)
        try:
            check_space_table(_page(site, env_id), env)
        finally:
            env.close()


def test_every_task_page_lists_the_disturbances_that_apply(site):
    from purl_gym.envs.disturbances import APPLIES_TO

    for env_id in (i for i in purl_gym.ENV_IDS if i.startswith("Purl")):
        env = gym.make(env_id)
        task = env.unwrapped.task_name
        env.close()
        row = re.search(r"<td>disturbances</td>\s*<td>(.*?)</td>", _page(site, env_id))
        assert row, f"{env_id}: no disturbances row"
        listed = re.findall(r"<code>([\w-]+)</code>", row.group(1))
        assert listed == [name for name, tasks in APPLIES_TO.items() if task in tasks], env_id


def test_the_check_catches_a_wrong_bound_and_a_missing_page(site, tmp_path):
    page = _page(site, "PurlReach-v0")
    env = gym.make("PurlReach-v0")
    try:
        # lift_height's bounds are (-1, 3): a page that says otherwise fails.
        wrong = re.sub(r"(<code>lift_height</code></td>\s*<td>)-1<", r"\g<1>-2<", page)
        assert wrong != page
        with pytest.raises(AssertionError, match="low"):
            check_space_table(wrong, env)
        # A page without lift_height's row leaves observation entry 2 uncovered.
        missing = re.sub(r"<tr>\s*<td><code>observation</code></td>\s*<td>2</td>.*?</tr>", "", page,
                         count=1, flags=re.S)
        assert len(space_table(missing)) == len(space_table(page)) - 1
        with pytest.raises(AssertionError, match="observation: entries"):
            check_space_table(missing, env)
    finally:
        env.close()
    with pytest.raises(AssertionError, match="no page"):
        _page(tmp_path, "PurlReach-v0")


def test_the_cli_page_has_every_command(site):
    from purl_gym.cli import COMMANDS

    page = (site / "cli" / "index.html").read_text()
    for words in COMMANDS:
        assert f"usage: purl-gym {' '.join(words)}" in page, words
    # each group's commands are headed under that group, not under the group before them
    headings = re.findall(r"<h([23])[^>]*>purl-gym ([\w -]+?)<", page)
    group = None
    for level, name in headings:
        if level == "2":
            group = name
        else:
            assert name.split()[0] == group, f"{name} is under purl-gym {group}"
    assert sum(level == "3" for level, _ in headings) == sum(len(w) == 2 for w in COMMANDS)


def _sections(paper: str) -> set[str]:
    text = (ROOT / "docs" / "papers" / f"{paper}.md").read_text()
    return set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", text, re.M))


def test_citations_name_sections_of_the_paper_pages():
    sections = {p: _sections(p) for p in ("purl2", "measures")}
    files = subprocess.run(["git", "ls-files", "*.py", "*.md"], cwd=ROOT, capture_output=True,
                           text=True, check=True).stdout.split()
    cited = 0
    for name in files:
        if name == "tests/test_docs.py":  # this file names the patterns it looks for
            continue
        for n, line in enumerate((ROOT / name).read_text().splitlines(), 1):
            assert not re.search(r"purl2-paper|measures-paper|\bspec (section|§|\d)", line), \
                f"{name}:{n} cites a document outside the repository"
            for paper in re.findall(r"docs/papers/(purl2|measures)\.md", line):
                for number in re.findall(r"§(\d+(?:\.\d+)?)", line):
                    assert number in sections[paper], f"{name}:{n}: no §{number} in {paper}.md"
                    cited += 1
    assert cited > 50


class _PageText(html.parser.HTMLParser):
    """The texts of a page's table cells and paragraphs, and the formulas KaTeX renders
    (the ``arithmatex`` elements)."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.cells: list[str] = []
        self.paragraphs: list[str] = []
        self.formulas: list[str] = []
        self.scripts: list[str] = []
        self._open: list[tuple[str, list[str], list[str]]] = []  # (tag, target, parts)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        classes = (dict(attrs).get("class") or "").split()
        if tag == "script" and dict(attrs).get("src"):
            self.scripts.append(dict(attrs)["src"] or "")
        if tag in ("td", "th"):
            self._open.append((tag, self.cells, []))
        elif tag == "p":
            self._open.append((tag, self.paragraphs, []))
        elif tag in ("span", "div") and "arithmatex" in classes:
            self._open.append((tag, self.formulas, []))

    def handle_endtag(self, tag: str) -> None:
        for k in range(len(self._open) - 1, -1, -1):
            if self._open[k][0] == tag:
                _, target, parts = self._open.pop(k)
                target.append("".join(parts))
                break

    def handle_data(self, data: str) -> None:
        for _, _, parts in self._open:
            parts.append(data)


def _pages(site: pathlib.Path) -> dict[str, _PageText]:
    pages = {}
    for path in sorted(site.rglob("*.html")):
        parser = _PageText()
        parser.feed(path.read_text())
        pages[str(path.relative_to(site))] = parser
    return pages


def test_tables_show_no_escaped_pipe_and_paragraphs_hold_no_list(site):
    pages = _pages(site)
    assert len(pages) > 20
    assert sum(len(page.cells) for page in pages.values()) > 500
    for name, page in pages.items():
        for cell in page.cells:
            assert "\\|" not in cell, f"{name}: a table cell shows a literal \\| ({cell!r})"
        for text in page.paragraphs:
            marker = re.search(r"\n\s*([*+-]|\d+\.) \S", text)
            assert not marker, f"{name}: a list item inside a paragraph ({text[:200]!r})"


def test_the_checks_catch_an_escaped_pipe_and_a_list_in_a_paragraph():
    page = _PageText()
    page.feed("<table><tr><td><code>a \\| b</code></td></tr></table>"
              "<p>the inverse\n* <strong>Half-track.</strong> from</p>")
    assert page.cells == ["a \\| b"] and re.search(r"\n\s*([*+-]|\d+\.) \S", page.paragraphs[0])


def test_equations_are_math_rendered_by_the_shipped_katex(site):
    pages = _pages(site)
    formulas = {name: page.formulas for name, page in pages.items() if page.formulas}
    for name in ("papers/purl2/index.html", "measures/index.html"):
        assert len(formulas.get(name, [])) >= 5, name
    for name, page in pages.items():
        assert not [s for s in page.scripts if "//" in s], f"{name} loads a script from elsewhere"
    for asset in ("assets/katex/katex.min.js", "assets/katex/katex.min.css",
                  "assets/katex/contrib/auto-render.min.js", "assets/katex/fonts/KaTeX_Main-Regular.woff2"):
        assert (site / asset).is_file(), asset
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed: the formulas are not parsed by KaTeX here")
    tex = [f.strip()[2:-2] for found in formulas.values() for f in found]
    script = ("const katex = require(process.argv[1]); const bad = [];"
              "for (const t of JSON.parse(require('fs').readFileSync(0, 'utf8'))) {"
              " try { katex.renderToString(t, {throwOnError: true, displayMode: true}); }"
              " catch (e) { bad.push(t + ': ' + e.message); } }"
              "console.log(JSON.stringify(bad));")
    result = subprocess.run([node, "-e", script, str(ROOT / "docs/assets/katex/katex.min.js")],
                            input=json.dumps(tex), capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout) == [], "KaTeX cannot render these formulas"


def test_the_home_page_s_id_table_says_what_purl_gym_list_says(site, capsys):
    from purl_gym.cli import main

    assert main(["list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["environments"]
    page = (site / "index.html").read_text()
    table = page[page.index("<table>"):page.index("</table>")]
    rows = [[re.sub(r"<[^>]+>", "", cell).strip() for cell in re.findall(r"<td>(.*?)</td>", row, re.S)]
            for row in re.findall(r"<tr>(.*?)</tr>", table, re.S)]
    rows = [row for row in rows if row]
    assert [row[0] for row in rows] == [r["id"] for r in listed]
    for row, facts in zip(rows, listed, strict=True):
        none = "-"
        assert row[2:6] == [facts["reward_type"], str(facts["max_episode_steps"]),
                            f"{facts['observation_size']}/{facts['goal_size'] or none}",
                            str(facts["action_size"])], facts["id"]
