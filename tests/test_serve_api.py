"""`pwdsim serve`'s API through Starlette's TestClient: the page's checks are `pwdsim validate`'s,
bad requests get 400, and the token, Host, size and path checks hold; saves keep comments and
refuse a file changed on disk (docs/serve.md)."""

from __future__ import annotations

import json
import shutil
import signal
import socket
import subprocess
import sys
import threading
import warnings
from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from pwdsim.profiles.builtin import builtin_profiles

pytest.importorskip("starlette")
pytest.importorskip("ruamel.yaml")

from pwdsim.serve import api  # noqa: E402
from pwdsim.serve.app import MAX_BODY, create_app, host_name  # noqa: E402
from pwdsim.serve.save import apply_edits, scalar_text  # noqa: E402

TOKEN = "test-token"
MCI = builtin_profiles()["mci"]
CELL = "responses.low.difficult.relevant"
#: The built-in mci's low/difficult row, and the row the page writes for relevant 0.3: none
#: becomes 1 - 0.3 - 0.18 = 0.52, exactly.
ROW = "    difficult: {relevant: 0.5, irrelevant: 0.18, none: 0.32}"
EDITED_ROW = "    difficult: {relevant: 0.3, irrelevant: 0.18, none: 0.52}"


def _test_client(app, **kwargs):
    with warnings.catch_warnings():  # starlette >= 1.9 would have httpx2; httpx still works
        warnings.simplefilter("ignore")
        from starlette.testclient import TestClient
    return TestClient(app, **kwargs)


@pytest.fixture
def folder(tmp_path):
    shutil.copy(MCI, tmp_path / "mci.yaml")
    return tmp_path


def client_for(folder, *, token=TOKEN, host="127.0.0.1:8765", **app_kwargs):
    headers = {"x-pwdsim-token": token} if token is not None else {}
    headers["content-type"] = "application/json"  # as the page sends every request
    return _test_client(create_app(folder, TOKEN, **app_kwargs), base_url=f"http://{host}",
                        headers=headers)


@pytest.fixture
def client(folder):
    return client_for(folder)


def opened(client, path="mci.yaml"):
    response = client.post("/api/open", json={"path": path})
    assert response.status_code == 200, response.text
    return response.json()


def validate_json(run, monkeypatch, folder, name, text):
    """`pwdsim validate FOLDER --json`'s document for the file NAME of ``folder`` holding
    ``text``: the page checks a file with the folder's other profiles, as its list does."""
    (folder / name).write_bytes(text.encode("utf-8", "surrogatepass"))
    monkeypatch.chdir(folder)
    document = json.loads(run("validate", ".", "--json").stdout)
    files = [f for f in document["files"] if f["file"] == name]
    return {**document, "files": files, "ok": all(f["status"] != "error" for f in files)}


# ---- the checker is validate's ---------------------------------------------------------------

TEXTS = {
    "valid": MCI.read_text(),
    "out of range": MCI.read_text().replace("relevant: 0.9,", "relevant: 1.5,"),
    "rule broken": MCI.read_text().replace("relevant: 0.5,", "relevant: 0.7,"),
    "syntax": "name: x\ncognition: [mci\n",
    "tab": "name: x\n\tcognition: mci\n",
    "empty": "",
    "not a mapping": "- 1\n- 2\n",
    "spreadsheet": "level\tdifficulty\trelevant\nhigh\teasy\t0.9\n",
    "nul byte": "name: x\x00\n",
    "lone surrogate": "name: \ud800\n",
    "unknown key": MCI.read_text() + "colour: blue\n",
    "decimal comma": MCI.read_text().replace("relevant: 0.9,", "relevant: 0,9,"),
}


@pytest.mark.parametrize("case", sorted(TEXTS))
def test_check_answers_what_validate_json_says_of_the_same_text(client, folder, run,
                                                                monkeypatch, case):
    text = TEXTS[case]
    response = client.post("/api/check", content=json.dumps({"path": "same.yaml", "text": text}))
    assert response.status_code == 200, response.text
    assert response.json()["validation"] == validate_json(run, monkeypatch, folder, "same.yaml",
                                                           text)


@pytest.mark.parametrize("raw", [b"name: caf\xe9\n", b"name: x\x00\n",
                                 b"#" * (2 << 20)])
def test_opening_a_file_that_is_not_text_says_what_validate_says(client, folder, run,
                                                                  monkeypatch, raw):
    (folder / "odd.yaml").write_bytes(raw)
    view = opened(client, "odd.yaml")
    monkeypatch.chdir(folder)
    assert view["validation"] == json.loads(run("validate", "odd.yaml", "--json").stdout)
    assert view["form"] is None and view["validation"]["ok"] is False


def test_an_edit_is_checked_as_the_file_it_would_save(client, folder, run, monkeypatch):
    view = client.post("/api/check", json={"path": "mci.yaml", "text": MCI.read_text(),
                                           "edits": {CELL: "1.5"}}).json()
    assert view["validation"] == validate_json(run, monkeypatch, folder, "mci.yaml", view["text"])
    (d,) = view["validation"]["files"][0]["diagnostics"]
    assert (d["where"], d["severity"]) == (CELL, "error")
    assert d["line"] == view["text"].splitlines().index(
        "    difficult: {relevant: 1.5, irrelevant: 0.18, none: 0.32}") + 1
    assert view["solutions"] is None


def test_the_optimum_is_solves_and_follows_the_numbers(client):
    from pwdsim.profiles.check import load_profile
    from pwdsim.sim.settings_file import load_settings
    from pwdsim.sim.exact.solve import solve

    view = opened(client)
    solved = solve(load_profile(MCI), load_settings(None))
    assert [lv["engagement"] for lv in view["solutions"]] == ["high", "medium", "low"]
    for level, solution in zip(view["solutions"], solved):
        assert [a["value"] for a in level["actions"]] == pytest.approx(list(solution.q), abs=0)
        assert [a["optimal"] for a in level["actions"]].count(True) == len(solution.optimal)
    assert view["solutions"][2]["optimal_labels"] == ["[1.0, D]"]
    changed = client.post("/api/check", json={"path": "mci.yaml", "text": view["text"],
                                              "edits": {CELL: "0.3"}}).json()
    assert changed["solutions"][2]["optimal_labels"] == ["[1.0, M]"]
    assert changed["none"]["responses.low.difficult"] == pytest.approx(0.52, abs=1e-12)


# ---- the recommendation is recommend's ---------------------------------------------------------

FITTED = Path(__file__).resolve().parent / "data" / "fitted-moderate.yaml"
#: mci with its low/difficult relevant 0.5 widened to 0.45..0.55 (and none then left out):
#: [1.0, D] is best at low engagement in about 74% of the drawn profiles, not settled.
RANGED = MCI.read_text().replace(ROW, "    difficult: {relevant: 0.45..0.55, irrelevant: 0.18}"
                                 ).replace("name: mci\n", "name: mci-ranged\n")  # its own name:
# the page checks it with the folder's mci.yaml, and a name given twice is an error


def recommended(client, name, text, edits=None):
    response = client.post("/api/recommend", json={"path": name, "text": text, "edits": edits})
    assert response.status_code == 200, response.text
    return response.json()


@pytest.mark.parametrize("name, text", [("mci.yaml", MCI.read_text()), ("ranged.yaml", RANGED),
                                        ("fitted.yaml", FITTED.read_text())])
def test_the_recommendation_is_recommend_jsons_with_the_draws_and_seed_it_names(
        client, folder, run, monkeypatch, name, text):
    answer = recommended(client, name, text)
    assert (answer["draws"], answer["seed"]) == (api.RECOMMEND_DRAWS, api.RECOMMEND_SEED)
    assert answer["command"] == f"pwdsim recommend {name} --draws {api.RECOMMEND_DRAWS} " \
        f"--seed {api.RECOMMEND_SEED}"
    (folder / name).write_text(text)
    monkeypatch.chdir(folder)
    result = run(*answer["command"].split()[1:], "--json")
    assert result.exit_code == 0, result.output
    assert answer["recommendation"] == json.loads(result.stdout)  # exactly, every float
    assert answer["refused"] is None


def test_a_range_typed_into_a_cell_unsettles_the_recommendation(client):
    view = opened(client)
    exact = recommended(client, "mci.yaml", view["text"])["recommendation"]
    assert exact["source"] == "point" and all(lv["settled"] for lv in exact["levels"])
    edits = {CELL: "0.45..0.55"}
    checked = client.post("/api/check", json={"path": "mci.yaml", "text": view["text"],
                                              "edits": edits}).json()
    assert "    difficult: {relevant: \"0.45..0.55\", irrelevant: 0.18}" in checked["text"]
    assert [d for d in checked["validation"]["files"][0]["diagnostics"]
            if d["severity"] == "error"] == []  # none left out: a range's row has none
    ranged = recommended(client, "mci.yaml", view["text"], edits)["recommendation"]
    low = ranged["levels"][2]
    assert (low["engagement"], low["recommended"], low["settled"]) == ("low", "[1.0, D]", False)
    share = next(a["share_optimal"] for a in low["actions"] if a["action"] == "[1.0, D]")
    assert 0.6 < share < low["threshold"] == 0.9
    assert low["advice"].startswith("Not settled:")


def test_no_recommendation_for_errors_and_the_answer_says_why(client):
    answer = recommended(client, "x.yaml", MCI.read_text().replace("relevant: 0.9,",
                                                                   "relevant: 1.5,"))
    assert answer["recommendation"] is None and "fix them first" in answer["refused"]


def test_a_session_profile_gets_recommends_session_plan(client, folder, run, monkeypatch):
    """The page's session plan is `pwdsim recommend NAME --draws 1 --seed 0 --json`'s (exact
    numbers: one draw, the profile), and its lines the command's words."""
    text = (MCI.parent / "sessions" / "mci-sessions.yaml").read_text()
    answer = recommended(client, "s.yaml", text)
    assert answer["recommendation"] is None and answer["draws"] == 1
    (folder / "s.yaml").write_text(text)
    monkeypatch.chdir(folder)
    result = run(*answer["command"].split()[1:], "--json")
    assert result.exit_code == 0, result.output
    assert answer["session"] == json.loads(result.stdout)
    words = " ".join(run(*answer["command"].split()[1:]).stdout.split())
    assert " ".join(" ".join(answer["session_lines"]).split()) == words


def test_the_list_gives_each_files_status_as_validate_does(client, folder):
    (folder / "broken.yaml").write_text("name: [\n")
    (folder / "notes.txt").write_text("not a profile")
    listing = client.get("/api/profiles").json()
    assert [(f["path"], f["status"]) for f in listing["files"]] == [("broken.yaml", "error"),
                                                                    ("mci.yaml", "ok")]
    assert "moderate" in listing["builtins"]


# ---- bad requests ------------------------------------------------------------------------------

@pytest.mark.parametrize("body, says", [
    (b"{not json", "not JSON"),
    (b"[1, 2]", "JSON object"),
    (json.dumps({"text": "x"}).encode(), "'path'"),
    (json.dumps({"path": "mci.yaml"}).encode(), "'text'"),
    (json.dumps({"path": "mci.yaml", "text": 3}).encode(), "'text'"),
    (json.dumps({"path": "mci.yaml", "text": "", "edits": [1]}).encode(), "'edits'"),
    (json.dumps({"path": "mci.yaml", "text": "", "edits": {"colour": "1"}}).encode(), "colour"),
    (json.dumps({"path": "mci.yaml", "text": "", "edits": {"name": 3}}).encode(), "name"),
    (b"\xff\xfe", "not JSON"),
])
def test_a_bad_request_gets_400_with_a_message(client, body, says):
    response = client.post("/api/check", content=body)
    assert response.status_code == 400
    assert says in response.json()["error"]


def test_edits_on_text_that_is_not_a_mapping_get_400(client):
    response = client.post("/api/check", json={"path": "x.yaml", "text": "- 1\n",
                                               "edits": {"name": "x"}})
    assert response.status_code == 400
    assert "mapping" in response.json()["error"]


YAMLISH = st.lists(st.sampled_from(list("ab:{}[],-#'\"\n &*!|>\t") + [
    "name: x\n", "responses:\n", "  high:\n", "    easy: ", "{relevant: 0.5}", "0.5"]),
    max_size=30).map("".join)
EDITS = st.dictionaries(st.sampled_from(sorted(".".join(p) for p in api.KINDS)),
                        st.one_of(st.none(), st.text(max_size=8)), max_size=4)


@pytest.fixture(scope="module")
def module_client(tmp_path_factory):
    return client_for(tmp_path_factory.mktemp("served"))


@given(text=YAMLISH, edits=EDITS)
def test_any_text_and_edits_get_an_answer_never_a_crash(module_client, text, edits):
    response = module_client.post("/api/check", json={"path": "x.yaml", "text": text,
                                                      "edits": edits})
    assert response.status_code in (200, 400), response.text
    assert response.json().get("error") if response.status_code == 400 else True


def test_a_deeply_nested_text_gets_an_answer(client):
    response = client.post("/api/check", json={"path": "x.yaml", "text": "[" * 100_000,
                                               "edits": {"name": "x"}})
    assert response.status_code == 400


def test_an_oversized_body_is_refused_before_it_is_read(client):
    big = json.dumps({"path": "mci.yaml", "text": "#" * MAX_BODY})
    assert client.post("/api/check", content=big).status_code == 413

    def chunks():  # no Content-Length: counted as it streams
        for _ in range(MAX_BODY // 65536 + 2):
            yield b" " * 65536

    assert client.post("/api/check", content=chunks()).status_code == 413


def test_a_body_just_under_the_limit_is_read(client):
    body = json.dumps({"path": "x.yaml", "text": "name: x\n"}).encode()
    body = body + b" " * (MAX_BODY - len(body))
    assert client.post("/api/check", content=body).status_code == 200


# ---- the token and the Host ----------------------------------------------------------------------

@pytest.mark.parametrize("url", ["/", "/api/profiles", "/static/app.js"])
def test_no_token_or_a_wrong_one_is_refused(folder, url):
    assert client_for(folder, token=None).get(url).status_code == 403
    assert client_for(folder, token="wrong").get(url).status_code == 403
    assert client_for(folder, token=TOKEN[:-1]).get(url).status_code == 403
    assert client_for(folder, token=None).get(url, params={"token": TOKEN}).status_code == 200
    assert client_for(folder).get(url).status_code == 200


def test_the_page_carries_its_token_to_its_assets_and_api(folder):
    page = client_for(folder, token=None).get("/", params={"token": TOKEN}).text
    assert f"static/app.js?token={TOKEN}" in page
    assert json.loads(page.split('type="application/json">')[1].split("</script>")[0]) == {
        "token": TOKEN, "initial": None}
    assert "http://" not in page.replace("http://www.w3.org", "")  # nothing from the network


@pytest.mark.parametrize("host", ["evil.example:8765", "127.0.0.1.evil.example", "0.0.0.0:8765",
                                  "[::1]:8765", "localhost.:8765", "example.com"])
def test_another_host_is_refused_even_with_the_token(folder, host):
    response = client_for(folder, host=host).get("/api/profiles")
    assert response.status_code == 403
    assert "127.0.0.1" in response.text


@pytest.mark.parametrize("host", ["127.0.0.1:8765", "localhost:8765", "127.0.0.1"])
def test_the_loopback_host_is_accepted(folder, host):
    assert client_for(folder, host=host).get("/api/profiles").status_code == 200


def test_host_name_of_a_header():
    assert host_name("127.0.0.1:80") == "127.0.0.1"
    assert host_name("[::1]:80") == "[::1]"
    assert host_name("localhost") == "localhost"


# ---- paths -----------------------------------------------------------------------------------

@pytest.mark.parametrize("path", ["../mci.yaml", "/etc/passwd.yaml", "sub/../../x.yaml",
                                  "..", "", "mci.txt", "a\\..\\b.yaml", "x\x00.yaml",
                                  "/mci.yaml"])
@pytest.mark.parametrize("route", ["/api/open", "/api/check", "/api/save"])
def test_paths_outside_the_folder_are_refused(client, folder, path, route):
    body = {"path": path, "text": "name: x\n", "sha256": "0", "mtime_ns": "0"}
    response = client.post(route, json=body)
    assert response.status_code == 400
    assert response.json()["error"]


def test_a_link_out_of_the_folder_is_refused(client, folder, tmp_path_factory):
    outside = tmp_path_factory.mktemp("outside") / "secret.yaml"
    outside.write_text("name: secret\n")
    (folder / "link.yaml").symlink_to(outside)
    response = client.post("/api/open", json={"path": "link.yaml"})
    assert response.status_code == 400
    assert "outside" in response.json()["error"]


def test_an_absolute_path_is_refused_even_inside_the_folder(client, folder):
    """The page names files relative to the folder; an absolute name is refused as such, not
    joined (``folder / "/x"`` is ``/x``) and let through because it happens to lead inside."""
    for route in ("/api/open", "/api/check"):
        response = client.post(route, json={"path": str(folder / "mci.yaml"), "text": "name: x\n"})
        assert response.status_code == 400
        assert "outside the served folder" in response.json()["error"]


def test_a_missing_file_is_404(client):
    assert client.post("/api/open", json={"path": "nobody.yaml"}).status_code == 404


def test_a_subfolder_file_inside_is_allowed(client, folder):
    (folder / "sub").mkdir()
    shutil.copy(MCI, folder / "sub" / "k.yaml")
    assert opened(client, "sub/k.yaml")["validation"]["ok"] is True


# ---- saving ----------------------------------------------------------------------------------

def save(client, view, edits):
    return client.post("/api/save", json={"path": view["path"], "text": view["text"],
                                          "edits": edits, "sha256": view["sha256"],
                                          "mtime_ns": view["mtime_ns"]})


def test_save_keeps_comments_and_changes_only_the_edited_value(client, folder, run,
                                                               monkeypatch):
    before = (folder / "mci.yaml").read_text()
    response = save(client, opened(client), {CELL: "0.3"})
    assert response.status_code == 200, response.text
    after = (folder / "mci.yaml").read_text()
    changed = [(a, b) for a, b in zip(before.splitlines(), after.splitlines()) if a != b]
    assert changed == [(ROW, EDITED_ROW)]
    assert len(before.splitlines()) == len(after.splitlines())
    assert after.startswith("# yaml-language-server")
    monkeypatch.chdir(folder)
    assert json.loads(run("validate", "mci.yaml", "--json").stdout) == response.json()["validation"]
    assert response.json()["validation"]["ok"] is True


def test_save_writes_what_was_checked(client, folder):
    view = opened(client)
    edits = {CELL: "1.5", "description": "Mrs K, who likes gardening: tea at four",
             "clinical.mmse": "22"}
    checked = client.post("/api/check", json={"path": "mci.yaml", "text": view["text"],
                                              "edits": edits}).json()
    saved = save(client, view, edits).json()
    assert (folder / "mci.yaml").read_text() == checked["text"] == saved["text"]
    assert saved["validation"] == checked["validation"]
    assert saved["validation"]["ok"] is False  # saved as the page said: with its error
    data = yaml.safe_load(saved["text"])
    assert data["description"] == edits["description"]
    assert data["clinical"] == {"mmse": 22}


def test_a_file_changed_on_disk_is_not_overwritten(client, folder):
    view = opened(client)
    on_disk = view["text"].replace("# Simulated user 2", "# Edited elsewhere; simulated user 2")
    (folder / "mci.yaml").write_text(on_disk)
    response = save(client, view, {CELL: "0.3"})
    assert response.status_code == 409
    assert response.json()["conflict"] is True
    assert "changed on disk" in response.json()["error"]
    assert (folder / "mci.yaml").read_text() == on_disk


def test_a_file_removed_since_it_was_opened_is_a_conflict(client, folder):
    view = opened(client)
    (folder / "mci.yaml").unlink()
    assert save(client, view, {CELL: "0.3"}).status_code == 409
    assert not (folder / "mci.yaml").exists()


def test_a_page_whose_copy_differs_from_the_file_is_a_conflict(client, folder):
    view = opened(client)
    view = {**view, "text": view["text"].replace("0.9", "0.1")}
    assert save(client, view, {}).status_code == 409
    assert (folder / "mci.yaml").read_text() == MCI.read_text()


# ---- new profiles, and one authored through the page alone ---------------------------------

def test_new_from_a_built_in_user_writes_pwdsim_news_template(client, folder):
    from pwdsim.profiles.check import load_profile
    from pwdsim.profiles.template import profile_template

    view = client.post("/api/new", json={"name": "mrs-k", "from": "severe"}).json()
    assert view["path"] == "mrs-k.yaml" and view["validation"]["ok"] is True
    assert (folder / "mrs-k.yaml").read_text() == profile_template("mrs-k", load_profile("severe"))
    again = client.post("/api/new", json={"name": "mrs-k", "from": "mci"})
    assert again.status_code == 409
    assert client.post("/api/new", json={"name": "../x", "from": "mci"}).status_code == 400
    assert client.post("/api/new", json={"name": "x", "from": "nobody"}).status_code == 400


def test_a_profile_authored_through_the_page_alone_validates_trains_and_keeps_comments(
        client, folder):
    from pwdsim.profiles.check import load_profile
    from pwdsim.sim.experiment import train
    from pwdsim.sim.settings_file import load_settings

    view = client.post("/api/new", json={"name": "mrs-k", "from": "mci"}).json()
    comments = [line for line in view["text"].splitlines() if line.lstrip().startswith("#")]
    edits = {"description": "Mrs K, 81, retired teacher", "source": "Her clinician, 2026",
             "clinical.mmse": "21", "clinical.cdr": "1", CELL: "0.3",
             "responses.low.difficult.irrelevant": "0.2"}
    saved = save(client, view, edits)
    assert saved.status_code == 200, saved.text
    text = (folder / "mrs-k.yaml").read_text()
    assert [line for line in text.splitlines() if line.lstrip().startswith("#")] == comments
    profile = load_profile(folder / "mrs-k.yaml")
    assert profile.level("low").rates("difficult").triple() == pytest.approx((0.3, 0.2, 0.5))
    assert profile.clinical.mmse == 21 and profile.description == edits["description"]
    result = train(profile, load_settings(None, seeds=3, epochs=4, episodes_per_epoch=20))
    assert [lv.engagement for lv in result.levels] == ["high", "medium", "low"]
    assert saved.json()["solutions"][2]["optimal_labels"] == ["[1.0, M]"]


# ---- training --------------------------------------------------------------------------------

def test_train_runs_in_the_background_and_reports_curves_and_shares(folder):
    from pwdsim.sim.settings_file import load_settings

    small = load_settings(None, seeds=12, epochs=3, episodes_per_epoch=10)
    client = client_for(folder, train_settings=small)
    view = opened(client)
    started = client.post("/api/train", json={"path": "mci.yaml", "text": view["text"]}).json()
    assert started["state"] == "running"
    for thread in threading.enumerate():
        if thread.name.startswith("pwdsim-train-"):
            thread.join(120)
    job = client.get(f"/api/train/{started['job']}").json()
    assert job["state"] == "done", job["error"]
    assert job["done"] == job["total"] == 3 * 12 * 3
    for level in job["result"]["levels"]:
        assert sum(a["share"] for a in level["learned"]) == pytest.approx(1.0)
        assert len(level["curves"]["average_return"]["mean"]) == 3
    assert client.get("/api/train/nope").status_code == 404


def test_train_refuses_a_profile_with_errors(client):
    view = opened(client)
    response = client.post("/api/train", json={"path": "mci.yaml", "text": view["text"],
                                               "edits": {CELL: "7"}})
    assert response.status_code == 400
    assert "errors" in response.json()["error"]


# ---- the edits themselves ------------------------------------------------------------------

KINDS = api.KINDS


def test_scalars_are_written_as_typed_or_quoted():
    assert scalar_text("0.8", "number", flow=True) == "0.8"
    assert scalar_text(" 1e-3 ", "number", flow=True) == "1e-3"
    assert scalar_text("0,8", "number", flow=True) == '"0,8"'
    assert scalar_text("0.8 # x", "number", flow=True) == '"0.8 # x"'
    assert scalar_text("true", "text", flow=False) == '"true"'
    assert scalar_text("Mrs K, 81", "text", flow=False) == "Mrs K, 81"
    assert scalar_text("Mrs K, 81", "text", flow=True) == '"Mrs K, 81"'
    assert scalar_text("a: b", "text", flow=False) == '"a: b"'


def test_none_is_rewritten_only_where_the_file_writes_it():
    written = apply_edits(MCI.read_text(), api.with_computed_none(
        [(tuple(CELL.split(".")), "0.3")], api.form_of(MCI.read_text())), KINDS)
    assert EDITED_ROW in written.splitlines()
    template = "name: x\ncognition: mci\nresponses:\n  low:\n    easy: {relevant: 0.5, irrelevant: 0.1}\n"
    edit = [(("responses", "low", "easy", "relevant"), "0.6")]
    assert "{relevant: 0.6, irrelevant: 0.1}" in apply_edits(
        template, api.with_computed_none(edit, api.form_of(template)), KINDS)


def test_removing_a_key_and_adding_one_keep_the_comments():
    text = "# top\nname: x  # the name\ndescription: old\ncognition: mci\n"
    out = apply_edits(text, [(("description",), None), (("clinical", "notes"), "n")], KINDS)
    assert "# top" in out and "# the name" in out
    assert yaml.safe_load(out) == {"name": "x", "cognition": "mci", "clinical": {"notes": "n"}}


def test_keys_added_to_and_removed_from_a_template_move_no_other_line():
    import difflib

    from pwdsim.profiles.check import load_profile
    from pwdsim.profiles.template import profile_template

    text = profile_template("alice", load_profile("mci"))
    added = apply_edits(text, [(("clinical", "mmse"), "22"), (("clinical", "cdr"), "0.5"),
                               (("description",), None)], KINDS)
    diff = [line for line in difflib.ndiff(text.splitlines(), added.splitlines())
            if line[:1] in "+-"]
    assert diff == ["- description: Describe the person this profile stands for",
                    "+ clinical:", "+   mmse: 22", "+   cdr: 0.5"]
    removed = apply_edits(added, [(("clinical", "mmse"), None), (("clinical", "cdr"), None)],
                          KINDS)
    assert removed == text.replace("description: Describe the person this profile stands for\n",
                                   "")


FORM_TOP = [path for path, _, _ in api.TOP_FIELDS]


@given(st.lists(st.tuples(st.sampled_from(FORM_TOP), st.one_of(
    st.none(), st.integers(0, 30).map(str),
    st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=12))),
    max_size=6))
def test_any_edits_of_the_top_fields_read_back_as_made_and_keep_every_comment(edits):
    from pwdsim.profiles.check import load_profile
    from pwdsim.profiles.template import profile_template
    from pwdsim.profiles.yamlio import parse_yaml

    text = profile_template("alice", load_profile("mci"))
    expected = parse_yaml(text, "t")[0]
    for path, value in edits:
        if KINDS[path] == "number" and value is not None and not value.isdigit():
            value = "7"
        section = expected.setdefault(path[0], {}) if len(path) == 2 else expected
        if value is None:
            section.pop(path[-1], None)
        else:
            section[path[-1]] = int(value) if KINDS[path] == "number" else value
        for name in ("clinical", "waivers"):
            if expected.get(name) == {}:
                del expected[name]
        text = apply_edits(text, [(path, value)], KINDS)
    assert parse_yaml(text, "t")[0] == expected
    comments = [line for line in profile_template("alice", load_profile("mci")).splitlines()
                if line.startswith("#")]
    assert [line for line in text.splitlines() if line.startswith("#")] == comments


def test_a_key_added_inside_a_row_goes_through_ruamel_and_keeps_comments():
    text = "# c\nname: x  # n\nclinical: {mmse: 3}\n"
    out = apply_edits(text, [(("clinical", "cdr"), "1")], KINDS)
    assert out == "# c\nname: x  # n\nclinical: {mmse: 3, cdr: 1}\n"


@given(st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=40))
def test_any_text_typed_is_read_back_as_typed(value):
    from pwdsim.profiles.yamlio import parse_yaml

    text = "# c\nname: x\ndescription: old\nclinical: {notes: old}\n"
    out = apply_edits(text, [(("description",), value), (("clinical", "notes"), value)], KINDS)
    assert "# c" in out
    data = parse_yaml(out, "x")[0]
    assert data["description"] == value and data["clinical"]["notes"] == value


@given(st.floats(min_value=0, max_value=1, allow_nan=False))
def test_a_number_typed_is_read_back_as_that_number(x):
    from pwdsim.profiles.yamlio import parse_yaml

    out = apply_edits(MCI.read_text(), [(tuple(CELL.split(".")), repr(x))], KINDS)
    assert parse_yaml(out, "x")[0]["responses"]["low"]["difficult"]["relevant"] == x
    assert out.count("\n") == MCI.read_text().count("\n")


# ---- the command -------------------------------------------------------------------------------

def test_serve_names_the_extra_when_a_dependency_is_missing(run, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "uvicorn" else real(name, *a))
    result = run("serve", "--no-browser")
    assert result.exit_code == 1
    assert "uvicorn" in result.stderr and "[serve]" in result.stderr


def test_serve_refuses_a_busy_port_port_0_and_a_missing_target(run, folder):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        result = run("serve", folder, "--no-browser", "--port", port)
        assert result.exit_code == 1 and f"port {port} is in use" in result.stderr
    result = run("serve", folder, "--no-browser", "--port", 0)
    assert result.exit_code == 1 and "--port 0" in result.stderr
    result = run("serve", folder / "nobody.yaml", "--no-browser")
    assert result.exit_code == 1 and "no such file or folder" in result.stderr
    assert "Traceback" not in result.stderr


def test_ctrl_c_stops_the_server_cleanly(folder):
    with socket.socket() as probe:  # a free port now; the server binds it a moment later
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    process = subprocess.Popen(
        [sys.executable, "-m", "pwdsim", "serve", str(folder / "mci.yaml"), "--no-browser",
         "--port", str(port)], stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        first = process.stderr.readline()
        assert f"http://127.0.0.1:{port}/?token=" in first
        process.send_signal(signal.SIGINT)
        rest = process.communicate(timeout=60)[1]
    finally:
        process.kill()
    assert process.returncode == 130
    assert "Traceback" not in rest and "stopped" in rest
