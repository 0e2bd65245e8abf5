"""`pwdsim serve` under attack: concurrent saves are serialised (of 20 from one opened state
exactly one is told "saved", and its bytes are the file's), odd names and bodies are a 400 with
the reason (never a 500), FIFOs and huge files are refused unread, a write error is not called
"already exists", and every answer carries the hardening headers (docs/serve.md)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import threading
import tracemalloc

import pytest

from pwdsim.profiles.builtin import builtin_profiles

pytest.importorskip("starlette")
pytest.importorskip("ruamel.yaml")

from pwdsim.serve import api  # noqa: E402
from pwdsim.profiles.inputs import json_depth  # noqa: E402
from pwdsim.serve.app import CSP, create_app  # noqa: E402

TOKEN = "test-token"
HOST = "127.0.0.1:8765"
#: Seconds after which a request that has not come back is a hang (never a speed check).
HANG = 60


def _client(folder, **headers):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from starlette.testclient import TestClient
    return TestClient(create_app(folder, TOKEN), base_url=f"http://{HOST}",
                      headers={"x-pwdsim-token": TOKEN, "content-type": "application/json",
                               **headers})


@pytest.fixture
def folder(tmp_path):
    shutil.copy(builtin_profiles()["mci"], tmp_path / "mci.yaml")
    return tmp_path


@pytest.fixture
def client(folder):
    return _client(folder)


def _in_thread(function, *args, **kwargs):
    """``function(*args, **kwargs)`` in a thread, failing the test if it has not returned
    after HANG seconds."""
    out = {}

    def target():
        out["value"] = function(*args, **kwargs)

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(HANG)
    assert not thread.is_alive(), f"{function.__name__} hung"
    return out["value"]


# ---- lost updates --------------------------------------------------------------------------------

def _opened(client, path="mci.yaml"):
    response = client.post("/api/open", json={"path": path})
    assert response.status_code == 200, response.text
    return response.json()


def test_twenty_concurrent_saves_from_one_opened_state_save_exactly_one(folder):
    """Each save of the 20 starts at a barrier with the same sha256 and mtime and its own
    description; exactly one is told 200, the 19 others 409, and the file holds the one
    told so (checked over 3 rounds, each from the state the last one left)."""
    client = _client(folder)
    for _ in range(3):
        view = _opened(client)
        barrier = threading.Barrier(20)
        answers = [None] * 20

        def save(k, barrier=barrier, answers=answers, view=view):
            barrier.wait()
            answers[k] = client.post("/api/save", json={
                "path": "mci.yaml", "text": view["text"], "sha256": view["sha256"],
                "mtime_ns": view["mtime_ns"], "edits": {"description": f"edit number {k}"}})

        threads = [threading.Thread(target=save, args=(k,)) for k in range(20)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(HANG)
        codes = sorted(a.status_code for a in answers)
        assert codes == [200] + [409] * 19, codes
        (winner,) = [k for k, a in enumerate(answers) if a.status_code == 200]
        assert (folder / "mci.yaml").read_text() == answers[winner].json()["text"]
        assert f"edit number {winner}" in (folder / "mci.yaml").read_text()


def test_saves_in_the_library_are_serialised_too(folder):
    """The same race one level down (``api.save``, no HTTP), where nothing else slows it."""
    view = api.open_profile(folder, {"path": "mci.yaml"})
    barrier = threading.Barrier(20)
    told = [None] * 20

    def save(k):
        barrier.wait()
        try:
            api.save(folder, {"path": "mci.yaml", "text": view["text"], "sha256": view["sha256"],
                              "mtime_ns": view["mtime_ns"], "edits": {"description": f"k{k}"}})
            told[k] = "saved"
        except api.Conflict:
            told[k] = "conflict"

    threads = [threading.Thread(target=save, args=(k,)) for k in range(20)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(HANG)
    assert told.count("saved") == 1 and told.count("conflict") == 19
    assert f"k{told.index('saved')}" in (folder / "mci.yaml").read_text()


LOCKER = """
import sys
from pathlib import Path
from pwdsim.results.atomic import locked
with locked(Path(sys.argv[1])):
    print("locked", flush=True)
    sys.stdin.readline()
"""


def test_another_process_holding_the_files_lock_holds_a_save_back(folder):
    """The advisory lock is across processes: a save waits while another process holds it
    (it cannot have finished before the holder lets go), then goes through."""
    view = api.open_profile(folder, {"path": "mci.yaml"})
    with subprocess.Popen([sys.executable, "-c", LOCKER, str(folder / "mci.yaml")],
                          stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                          env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}) as holder:
        try:
            assert holder.stdout.readline().strip() == "locked"
            done = threading.Event()

            def save():
                api.save(folder, {"path": "mci.yaml", "text": view["text"],
                                  "sha256": view["sha256"], "mtime_ns": view["mtime_ns"],
                                  "edits": {"description": "later"}})
                done.set()

            thread = threading.Thread(target=save, daemon=True)
            thread.start()
            assert not done.wait(1.0), "saved while another process held the lock"
            holder.stdin.write("\n")
            holder.stdin.flush()
            assert done.wait(HANG)
        finally:
            holder.kill()
    assert "later" in (folder / "mci.yaml").read_text()


def test_a_save_overwritten_as_it_lands_is_not_told_saved(folder, monkeypatch):
    """An editor (which takes no lock) writing between the rename and the read-back: the save
    is a conflict, and the editor's text stays."""
    import pwdsim.results.atomic as atomic

    view = api.open_profile(folder, {"path": "mci.yaml"})
    real = atomic.write_atomic

    def then_an_editor(path, data, **kwargs):
        real(path, data, **kwargs)
        path.write_text("name: the editor's\n")

    monkeypatch.setattr(atomic, "write_atomic", then_an_editor)
    with pytest.raises(api.Conflict):
        api.save(folder, {"path": "mci.yaml", "text": view["text"], "sha256": view["sha256"],
                          "mtime_ns": view["mtime_ns"], "edits": {"description": "mine"}})
    assert (folder / "mci.yaml").read_text() == "name: the editor's\n"


# ---- names and bodies ------------------------------------------------------------------------------

def _post(client, route, body: str):
    return client.post(route, content=body.encode("utf-8"))


@pytest.mark.parametrize("route,key", [("/api/open", "path"), ("/api/check", "path"),
                                       ("/api/save", "path")])
def test_a_name_too_long_is_a_400_with_the_reason(client, route, key):
    body = {"path": "a" * 300 + ".yaml", "text": "", "sha256": "", "mtime_ns": "1"}
    response = client.post(route, json=body)
    assert response.status_code == 400, response.text
    assert "too long" in response.json()["error"]


def test_a_new_profile_with_a_name_too_long_is_a_400(client, folder):
    response = client.post("/api/new", json={"name": "a" * 251, "from": "mci"})
    assert response.status_code == 400, response.text
    assert "too long" in response.json()["error"]
    assert sorted(p.name for p in folder.iterdir()) == ["mci.yaml"]


@pytest.mark.parametrize("route", ["/api/open", "/api/check", "/api/save", "/api/recommend",
                                   "/api/train"])
def test_a_lone_surrogate_in_a_name_is_a_400(client, route):
    body = '{"path": "\\ud800.yaml", "text": "name: x", "sha256": "", "mtime_ns": "1"}'
    response = _post(client, route, body)
    assert response.status_code == 400, response.text
    assert "not text" in response.json()["error"]


@pytest.mark.parametrize("route", ["/api/open", "/api/check", "/api/save", "/api/new"])
def test_a_body_nested_100000_deep_is_a_400(client, route):
    response = _post(client, route, "[" * 100_000 + "]" * 100_000)
    assert response.status_code == 400, response.text
    assert "deeper" in response.json()["error"]


def test_json_depth_counts_brackets_outside_strings_only():
    assert json_depth(b'{"a": [1, {"b": "[[[[{{"}]}') == 3
    assert json_depth(b'"\\"[["') == 0
    assert json_depth(b"[]") == 1 and json_depth(b"1") == 0


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_named_yaml_is_refused_without_blocking(client, folder):
    os.mkfifo(folder / "pipe.yaml")
    for _ in range(3):  # each used to block a server thread forever
        response = _in_thread(client.post, "/api/open", json={"path": "pipe.yaml"})
        assert response.status_code == 400, response.text
        assert "not a regular file" in response.json()["error"]
    assert client.get("/api/profiles").status_code == 200


def test_a_huge_file_is_refused_without_being_read(client, folder):
    """A 64 MB (sparse) .yaml: the answer is validate's "too large", and the server allocates
    nowhere near the file's size (tracemalloc's peak, against 64 MB read whole)."""
    with open(folder / "huge.yaml", "wb") as handle:
        handle.truncate(64 << 20)
    tracemalloc.start()
    try:
        response = client.post("/api/open", json={"path": "huge.yaml"})
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert response.status_code == 200, response.text
    messages = [d["message"] for f in response.json()["validation"]["files"]
                for d in f["diagnostics"]]
    assert any("at most 1,048,576 bytes" in m for m in messages), messages
    assert peak < 8 << 20, f"peak {peak:,} bytes"


def test_a_full_disk_on_new_is_not_already_exists(client, folder, monkeypatch):
    import errno

    import pwdsim.results.atomic as atomic

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic.tempfile, "mkstemp", full)
    response = client.post("/api/new", json={"name": "fresh", "from": "mci"})
    assert response.status_code == 507, response.text
    assert "No space left" in response.json()["error"]
    assert "already exists" not in response.json()["error"]
    assert not (folder / "fresh.yaml").exists()


def test_new_over_an_existing_name_is_a_conflict(client, folder):
    response = client.post("/api/new", json={"name": "mci", "from": "moderate"})
    assert response.status_code == 409 and "already exists" in response.json()["error"]


def test_concurrent_news_of_one_name_make_it_once(client, folder):
    barrier = threading.Barrier(10)
    codes = [None] * 10

    def new(k):
        barrier.wait()
        codes[k] = client.post("/api/new", json={"name": "twin", "from": "mci"}).status_code

    threads = [threading.Thread(target=new, args=(k,)) for k in range(10)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(HANG)
    assert sorted(codes) == [200] + [409] * 9, codes


# ---- headers and origin ------------------------------------------------------------------------------

def test_every_answer_carries_the_hardening_headers(client, folder):
    for response in (client.get(f"/?token={TOKEN}"), client.get("/api/profiles"),
                     client.get(f"/static/app.js?token={TOKEN}"),
                     client.post("/api/open", json={"path": "nosuch.yaml"}),
                     _client(folder).get("/api/profiles", headers={"x-pwdsim-token": "x"})):
        assert response.headers["x-content-type-options"] == "nosniff"
        csp = response.headers["content-security-policy"]
        assert csp == CSP and "frame-ancestors 'none'" in csp
        assert "http" not in csp and "*" not in csp  # no remote source
    assert client.get("/api/profiles").headers["cache-control"] == "no-store"
    assert client.post("/api/open", json={"path": "mci.yaml"}).headers["cache-control"] == "no-store"


def test_a_state_changing_request_that_is_not_json_is_refused(client, folder):
    view = _opened(client)
    body = json.dumps({"path": "mci.yaml", "text": view["text"], "sha256": view["sha256"],
                       "mtime_ns": view["mtime_ns"], "edits": {"description": "form post"}})
    for kind in ("text/plain", "application/x-www-form-urlencoded", "multipart/form-data"):
        response = client.post("/api/save", content=body, headers={"content-type": kind})
        assert response.status_code == 403, (kind, response.text)
    assert "form post" not in (folder / "mci.yaml").read_text()


def test_a_request_from_another_origin_is_refused_and_the_pages_own_accepted(client):
    other = client.post("/api/open", json={"path": "mci.yaml"},
                        headers={"origin": "http://evil.example"})
    assert other.status_code == 403 and "another page" in other.text
    own = client.post("/api/open", json={"path": "mci.yaml"}, headers={"origin": f"http://{HOST}"})
    assert own.status_code == 200
    assert client.post("/api/open", json={"path": "mci.yaml"}).status_code == 200  # no Origin
