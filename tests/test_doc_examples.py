"""Every example of the README and of every page of docs/ runs as written, at small sizes.

For each page (found by globbing, so a new page is checked as soon as it exists), in the
order the page gives them, in a scratch folder laid out as a clone is (``users/``,
``experiments/``, ``docs/``, ``tests/data/``):

- a ``yaml`` block holding a whole profile (``name:`` and ``responses:``) is written to
  NAME.yaml, as a reader who copies it would;
- each ``pwdsim`` command, the lines of ``sh`` blocks and the ``$ `` lines of transcripts
  (``console``, ``text`` or unmarked blocks), is run through the command line in-process,
  ``> FILE`` writing its output there; it must not raise, and it must exit 0, or 1 where
  the transcript shows an ``error:`` line, whose first one it must print as shown;
- each page's ``python`` blocks run in order, in one namespace, and must not raise.

"Small sizes": ``SMALLER`` below cuts the replicas, epochs, draws and sessions the examples
ask for, and the shipped sweep files' copies are cut to a few cells of two replicas; a
number an example prints may differ, what it runs may not. The few examples that cannot
run here are listed in ``SKIPPED``, each with the reason; a skip that no longer matches an
example fails, so the list cannot go stale.
"""

from __future__ import annotations

import re
import shlex
import shutil
import textwrap
import traceback
from dataclasses import dataclass
from pathlib import Path

import pytest
from conftest import ROOT
from typer.testing import CliRunner

from pwdsim.cli import app

PAGES = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md")])

#: Options whose values are cut, and the value each is cut to (never raised).
SMALLER = {"--seeds": 2, "--epochs": 2, "--draws": 100, "--sessions": 300}

#: Options added to a command that takes them when the example gives none: the defaults (100
#: replicas, 100 epochs) are the paper's sizes, not a quick check's.
ADDED = {"train": ["--seeds", "2", "--epochs", "2"], "compare": ["--seeds", "2", "--epochs", "2"],
         "plot": ["--seeds", "2", "--epochs", "2"], "table": ["--seeds", "2"],
         "recommend": ["--draws", "100"], "session": ["--trained-for", "2"]}

#: The same cuts in Python examples.
PYTHON_SMALLER = [(r"\bseeds=\d[\d_]*", "seeds=2"), (r"^REPLICAS = \d+", "REPLICAS = 2"),
                  (r"^EPISODES = [\d_]+", "EPISODES = 300")]

#: (page, the example's first words) -> why it does not run here.
SKIPPED = {
    ("profiles.md", "pwdsim validate rose.yaml"): "each shows one variant of the worked "
    "example's profile, described in the prose around it, not given whole",
    ("profiles.md", "pwdsim validate mrs-k.yaml"): "mrs-k's profile is described in the prose "
    "(a relevant rate of 0.95 in one cell), not given whole",
    ("profiles.md", "pwdsim table mrs-k.yaml mrs-k-copy.yaml"): "mrs-k-copy.yaml is the "
    "prose's copy of a profile the page does not give whole",
    ("profiles.md", "pwdsim show rose.yaml"): "rose.yaml is built up in the prose",
    ("logs.md", "pwdsim fit bad.csv"): "shows the message for a log with a mistake the prose "
    "describes; the log itself is not given",
    ("sweeps.md", "pwdsim sweep bad.yaml"): "shows the message for a sweep file with a mistake "
    "the prose describes; the file itself is not given",
    ("data.md", "pwdsim import mrs-k.csv"): "mrs-k.csv is a spreadsheet's export, shown in "
    "part below it",
    ("caregiver.md", "pwdsim validate mrs-k.yaml"): "the shipped moderate-caregiver with "
    "low_turns: 0.1, a change the prose describes",
    ("robot.md", "pwdsim validate bad2.policy.json"): "a policy file with a mistake the prose "
    "describes, not given whole",
    ("sweeps.md", "# sweep_on_slurm.py"): "needs a Slurm cluster and dask-jobqueue",
    ("README.md", "pwdsim serve"): "serves the page until Ctrl-C; tests/test_serve_api.py and "
    "test_serve_browser.py drive it",
    ("architecture.md", "@app.command"): "registers a command in the one app this process "
    "tests; tests/test_recipes.py follows the recipe on a copy of the package",
}


@dataclass
class Example:
    """One example: ``kind`` command, python or profile; ``line`` where its block starts."""

    kind: str
    line: int
    text: str
    shown_error: str | None = None
    stdout_to: str | None = None

    @property
    def head(self) -> str:
        return self.text.strip().splitlines()[0] if self.text.strip() else ""


def examples(page: Path) -> list[Example]:
    """The page's examples, in order."""
    text = page.read_text(encoding="utf-8")
    found = []
    for block in re.finditer(r"^( *)```(\w*)\n(.*?)^\1```", text, re.S | re.M):
        indent, tag, body = block.groups()
        body = textwrap.dedent(body) if indent else body  # a block inside a list item
        line = text[: block.start()].count("\n") + 1
        if tag == "python":
            found.append(Example("python", line, body))
        elif tag == "yaml":
            if re.search(r"^name: ", body, re.M) and re.search(r"^responses:", body, re.M):
                found.append(Example("profile", line, body))
        else:
            found += commands(body, line, tag)
    return found


def commands(body: str, line: int, tag: str) -> list[Example]:
    """The ``pwdsim`` commands of a block: ``$ `` lines with the output shown under each;
    in an ``sh`` block, every line that starts with ``pwdsim`` too."""
    found: list[Example] = []
    for raw in body.splitlines():
        if raw.startswith("$ "):
            command = raw[2:]
        elif tag == "sh" and re.match(r"(pip install \S+ && )?pwdsim ", raw):
            command = re.sub(r"^pip install \S+ && ", "", raw)
        else:
            if found and found[-1].shown_error is None and re.search(r"\berror: ", raw):
                found[-1].shown_error = raw.strip()
            continue
        if not command.startswith("pwdsim "):  # another program's line (printf ... | pwdsim)
            continue
        words = shlex.split(command, comments=True)  # as a shell reads it: '# ...' a comment
        stdout_to = None
        if len(words) > 2 and words[-2] == ">":
            words, stdout_to = words[:-2], words[-1]
        found.append(Example("command", line, shlex.join(words), stdout_to=stdout_to))
    return found


def skipped(page: Path, example: Example) -> str | None:
    for (name, start), reason in SKIPPED.items():
        if name == page.name and example.head.startswith(start):
            return reason
    return None


def smaller(words: list[str]) -> list[str]:
    words = list(words)
    for i, word in enumerate(words[:-1]):
        if word in SMALLER and words[i + 1].replace("_", "").isdigit():
            words[i + 1] = str(min(int(words[i + 1].replace("_", "")), SMALLER[word]))
    added = ADDED.get(words[0], [])
    sweep_plot = words[0] == "plot" and "--sweep" in words
    for option, value in zip(added[::2], added[1::2], strict=True):
        if option not in words and not sweep_plot and not (
                words[0] == "session" and "--policy" in words):
            words += [option, value]
    return words


def scratch(folder: Path) -> None:
    """A clone's layout, the sweep files cut to a few cells of two replicas of two epochs."""
    for name in ("users", "experiments", "docs", "tests/data"):
        shutil.copytree(ROOT / name, folder / name)
    for sweep in (folder / "experiments").glob("sweep-*.yaml"):
        text = sweep.read_text(encoding="utf-8")
        text = re.sub(r"seeds: \d+", "seeds: 2", text)
        text = re.sub(r"steps: \d+", "steps: 2", text)
        text = re.sub(r"copies: \d+", "copies: 1", text)
        text = re.sub(r"^settings:\n", "settings:\n  epochs: 2\n", text, flags=re.M)
        sweep.write_text(text, encoding="utf-8")


def first_error(output: str) -> str | None:
    return next((line.strip() for line in output.splitlines() if re.search(r"\berror: ", line)),
                None)


def same_error(shown: str, printed: str | None) -> bool:
    """The error line printed is the one shown, where ``...`` stands for any folder."""
    if printed is None:
        return False
    pattern = ".*".join(re.escape(part) for part in shown.split("..."))
    return re.fullmatch(pattern, printed) is not None


def run_command(example: Example, runner: CliRunner, folder: Path) -> str | None:
    """Run one command example; what went wrong, or None."""
    words = shlex.split(example.text)[1:]
    if not example.shown_error:  # an example of an error runs as written: it stops at once
        words = smaller(words)
    result = runner.invoke(app, words, catch_exceptions=True)
    if example.stdout_to:
        (folder / example.stdout_to).write_text(result.stdout, encoding="utf-8")
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        return "raised:\n" + "".join(traceback.format_exception(result.exception))[-2000:]
    expected = 1 if example.shown_error else 0
    if result.exit_code != expected:
        return f"exit {result.exit_code}, expected {expected}:\n{result.output[-1500:]}"
    if example.shown_error and not same_error(example.shown_error, first_error(result.output)):
        return (f"printed\n    {first_error(result.output)}\nwhere the page shows\n"
                f"    {example.shown_error}")
    return None


def run_python(code: str, where: str, namespace: dict) -> str | None:
    for pattern, replacement in PYTHON_SMALLER:
        code = re.sub(pattern, replacement, code, flags=re.M)
    try:
        exec(compile(code, where, "exec"), namespace)  # noqa: S102 - the docs' own examples
    except Exception:  # noqa: BLE001 - any failure of an example is the finding
        return "raised:\n" + traceback.format_exc()[-2000:]
    return None


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_every_example_on_the_page_runs(page, tmp_path, monkeypatch):
    scratch(tmp_path)
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    namespace: dict = {"__name__": "__main__"}
    failures = []
    for example in examples(page):
        if skipped(page, example):
            continue
        where = f"{page.name}:{example.line}"
        if example.kind == "profile":
            name = re.search(r"^name: (\S+)", example.text, re.M).group(1)
            (tmp_path / f"{name}.yaml").write_text(example.text, encoding="utf-8")
            continue
        if example.kind == "python":
            problem = run_python(example.text, where, namespace)
        else:
            problem = run_command(example, runner, tmp_path)
        if problem:
            failures.append(f"{where}: {example.head}\n  {problem}")
    assert not failures, "\n\n".join(failures)


def test_every_skip_names_an_example_that_is_there():
    pages = {p.name: p for p in PAGES}
    stale = [key for key in SKIPPED
             if key[0] not in pages
             or not any(e.head.startswith(key[1]) for e in examples(pages[key[0]]))]
    assert not stale, f"SKIPPED names examples no page has: {stale}"


def test_the_reader_finds_the_examples_of_a_page(tmp_path):
    """The parser itself, on a page written here: a transcript's error line is kept, an
    sh block's lines are commands, a profile is a profile, prose is nothing."""
    page = ("Some prose with `pwdsim train` in it.\n\n```console\n$ pwdsim validate a.yaml\n"
            "a.yaml:1:1: error: name: missing\n$ pwdsim show a.yaml\n```\n\n```sh\n"
            "pwdsim solve moderate # the optimum\npwdsim schema > s.json\n```\n\n```yaml\n"
            "name: a\ncognition: mci\nresponses: {}\n```\n\n```python\nimport pwdsim\n```\n")
    path = tmp_path / "page.md"
    path.write_text(page, encoding="utf-8")
    found = examples(path)
    assert [(e.kind, e.head) for e in found] == [
        ("command", "pwdsim validate a.yaml"), ("command", "pwdsim show a.yaml"),
        ("command", "pwdsim solve moderate"), ("command", "pwdsim schema"),
        ("profile", "name: a"), ("python", "import pwdsim")]
    assert found[0].shown_error == "a.yaml:1:1: error: name: missing"
    assert found[1].shown_error is None and found[3].stdout_to == "s.json"
    assert smaller(["train", "moderate", "--seeds", "1000"]) == [
        "train", "moderate", "--seeds", "2", "--epochs", "2"]
