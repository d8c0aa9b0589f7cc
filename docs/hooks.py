"""MkDocs hooks: the site's pages that are generated from the code.

* ``envs/index.md`` and one page ``envs/<id>.md`` per id of :data:`purl_gym.ENV_IDS`: the
  registered class's docstring, the spaces of ``gym.make(id)`` with the field names and
  meanings of :data:`purl_gym.envs.spaces.FIELD_DESCRIPTIONS` and
  :data:`purl_gym.robots.actions.ACTION_FIELDS`, ``max_episode_steps`` and the keyword
  arguments with their defaults from the constructor's signature;
* ``cli.md``: the ``--help`` of every parser of :func:`purl_gym.cli.build_parser`;
* placeholders ``<!-- purl-gym:NAME -->`` in hand-written pages, replaced by the generated
  block ``NAME`` of :data:`BLOCKS`.

A docstring that leaves a constructor keyword undocumented fails the build.
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import io
import os
import pathlib
import posixpath
import re
from collections.abc import Callable, Iterator
from typing import Any

import gymnasium as gym
import numpy as np

import purl_gym
from purl_gym.envs.disturbances import APPLIES_TO
from purl_gym.envs.spaces import FIELD_DESCRIPTIONS, OBSERVATION_FIELDS
from purl_gym.robots.actions import ACTION_FIELDS, ActionMapping

ENV_DIR = "envs"
ANIMATIONS = "../media/animations"
MK_FIGURE = "../media/figures/measures/mk_fig2_compliance_R2.png"
_PLACEHOLDER = re.compile(r"<!-- purl-gym:([a-z-]+) -->")
_SECTION = re.compile(r"^\*\*(.+?)\*\*\s*(.*)$")
_TABLE_RULE = re.compile(r"^=+(\s+=+)+\s*$")


# ------------------------------------------------------------------------- text helpers
def markdown_of_rest(text: str) -> str:
    """Inline reST of the docstrings as Markdown: ``code`` and Sphinx roles become code."""
    text = re.sub(r":[a-z]+:`~?([\w.]+)`", lambda m: f"`{m.group(1).split('.')[-1]}`"
                  if m.group(0).split("`")[1].startswith("~") else f"`{m.group(1)}`", text)
    return text.replace("``", "`")


def _drop_rest_tables(lines: list[str]) -> list[str]:
    """Remove reST simple tables (the generated tables replace them)."""
    out, rules = [], 0
    for line in lines:
        if _TABLE_RULE.match(line):
            rules = (rules + 1) % 3
            continue
        if rules == 0:
            text = line.removeprefix("(*) ")
            out.append(text[:1].upper() + text[1:] if text != line else line)
    return out


def docstring_sections(doc: str) -> tuple[str, dict[str, list[str]]]:
    """The summary line of a registered class's docstring and its ``**Heading**`` sections."""
    lines = inspect.cleandoc(doc).splitlines()
    sections: dict[str, list[str]] = {}
    current: list[str] = []
    for line in lines[1:]:
        match = _SECTION.match(line)
        if match:
            current = sections.setdefault(match.group(1), [])
            if match.group(2):
                current.append(match.group(2))
        else:
            current.append(line)
    return lines[0], {k: _drop_rest_tables(v) for k, v in sections.items()}


def definition_list(lines: list[str], names: Callable[[str], list[str]]
                    ) -> tuple[list[str], list[tuple[list[str], str]], list[str]]:
    """A docstring definition list: the prose before it, its entries ``(names, description)``
    and the prose after it.

    A line at column 0 that ``names`` splits into names starts an entry; indented lines
    describe it; any other line at column 0 is prose.
    """
    before: list[str] = []
    entries: list[tuple[list[str], list[str]]] = []
    after: list[str] = []
    for line in lines:
        if after or (entries and line.strip() and not line.startswith(" ") and not names(line)):
            after.append(line)
        elif line.startswith("    ") and entries:
            entries[-1][1].append(line.strip())
        elif line.strip() and names(line):
            entries.append((names(line), []))
        elif not entries:
            before.append(line)
    return before, [(n, " ".join(d)) for n, d in entries], after


def summary_of(doc: str) -> str:
    """The task summary of a class docstring's first line (after the ids), capitalised."""
    text = markdown_of_rest(inspect.cleandoc(doc).splitlines()[0].split(": ", 1)[-1])
    return text[:1].upper() + text[1:]


def _number(value: float) -> str:
    return np.format_float_positional(np.float32(value), trim="-")


def _bounds(values: np.ndarray) -> str:
    if np.all(values == values[0]):
        return _number(values[0])
    return ", ".join(_number(v) for v in values)


def _entries(start: int, size: int) -> str:
    return str(start) if size == 1 else f"{start}-{start + size - 1}"


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    cells = [header, tuple("---" for _ in header), *rows]
    return "\n".join("| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in cells)


# ------------------------------------------------------------------------- environments
@functools.cache
def made(env_id: str) -> gym.Env:
    """``gym.make(env_id)``, made once per build (closed by :func:`on_post_build`)."""
    return gym.make(env_id)


def _signature_defaults(cls: type) -> dict[str, Any]:
    """Keyword arguments and defaults of the constructor that ``cls``'s ``__init__`` reaches."""
    for klass in cls.__mro__:
        params = inspect.signature(klass.__init__).parameters
        if not any(p.kind is p.VAR_KEYWORD for p in params.values()):
            return {n: p.default for n, p in params.items() if n not in ("self", "task")}
    raise TypeError(f"{cls.__name__} forwards every keyword")


def _arguments_table(cls: type, entries: list[tuple[list[str], str]], fixed: dict) -> str:
    defaults = _signature_defaults(cls)
    documented = {n for names, _ in entries for n in names}
    missing = sorted(set(defaults) - documented)
    if missing:
        raise ValueError(f"{cls.__name__}'s docstring does not document {missing}")
    rows = []
    for names, text in entries:
        shown = [f"`{n}` = `{fixed[n]!r}` (registered)" if n in fixed else
                 f"`{n}` = `{defaults[n]!r}`" for n in names]
        rows.append(("<br>".join(shown), markdown_of_rest(text)))
    return _table(("keyword = default", "meaning"), rows)


def space_rows(space_name: str, space: gym.spaces.Box, fields: list[tuple[str, int, str]]
               ) -> list[tuple[str, ...]]:
    """Rows of a page's space table: one per field of ``space`` (name, size, meaning)."""
    rows, start = [], 0
    for name, size, meaning in fields:
        sl = slice(start, start + size)
        rows.append((f"`{space_name}`", _entries(start, size), name, _bounds(space.low[sl]),
                     _bounds(space.high[sl]), str(space.dtype), meaning))
        start += size
    if start != space.shape[0]:
        raise ValueError(f"{space_name}: fields cover {start} of {space.shape[0]} entries")
    return rows


SPACE_HEADER = ("space", "entries", "field", "low", "high", "dtype", "meaning")


def space_table(rows: list[tuple[str, ...]]) -> str:
    """The space table the tests read back: inside ``<div class="space-table">``."""
    return f'<div class="space-table" markdown>\n\n{_table(SPACE_HEADER, rows)}\n\n</div>'


def _purl_space_table(env: gym.Env, task: Any) -> str:
    obs = env.observation_space
    fields = [(f"`{n}`", s, FIELD_DESCRIPTIONS[n]) for n, s in OBSERVATION_FIELDS[task.name].items()]
    rows = space_rows("observation", obs["observation"], fields)
    goal = [(g, 1, "") for g in task.goal_fields]
    rows += space_rows("achieved_goal", obs["achieved_goal"], goal)
    rows += space_rows("desired_goal", obs["desired_goal"], goal)
    rows += space_rows("action", env.action_space, [("see the action table", 9, "")])
    return space_table(rows)


def _action_table(params: Any) -> str:
    maps = {kind: ActionMapping(params, kind) for kind in ACTION_FIELDS}
    header = ("entry", *(f'`control_type="{k}"`' for k in maps), *(f"{k}: value at +1" for k in maps))
    rows = [(str(i), *(f"`{ACTION_FIELDS[k][i]}`" for k in maps),
             *(_number(m.action_scale[i]) for m in maps.values()))
            for i in range(len(ACTION_FIELDS["joints"]))]
    return _table(header, rows)


def _summary_rows(env_id: str, env: gym.Env) -> list[tuple[str, str]]:
    spec = gym.spec(env_id)
    steps = spec.max_episode_steps
    rows = [("entry point", f"`{spec.entry_point}`"),
            ("registered keywords", f"`{spec.kwargs}`" if spec.kwargs else "none")]
    if steps is not None:
        rows.append(("`max_episode_steps`", f"{steps} ({steps * env.unwrapped.control_dt:g} s)"))
    rows += [("action space", _space_cell(env.action_space)),
             ("observation space", _space_cell(env.observation_space))]
    return rows


def _space_repr(space: gym.Space) -> str:
    if isinstance(space, gym.spaces.Dict):
        return "Dict(" + ", ".join(f"{k}: {_space_repr(s)}" for k, s in space.spaces.items()) + ")"
    return f"Box({space.shape}, {space.dtype})"


def _space_cell(space: gym.Space) -> str:
    if isinstance(space, gym.spaces.Dict):
        return "<br>".join(f"`{k}`: `{_space_repr(s)}`" for k, s in space.spaces.items())
    return f"`{_space_repr(space)}`"


def _purl_page(env_id: str) -> str:
    from purl_gym.scenarios import SCENARIOS

    env = made(env_id)
    u = env.unwrapped
    task, cls = u.task, type(u)
    _, sections = docstring_sections(cls.__doc__)
    spec_kwargs = gym.spec(env_id).kwargs
    terms = task.dense_terms if spec_kwargs.get("reward_type") == "dense" else task.sparse_terms
    scenarios = [f"`{s.name}` ({s.geometry})" for s in SCENARIOS.values() if s.task == task.scenario_task]
    rows = [*_summary_rows(env_id, env),
            ("reward terms", ", ".join(f"`{n}` x {w:g}" for n, w in terms)),
            ("success radius", f"{task.distance_threshold:g} m"),
            ("scenarios", ", ".join(scenarios) or "none"),
            ("disturbances", ", ".join(f"`{n}`" for n, tasks in APPLIES_TO.items()
                                       if task.name in tasks))]
    twins = [i for i in purl_gym.ENV_IDS if i != env_id and gym.spec(i).entry_point
             == gym.spec(env_id).entry_point]
    out = [f"# {env_id}", "", summary_of(cls.__doc__), "",
           f"![The planner policy in {env_id}]({ANIMATIONS}/{task.name}.gif)", "",
           "*The planner policy (`load_policy(\"planner\", env)`), one seeded episode "
           "(`python docs/make_media.py`).* Same task: "
           + ", ".join(f"[{t}]({t}.md)" for t in twins) + ".", "",
           _table(("fact", "value"), rows), ""]
    for name, body in sections.items():
        out += [f"## {name}", ""]
        if name == "Arguments":
            before, entries, after = definition_list(
                body, lambda s: re.findall(r"``(\w+)``", s) if s.startswith("``") else [])
            out += [markdown_of_rest("\n".join(before)), "", _arguments_table(cls, entries, spec_kwargs),
                    "", markdown_of_rest("\n".join(after))]
        else:
            out.append(markdown_of_rest("\n".join(body)))
        if name == "Action space":
            out += ["", f"Entries and their physical value at +1 (`{u.params.name}`; "
                    "`ACTION_FIELDS`, `action_scale`):", "", _action_table(u.params)]
        if name == "Observation space":
            out += ["", "Every entry of the spaces of `gym.make(\"" + env_id + "\")`:", "",
                    _purl_space_table(env, task)]
        out.append("")
    return "\n".join(out)


def _mk_page(env_id: str) -> str:
    from purl_gym.envs import mk_motion_pattern

    env = made(env_id)
    u = env.unwrapped
    cls = type(u)
    body = inspect.cleandoc(mk_motion_pattern.__doc__).split("\n\n")[1:]
    params = inspect.cleandoc(cls.__doc__).split("----------\n", 1)[1].splitlines()
    _, entries, _ = definition_list(params, lambda s: [s.strip()] if not s.startswith(" ") else [])
    k = u.harmonics
    coefficients = [f"`c{i}{j}`" for i in (1, 2) for j in range(2 * k + 1)]
    rows = space_rows("action", env.action_space,
                      [(c, 1, f"coefficient {c} = action x {_number(w)}")
                       for c, w in zip(coefficients, u.half_widths, strict=True)])
    rows += space_rows("observation", env.observation_space,
                       [("context", env.observation_space.shape[0], "(T / 22, k, admittance)")])
    out = [f"# {env_id}", "", summary_of(cls.__doc__), "",
           _table(("fact", "value"), [*_summary_rows(env_id, env), ("reward", f"`{u.reward_kind}`")]), "",
           f"![The MK robot's motion patterns]({MK_FIGURE})", "",
           "*The MK robot's paths and compliance ellipsoids at the paper's optima of Table 1, our "
           "model (cf. the paper's Fig. 2; `python docs/make_media.py`).*", "",
           "## Description", "", markdown_of_rest("\n\n".join(body)), "",
           f"## Spaces (default keywords: `table=None`, `harmonics={k}`)", "",
           space_table(rows), "",
           "## Arguments", "", _arguments_table(cls, entries, gym.spec(env_id).kwargs), "",
           "## Version history", "", f"`{env_id}` is the first version of this environment.", ""]
    return "\n".join(out)


def env_page(env_id: str) -> str:
    """The Markdown page of one registered id."""
    return _purl_page(env_id) if env_id.startswith("Purl") else _mk_page(env_id)


@functools.cache
def env_table(root: str = "") -> str:
    """One row per registered id: task, reward, episode length, space sizes, success.

    ``root`` is the path from the including page to the docs folder.
    """
    from purl_gym.envs.catalogue import describe

    def shown(value: Any, unit: str = "") -> str:
        return "-" if value is None else f"{value:g}{unit}" if isinstance(value, float) else str(value)

    rows = []
    for env_id in purl_gym.ENV_IDS:
        facts = describe(env_id)
        task = summary_of(type(made(env_id).unwrapped).__doc__)
        rows.append((f"[{env_id}]({root}{ENV_DIR}/{env_id}.md)", task, facts["reward_type"],
                     shown(facts["max_episode_steps"]),
                     f"{facts['observation_size']}/{shown(facts['goal_size'])}",
                     shown(facts["action_size"]), shown(facts["success_radius"], " m")))
    return _table(("id", "task", "reward", "max steps", "obs/goal", "action", "success radius"),
                  rows)


# ------------------------------------------------------------------------- command line
def _subparsers(parser: Any) -> dict[str, Any]:
    for action in parser._actions:
        if action.__class__.__name__ == "_SubParsersAction":
            return action.choices
    return {}


def cli_page() -> str:
    """``purl-gym --help`` and the ``--help`` of every command, from the argparse parsers."""
    from purl_gym.cli import COMMANDS, GROUP_HELP, build_parser

    out = ["# Command line", "",
           "Generated from the parsers of `purl_gym.cli` (`purl-gym COMMAND --help` prints the "
           "same). Every command takes `--json` and then prints its results as one JSON object "
           "on the last line.", "", "```text", build_parser([]).format_help().rstrip(), "```", ""]
    seen_groups = set()
    first = {}  # a group's commands together, where its first one is
    for words in COMMANDS:
        first.setdefault(words[0], len(first))
    for words in sorted(COMMANDS, key=lambda w: first[w[0]]):
        parser = build_parser(list(words))
        sub = _subparsers(parser)[words[0]]
        if len(words) == 2:
            if words[0] not in seen_groups:
                seen_groups.add(words[0])
                out += [f"## purl-gym {words[0]}", "", GROUP_HELP[words[0]], ""]
            sub = _subparsers(sub)[words[1]]
        heading = "###" if len(words) == 2 else "##"
        out += [f"{heading} purl-gym {' '.join(words)}", "", "```text", sub.format_help().rstrip(),
                "```", ""]
    return "\n".join(out)


@contextlib.contextmanager
def _columns(width: int) -> Iterator[None]:
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(width)
    try:
        yield
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old


# ------------------------------------------------------------------------- robot parameters
def robot_parameters(root: str = "") -> str:
    """Every constant of both parameter sets, with the meaning from the field docstrings
    (``root``: unused, the blocks' common signature)."""
    import griffe

    from purl_gym.parameters import PARAMETER_SETS

    cls = griffe.load("purl_gym.parameters")["RobotParameters"]
    sets = list(PARAMETER_SETS.values())
    rows = []
    for name in sets[0].as_dict():
        if name == "name":
            continue
        doc = cls.members[name].docstring
        values = [getattr(p, name) for p in sets]
        shown = [", ".join(f"{v:g}" for v in x) if isinstance(x, tuple) else f"{x:g}" for x in values]
        rows.append((f"`{name}`", *shown, doc.value if doc else ""))
    return _table(("parameter", *(f"`{p.name}`" for p in sets), "meaning"), rows)


def _figures(paper: str, root: str) -> str:
    """The PNGs ``python docs/make_media.py`` wrote for ``paper``, one image each."""
    folder = pathlib.Path(__file__).resolve().parent / "media" / "figures" / paper
    paths = sorted(folder.glob("*.png"))
    if not paths:
        raise FileNotFoundError(f"no figures in {folder}: run python docs/make_media.py")
    return "\n\n".join(f"![{p.stem}]({root}media/figures/{paper}/{p.name})" for p in paths)


BLOCKS: dict[str, Callable[[str], str]] = {
    "env-table": env_table,
    "robot-parameters": robot_parameters,
    "measure-figures": functools.partial(_figures, "measures"),
    "purl2-figures": functools.partial(_figures, "purl2"),
}
"""Generated blocks that hand-written pages include with ``<!-- purl-gym:NAME -->``."""


# ------------------------------------------------------------------------- MkDocs events
def on_config(config: Any) -> Any:
    """Put one nav entry per registered id under the nav's "Environments" section."""
    for entry in config["nav"]:
        if isinstance(entry, dict) and "Environments" in entry:
            entry["Environments"] += [{i: f"{ENV_DIR}/{i}.md"} for i in purl_gym.ENV_IDS]
    return config


def on_files(files: Any, config: Any) -> Any:
    """Add the generated pages."""
    from mkdocs.structure.files import File

    pages = {f"{ENV_DIR}/{i}.md": env_page(i) for i in purl_gym.ENV_IDS}
    with _columns(100), contextlib.redirect_stdout(io.StringIO()):
        pages["cli.md"] = cli_page()
    for uri, content in pages.items():
        files.append(File.generated(config, uri, content=content))
    return files


def on_post_build(config: Any) -> None:
    """Close the environments the pages were generated from."""
    for env_id in purl_gym.ENV_IDS:
        made(env_id).close()
    made.cache_clear()


def on_page_markdown(markdown: str, page: Any, **_: Any) -> str:
    """Replace the ``<!-- purl-gym:NAME -->`` placeholders by their generated blocks."""
    depth = posixpath.dirname(page.file.src_uri).count("/") + bool(posixpath.dirname(page.file.src_uri))
    return _PLACEHOLDER.sub(lambda m: BLOCKS[m.group(1)]("../" * depth), markdown)
