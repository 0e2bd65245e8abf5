"""The fuzz stage of every reader but `validate`'s (which tests/test_fuzz.py covers) and of every
route of `pwdsim serve`: a checked-in corpus of the odd and hostile inputs found so far
(tests/data/fuzz/: logs, tables, request bodies), the large ones made here (too big to keep),
and random inputs from hypothesis. Whatever comes in: `fit` and `import` exit 0 or 1 with one
``FILE:LINE:COL: error: ...`` (or ``FILE: error: ...``) line per problem and no traceback; the
library raises only its own errors; the server answers every request with a JSON status from
400 to 507 or 200, never 500. Each case runs in a thread that must return within ``HANG``
seconds: a hang fails, a slow case does not (no timing is asserted)."""

from __future__ import annotations

import json
import re
import shutil
import threading
from pathlib import Path

import pytest
from conftest import ROOT, examples
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from pwdsim.cli import app
from pwdsim.data.logs import COLUMNS, LogError, read_log
from pwdsim.data.spreadsheet import import_table
from pwdsim.errors import PwdsimError
from pwdsim.profiles.builtin import builtin_profiles
from pwdsim.sim.settings import Settings

CORPUS = ROOT / "tests" / "data" / "fuzz"
RATES = Settings().rates
#: Seconds within which one case must return: a hang fails, slowness does not.
HANG = 60
SETTINGS = settings(max_examples=examples(40), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.function_scoped_fixture])
#: One line of a reader's error output.
LINE = re.compile(r"^(?:(?P<file>.+?)(?::[0-9]+:[0-9]+)?: )?(?:error|warning): \S.*$")
#: What the server may answer: success, a bad request, a refusal, not found, a conflict, too
#: large, a write error. Never 500.
STATUSES = {200, 400, 403, 404, 409, 413, 507}


def _returns(function, *args, **kwargs):
    """``function(*args, **kwargs)`` in a thread; fails the test if it has not returned
    within HANG seconds; re-raises what it raised."""
    box: dict = {}

    def target():
        try:
            box["value"] = function(*args, **kwargs)
        except BaseException as exc:  # noqa: BLE001 -- handed back to the test
            box["error"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(HANG)
    assert not thread.is_alive(), f"{getattr(function, '__name__', function)} hung"
    if "error" in box:
        raise box["error"]
    return box["value"]


# ---- readers -------------------------------------------------------------------------------------

def _generated(tmp_path: Path) -> dict[str, Path]:
    """The large cases, made here: a field over csv's limit, a line without end, deep JSON."""
    header = ",".join(COLUMNS)
    made = {
        "long-field.csv": f'{header}\n"{"x" * 140_000}",1,1,high,1.0,easy,true,relevant\n',
        "no-line-break.csv": f"{header}\n" + "a" * (1 << 20),
        "deep.jsonl": "[" * 100_000 + "]" * 100_000 + "\n",
        "table-long-field.csv": ("engagement,difficulty,relevant,irrelevant\n"
                                 f"high,{'y' * 140_000},0.1,0.1\n"),
    }
    paths = {}
    for name, text in made.items():
        paths[name] = tmp_path / name
        paths[name].write_text(text, encoding="utf-8")
    return paths


def _corpus(kind: str) -> list[Path]:
    return sorted((CORPUS / kind).iterdir())


def _cli(*args) -> object:
    result = _returns(CliRunner().invoke, app, [str(a) for a in args])
    assert result.exit_code in (0, 1), (result.exit_code, result.output)
    assert result.exception is None or isinstance(result.exception, SystemExit), \
        repr(result.exception)
    assert "Traceback" not in result.stderr, result.stderr
    return result


def _fit(path: Path, out: Path):
    result = _cli("fit", path, "--name", "fuzz", "--cognition", "mci", "--out", out, "--force")
    if result.exit_code == 1:
        lines = result.stderr.splitlines()
        assert lines and all(LINE.match(line) for line in lines), result.stderr
        assert str(path) in lines[0], lines[0]
    return result


def _import(path: Path, out: Path):
    result = _cli("import", path, "--name", "fuzz", "--cognition", "mci", "--out", out,
                  "--force")
    if result.exit_code == 1:
        lines = result.stderr.splitlines()
        assert lines and all(LINE.match(line) for line in lines), result.stderr
        assert len(lines) <= 21  # at most 20 problems and a count of the rest
    return result


@pytest.mark.parametrize("path", _corpus("logs"), ids=lambda p: p.name)
def test_fit_on_the_corpus_of_logs(tmp_path, path):
    _fit(path, tmp_path / "out.yaml")


@pytest.mark.parametrize("path", _corpus("tables"), ids=lambda p: p.name)
def test_import_on_the_corpus_of_tables(tmp_path, path):
    _import(path, tmp_path / "out.yaml")


def test_fit_and_import_on_the_large_cases(tmp_path):
    for name, path in _generated(tmp_path).items():
        result = (_import if name.startswith("table") else _fit)(path, tmp_path / "out.yaml")
        assert result.exit_code == 1, (name, result.stderr)


def test_the_corpus_reads_as_the_issue_says(tmp_path):
    """The corpus's named cases keep their promises: CR-only and upper-case logs are read,
    the open quote is at line 3, odd digits are refused."""
    def rows(name):
        return list(read_log(CORPUS / "logs" / name, RATES).rows())

    assert len(rows("cr-only.csv")) == 2 and len(rows("upper-case-header.csv")) == 1
    assert len(rows("upper-keys.jsonl")) == 1
    for name, where in (("open-quote-line-3.csv", ":3:16:"), ("arabic-turn.csv", ":2:3:"),
                        ("underscore-turn.csv", ":2:3:"), ("underscore-rate.csv", ":2:5:")):
        with pytest.raises(LogError) as caught:
            rows(name)
        assert where in caught.value.lines()[0], (name, caught.value.lines())
    with pytest.raises(PwdsimError) as caught:
        import_table(CORPUS / "tables" / "open-quote-line-3.csv", "k", "mci")
    assert ":3:6:" in caught.value.lines()[0]


LOG_TOKENS = [",", ";", "\n", "\r", "\r\n", '"', '""', " ", "\t", "\v", "\x00", "\ufeff", "é",
              "١", "_", "0", "1", "2", "0.4", "0,4", "1.0", "0.7", "1e400", "nan", "-1",
              *COLUMNS, "PERSON", "true", "false", "yes", "high", "medium", "low", "easy",
              "moderate", "difficult", "relevant", "irrelevant", "none", "ann", "{", "}", "[",
              "]", ":", "null"]
TEXTS = st.lists(st.sampled_from(LOG_TOKENS) | st.text(max_size=4), max_size=120).map("".join)
HEADED = st.tuples(st.sampled_from([",".join(COLUMNS) + "\n", ";".join(COLUMNS) + "\r",
                                    "engagement,difficulty,relevant,irrelevant\n", ""]),
                   TEXTS).map("".join)


@SETTINGS
@given(text=HEADED, suffix=st.sampled_from([".csv", ".jsonl"]))
def test_random_logs_give_a_log_error_or_rows(tmp_path_factory, text, suffix):
    path = tmp_path_factory.mktemp("log") / f"log{suffix}"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    try:
        _returns(lambda: list(read_log(path, RATES).rows()))
    except LogError as exc:
        (line,) = exc.lines()
        assert LINE.match(line) and line.startswith(str(path)), line


@SETTINGS
@given(text=HEADED)
def test_random_tables_give_a_profile_error_or_a_profile(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("table") / "t.csv"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    try:
        _returns(import_table, path, "k", "mci")
    except PwdsimError as exc:
        assert all(LINE.match(line) for line in exc.lines()), exc.lines()


@settings(SETTINGS, max_examples=examples(15))
@given(data=st.binary(max_size=400), suffix=st.sampled_from([".csv", ".jsonl"]))
def test_random_bytes_through_fit(tmp_path_factory, data, suffix):
    folder = tmp_path_factory.mktemp("fit")
    (folder / f"log{suffix}").write_bytes(data)
    _fit(folder / f"log{suffix}", folder / "out.yaml")


# ---- the server's routes -----------------------------------------------------------------------

ROUTES = ("open", "check", "save", "new", "recommend", "train")


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    pytest.importorskip("starlette")
    pytest.importorskip("ruamel.yaml")
    import warnings

    from pwdsim.serve.app import create_app

    folder = tmp_path_factory.mktemp("served")
    shutil.copy(builtin_profiles()["mci"], folder / "mci.yaml")
    (folder / "big.yaml").write_text("list: [" + ", ".join(["1"] * 300_000) + "]\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from starlette.testclient import TestClient
    client = TestClient(create_app(folder, "t"), base_url="http://127.0.0.1:8765",
                        headers={"x-pwdsim-token": "t", "content-type": "application/json"})
    return client, folder


def _answer(client, route: str, body: bytes):
    response = _returns(client.post, f"/api/{route}", content=body)
    assert response.status_code in STATUSES, (route, response.status_code, response.text[:300])
    if response.status_code != 403:
        response.json()  # every answer of the API is JSON
    return response


@pytest.mark.parametrize("path", _corpus("api"), ids=lambda p: p.name)
def test_every_route_on_the_corpus_of_requests(served, path):
    client, _ = served
    route = path.name.split("--")[0]
    assert route in ROUTES
    answer = _answer(client, route, path.read_bytes())
    assert answer.status_code != 200 or route in ("check", "recommend"), answer.text[:300]


def test_every_route_on_the_large_requests(served):
    client, _ = served
    for route in ROUTES:
        for body in (b"[" * 100_000 + b"]" * 100_000, b'{"path": "' + b"a" * 5000 + b'.yaml"}',
                     b" " * (2 << 20)):
            assert _answer(client, route, body).status_code != 200
        _answer(client, route, json.dumps({"path": "big.yaml", "text": "x" * 1_000_000,
                                           "name": "x", "from": "mci"}).encode())
    answer = _answer(client, "open", b'{"path": "big.yaml"}')
    messages = [d["message"] for f in answer.json()["validation"]["files"]
                for d in f["diagnostics"]]
    assert any("holds more than" in m for m in messages), messages


JSON = st.recursive(st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False)
                    | st.text(max_size=20),
                    lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.sampled_from(["path", "text", "edits", "sha256",
                                                       "mtime_ns", "name", "from"])
                                      | st.text(max_size=8), inner, max_size=6),
                    max_leaves=20)
PATHS = st.sampled_from(["mci.yaml", "nosuch.yaml", "big.yaml", "../x.yaml", "\ud800.yaml",
                         "a" * 300 + ".yaml", "x.txt", "", "mci.yaml/", "./mci.yaml"])
EDIT_KEYS = st.sampled_from(["name", "description", "clinical.mmse",
                             "responses.high.easy.relevant", "responses.low.difficult.none",
                             "nosuch"])
SHAPED = st.fixed_dictionaries({"path": PATHS, "name": st.text(max_size=10),
                                "from": st.sampled_from(["mci", "x"]),
                                "text": st.text(max_size=60) | st.just("name: x\n"),
                                "edits": st.dictionaries(EDIT_KEYS, st.none() | st.text(max_size=6),
                                                         max_size=3),
                                "sha256": st.text(max_size=4), "mtime_ns": st.text("0123456789-",
                                                                                  max_size=4)})


@settings(SETTINGS, max_examples=examples(60))
@given(route=st.sampled_from(ROUTES[:-1]), body=JSON | SHAPED)
def test_random_requests_never_get_a_500(served, route, body):
    client, folder = served
    _answer(client, route, json.dumps(body).encode())
    for made in folder.iterdir():  # a /api/new that succeeded: keep the folder small
        if made.name not in ("mci.yaml", "big.yaml") and made.is_file():
            made.unlink()


@settings(SETTINGS, max_examples=examples(20))
@given(route=st.sampled_from(ROUTES), body=st.binary(max_size=200))
def test_random_bytes_to_every_route_never_get_a_500(served, route, body):
    client, _ = served
    _answer(client, route, body)
