"""The studio's JSON API, tested on its own with Starlette's TestClient (no browser)."""

from __future__ import annotations

import itertools
import json
import os
import re
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from typing import Any

import pytest
from starlette.testclient import TestClient

import templan
from templan import TEM, learn, parse
from templan.domain import load_domain
from templan.errors import DemoError
from templan.studio import Studio, create_app, is_loopback, running
from templan.studio.app import MAX_BODY

ROOT = Path(__file__).resolve().parent.parent
TEA = ROOT / "domains" / "tea" / "domain.yaml"
SERIES1 = ROOT / "templan" / "data" / "series1_demos.txt"
LOCAL = "http://127.0.0.1"
#: A valid plan of the tea domain that is not one of its demonstrations.
TEA_DEMO = [
    *("get_cup", "get_teabag", "put_teabag_in_cup", "fill_kettle", "boil_water"),
    *("pour_water", "steep", "remove_teabag", "add_milk", "add_sugar", "stir", "serve"),
]


def client_for(app: Any) -> TestClient:
    return TestClient(app, base_url=LOCAL)


@pytest.fixture
def client() -> TestClient:
    """A studio for a new task with four actions."""
    return client_for(create_app(actions=["a", "b", "c", "d"]))


def post(client: TestClient, path: str, body: Any) -> Any:
    return client.post(path, json=body)


def record(client: TestClient, *demos: str) -> dict[str, Any]:
    reply = None
    for demo in demos:
        reply = post(client, "/api/demos", {"demo": demo.split()})
        assert reply.status_code == 200, reply.text
    assert reply is not None
    return reply.json()


def error_of(reply: Any, status: int) -> dict[str, Any]:
    assert reply.status_code == status, reply.text
    assert reply.headers["content-type"].startswith("application/json")
    return reply.json()["error"]  # type: ignore[no-any-return]


# -- the page and the state -----------------------------------------------------------
def test_page_and_static_files_are_served_with_safe_headers(client: TestClient) -> None:
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert '<script src="/static/app.js"' in page.text
    csp = page.headers["content-security-policy"]
    assert "script-src 'self'" in csp and "unsafe-eval" not in csp
    assert page.headers["x-content-type-options"] == "nosniff"
    for name in ("app.js", "style.css", "favicon.svg"):
        assert client.get(f"/static/{name}").status_code == 200
    assert client.get("/static/../state.py").status_code == 404
    assert client.get("/static/%2e%2e/state.py").status_code == 404


def test_state_before_any_demo(client: TestClient) -> None:
    state = client.get("/api/state").json()
    assert [a["name"] for a in state["actions"]] == ["a", "b", "c", "d"]
    assert state["model"] is None and state["question"] is None and state["demos"] == []
    assert state["valid_plans"] is None and state["can_set_actions"]
    assert state["source"] == {"kind": None, "path": None, "name": "task"}


def test_two_demos_change_the_model_and_the_diff_is_highlighted(client: TestClient) -> None:
    first = record(client, "a b c d")
    assert first["changed"] and first["warnings"] == []
    model = first["state"]["model"]
    assert model["notation"] == "<a b c d>" and model["diff"] is None and model["count"] == "1"
    second = record(client, "b a c d")
    model = second["state"]["model"]
    assert second["changed"] and model["notation"] == "<{a b} c d>"
    assert model["count"] == "2" and model["count_text"] == "2 valid plans"
    expected = templan.explain.diff(parse("<a b c d>"), parse("<{a b} c d>"))
    assert model["diff"] == expected.text()
    assert model["svg"].startswith("<svg") and model["svg"].count('<rect class="halo added"') == 2
    assert second["state"]["demos"] == [["a", "b", "c", "d"], ["b", "a", "c", "d"]]
    again = record(client, "a b d c")
    assert again["changed"] and again["state"]["version"] > second["state"]["version"]
    same = record(client, "b a d c")  # the model allows it already
    assert not same["changed"] and same["state"]["model"]["diff"] is None


def test_recording_a_demo_twice_is_refused_and_changes_nothing(client: TestClient) -> None:
    record(client, "a b c d", "b a c d")
    before = client.get("/api/state").json()
    error = error_of(post(client, "/api/demos", {"demo": ["b", "a", "c", "d"]}), 409)
    assert error["type"] == "DuplicateDemoError" and error["index"] == 1
    assert error["id"] == before["demo_ids"][1]
    assert error["message"] == (
        "this demonstration is recorded already, as demonstration 2: nothing changed"
    )
    assert client.get("/api/state").json() == before


def test_the_model_equals_learn_of_the_demos(client: TestClient) -> None:
    demos = ["a b c d", "b d a c", "c a d b"]
    state = record(client, *demos)["state"]
    model = learn([d.split() for d in demos])
    assert state["model"]["notation"] == str(model)
    assert state["model"]["explain"] == model.explain()
    assert state["valid_plans"]["count"] == str(model.count())


# -- bad demos get the core's errors ----------------------------------------------------
@pytest.mark.parametrize(
    ("demo", "position", "action"),
    [
        ("a b c", None, None),  # missing d
        ("a b c c", 3, "c"),  # repeated
        ("a b c x", 3, "x"),  # unknown
        ("a b c d e", 4, "e"),  # extra
    ],
)
def test_bad_demo_is_422_with_the_core_message_and_changes_nothing(
    client: TestClient, demo: str, position: int | None, action: str | None
) -> None:
    record(client, "a b c d")
    before = client.get("/api/state").json()
    error = error_of(post(client, "/api/demos", {"demo": demo.split()}), 422)
    with pytest.raises(DemoError) as core:
        learn([["a", "b", "c", "d"]]).add(demo.split())
    assert error["type"] == "DemoError" and error["message"] == str(core.value)
    assert error["position"] == position and error["action"] == action and error["demo"] == 1
    assert client.get("/api/state").json() == before


def test_first_demo_is_checked_against_the_actions(client: TestClient) -> None:
    error = error_of(post(client, "/api/demos", {"demo": ["a", "b", "x", "d"]}), 422)
    assert error["message"] == "demo 1, position 2: unknown action 'x'"
    error = error_of(post(client, "/api/demos", {"demo": ["d", "c", "b"]}), 422)
    assert "missing action 'a'" in error["message"]
    assert client.get("/api/state").json()["model"] is None


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (b"{not json", "not valid JSON"),
        (b"[1, 2]", "must be a JSON object"),
        (b'{"demo": ["a"], "evil": 1}', "unknown key 'evil'"),
        (b"{}", "missing key 'demo'"),
        (b'{"demo": "a b c d"}', "not a string"),
        (b'{"demo": {"a": 1}}', "must be a list of action names"),
        (b'{"demo": ["a", 2, "c", "d"]}', "'demo'[1] must be an action name"),
        (b'{"demo": ["a", null]}', "'demo'[1] must be an action name"),
        (b"\xff\xfe", "not valid JSON"),
    ],
)
def test_malformed_bodies_are_400(client: TestClient, body: bytes, message: str) -> None:
    reply = client.post("/api/demos", content=body, headers={"content-type": "application/json"})
    error = error_of(reply, 400)
    assert message in error["message"]
    assert client.get("/api/state").json()["demos"] == []


def test_bodies_must_be_json_and_small() -> None:
    client = client_for(create_app(actions=["a", "b"], max_body=64))
    reply = client.post("/api/demos", content=b'{"demo": ["a", "b"]}')
    assert error_of(reply, 415)["message"].startswith("send the request body as JSON")
    form = client.post("/api/demos", data={"demo": "a"})  # what another web site could send
    assert form.status_code == 415
    big = {"demo": ["a"] * 40}
    assert "too large" in error_of(post(client, "/api/demos", big), 413)["message"]

    def chunks() -> Any:  # no Content-Length: the limit holds while streaming
        yield b'{"demo": ['
        for _ in range(40):
            yield b'"a", '
        yield b'"b"]}'

    reply = client.post(
        "/api/demos", content=chunks(), headers={"content-type": "application/json"}
    )
    assert reply.status_code == 413
    assert post(client, "/api/demos", {"demo": ["a", "b"]}).status_code == 200
    assert MAX_BODY == 1 << 20
    with pytest.raises(ValueError, match="max_body"):
        create_app(actions=["a"], max_body=0)


def test_answer_types_are_checked(client: TestClient) -> None:
    record(client, "a b c d")
    for body, message in [
        ({"number": "1", "valid": True}, "'number' must be an integer"),
        ({"number": True, "valid": True}, "'number' must be an integer"),
        ({"number": 1, "valid": "yes"}, "'valid' must be true or false"),
        ({"number": 1}, "missing key 'valid'"),
    ]:
        assert message in error_of(post(client, "/api/answer", body), 400)["message"]


# -- naming the actions -----------------------------------------------------------------
def test_actions_of_a_new_task() -> None:
    client = client_for(create_app())
    state = client.get("/api/state").json()
    assert state["actions"] == [] and state["can_set_actions"]
    error = error_of(post(client, "/api/actions", {"actions": ["pick", "pick"]}), 422)
    assert error["message"] == "position 1: repeated action 'pick' (first at position 0)"
    error = error_of(post(client, "/api/actions", {"actions": ["pick up"]}), 422)
    assert "bad action name" in error["message"]
    error = error_of(post(client, "/api/demos", {"demo": ["a"]}), 409)
    assert error["message"] == "name the actions first"
    state = post(client, "/api/actions", {"actions": ["pick", "place"]}).json()["state"]
    assert [a["name"] for a in state["actions"]] == ["pick", "place"]
    record(client, "place pick")
    error = error_of(post(client, "/api/actions", {"actions": ["x", "y"]}), 409)
    assert error["type"] == "StateError" and "fixed once a demo" in error["message"]


def test_actions_come_from_the_file_when_there_is_one() -> None:
    client = client_for(create_app(TEA))
    error = error_of(post(client, "/api/actions", {"actions": ["x"]}), 409)
    assert "domains/tea/domain.yaml" in error["message"]


# -- guide me: the valid next actions ----------------------------------------------------
def all_prefixes(model: TEM) -> set[tuple[str, ...]]:
    return {plan[:k] for plan in model.plans() for k in range(len(plan) + 1)}


def test_next_is_the_executors_valid_next_at_every_prefix(client: TestClient) -> None:
    record(client, "a b c d", "b a c d", "a b d c")
    model = learn([d.split() for d in ("a b c d", "b a c d", "a b d c")])
    for prefix in sorted(all_prefixes(model)):
        reply = post(client, "/api/next", {"prefix": list(prefix)}).json()
        ex = model.executor()
        for action in prefix:
            ex.step(action)
        assert reply["valid_next"] == list(ex.valid_next()), prefix
        assert reply["done"] == ex.done and reply["facts"] is None


def test_next_before_a_model_offers_every_unused_action(client: TestClient) -> None:
    reply = post(client, "/api/next", {"prefix": ["c", "a"]}).json()
    assert reply == {"prefix": ["c", "a"], "valid_next": ["b", "d"], "done": False, "facts": None}
    error = error_of(post(client, "/api/next", {"prefix": ["c", "c"]}), 422)
    assert error["type"] == "PlanError" and error["position"] == 1
    error = error_of(post(client, "/api/next", {"prefix": ["x"]}), 422)
    assert error["type"] == "UnknownActionError" and error["action"] == "x"


def test_next_after_a_wrong_start_is_the_planners_error(client: TestClient) -> None:
    record(client, "a b c d", "b a c d")
    error = error_of(post(client, "/api/next", {"prefix": ["a", "c"]}), 422)
    assert error["type"] == "PlanError" and error["position"] == 1 and error["action"] == "c"
    assert error["valid_next"] == ["b"]
    with pytest.raises(templan.PlanError) as core:
        learn([list("abcd"), list("bacd")]).executor().step("a").step("c")
    assert error["message"] == str(core.value)
    error = error_of(post(client, "/api/next", {"prefix": ["a", "bb"]}), 422)
    assert error["type"] == "UnknownActionError" and error["suggestions"] == ["b"]
    assert "did you mean 'b'" in error["message"]


def test_next_with_a_domain_is_the_planners(tmp_path: Path) -> None:
    client = client_for(create_app(TEA))
    domain = load_domain(TEA)
    prefixes = {p[:k] for p in domain.plans() for k in range(len(p) + 1)}
    for prefix in sorted(prefixes):
        reply = post(client, "/api/next", {"prefix": list(prefix)}).json()
        planner = domain.planner(prefix)
        assert reply["valid_next"] == list(planner.valid_next()), prefix
        assert reply["facts"] == sorted(planner.facts)
        assert reply["done"] == planner.done
        # no dead ends: every offered action leads on to a valid plan
        for action in reply["valid_next"]:
            assert domain.planner((*prefix, action)).valid_next() or len(prefix) + 1 == 12


def test_next_before_any_demo_uses_the_domains_preconditions(tmp_path: Path) -> None:
    path = tmp_path / "brew.yaml"
    path.write_text("actions:\n  boil: {}\n  cup: {}\n  pour: {after: [boil, cup]}\n")
    client = client_for(create_app(path))
    state = client.get("/api/state").json()
    assert state["model"] is None and state["domain"]["count"] == "2"
    assert state["domain"]["svg"].startswith("<svg")
    assert post(client, "/api/next", {"prefix": []}).json()["valid_next"] == ["boil", "cup"]
    assert post(client, "/api/next", {"prefix": ["cup"]}).json()["valid_next"] == ["boil"]


# -- the plan checker ------------------------------------------------------------------------
def test_a_wrong_plan_is_flagged_at_the_first_violation(client: TestClient) -> None:
    record(client, "a b c d", "b a c d")
    model = learn([list("abcd"), list("bacd")])
    for plan in itertools.permutations("abcd"):
        reply = post(client, "/api/check", {"plan": list(plan)}).json()
        verdict = model.check(plan)
        assert reply["ok"] == bool(verdict) and reply["complete"]
        assert reply["problems"] == verdict.to_dict()["problems"]
        if verdict:
            assert reply["first"] is None
        else:
            assert reply["first"]["position"] == verdict.problems[0].position
            assert reply["first"]["action"] == plan[verdict.problems[0].position]
            assert reply["first"]["expected"] == list(verdict.problems[0].expected)
            ex = model.executor()
            with pytest.raises(templan.PlanError) as core:
                for action in plan:
                    ex.step(action)
            assert reply["first"]["message"] == str(core.value)
            assert reply["first"]["reason"] == core.value.reason


def test_checking_the_start_of_a_plan(client: TestClient) -> None:
    record(client, "a b c d")
    reply = post(client, "/api/check", {"plan": ["a", "b"]}).json()
    assert not reply["ok"] and not reply["complete"] and reply["first"] is None
    assert [p["reason"] for p in reply["problems"]] == ["missing", "missing"]
    reply = post(client, "/api/check", {"plan": ["b"]}).json()
    assert reply["first"]["position"] == 0 and reply["first"]["expected"] == ["a"]
    reply = post(client, "/api/check", {"plan": ["a", "zz"]}).json()
    assert reply["first"]["position"] == 1 and "unknown action 'zz'" in reply["first"]["message"]


def test_checking_needs_a_model(client: TestClient) -> None:
    error = error_of(post(client, "/api/check", {"plan": ["a"]}), 409)
    assert error["type"] == "StateError" and "record a demonstration first" in error["message"]


def test_checking_with_a_domain_reports_preconditions_and_dead_ends() -> None:
    client = client_for(create_app(TEA))
    domain = load_domain(TEA)
    # the model allows it, the domain does not: milk before the teabag is out
    plan = [
        *("get_teabag", "get_cup", "put_teabag_in_cup", "fill_kettle", "boil_water"),
        *("pour_water", "steep", "add_milk", "remove_teabag", "add_sugar", "stir", "serve"),
    ]
    assert domain.model.accepts(plan)
    reply = post(client, "/api/check", {"plan": plan}).json()
    verdict = domain.validate(plan)
    assert not reply["ok"] and reply["problems"] == verdict.to_dict()["problems"]
    assert reply["first"]["position"] == 7 and reply["first"]["action"] == "add_milk"
    assert verdict.problems[0].position == 7
    # a start that breaks nothing yet but cannot be finished is flagged where it goes wrong
    for plan in itertools.islice(itertools.permutations(domain.actions), 0, 2000, 97):
        reply = post(client, "/api/check", {"plan": list(plan)}).json()
        verdict = domain.validate(plan)
        assert reply["ok"] == bool(verdict)
        positions = [p.position for p in verdict.problems if p.position is not None]
        if reply["first"] is not None and positions:
            assert reply["first"]["position"] <= min(positions)
        planner = domain.planner()
        for k, action in enumerate(plan):
            if not planner.is_valid(action):
                assert reply["first"]["position"] == k
                break
            planner.step(action)


# -- the active-teaching question ------------------------------------------------------------
def test_answering_questions_teaches_the_hidden_task(client: TestClient) -> None:
    task = parse("<{a b} [c d]>")
    record(client, "a b c d")
    for _ in range(50):
        state = client.get("/api/state").json()
        question = state["question"]
        if question is None:
            break
        valid = task.accepts(question["plan"])
        reply = post(client, "/api/answer", {"number": question["number"], "valid": valid})
        assert reply.status_code == 200
    state = client.get("/api/state").json()
    assert parse(state["model"]["notation"]) == task
    assert state["teaching"]["asked"] >= 2 and state["teaching"]["valid"] >= 2
    assert len(state["demos"]) == 1 + state["teaching"]["valid"]


def test_an_answer_to_a_closed_question_is_refused(client: TestClient) -> None:
    error = error_of(post(client, "/api/answer", {"number": 1, "valid": True}), 409)
    assert "no question is open" in error["message"]
    state = record(client, "a b c d")["state"]
    number = state["question"]["number"]
    assert post(client, "/api/answer", {"number": number, "valid": False}).status_code == 200
    error = error_of(post(client, "/api/answer", {"number": number, "valid": False}), 409)
    assert f"the open question is number {number + 1}" in error["message"]


def test_a_demo_against_an_earlier_answer_is_refused(client: TestClient) -> None:
    state = record(client, "a b c d")["state"]
    question = state["question"]
    assert question["plan"] == ["d", "c", "b", "a"]
    post(client, "/api/answer", {"number": question["number"], "valid": False})
    error = error_of(post(client, "/api/demos", {"demo": ["d", "c", "b", "a"]}), 422)
    assert "contradicts an earlier answer" in error["message"]
    assert client.get("/api/state").json()["demos"] == [["a", "b", "c", "d"]]


def test_questions_in_a_domain_say_when_preconditions_reject_the_plan() -> None:
    client = client_for(create_app(TEA))
    question = client.get("/api/state").json()["question"]
    domain = load_domain(TEA)
    assert question is not None
    assert question["domain_problems"] == [
        str(p) for p in domain.validate(question["plan"]).problems
    ]


# -- deleting demos ---------------------------------------------------------------------------
def test_deleting_a_demo_relearns_the_model(client: TestClient) -> None:
    record(client, "a b c d", "b a c d", "a b d c")
    ids = client.get("/api/state").json()["demo_ids"]
    assert ids == [1, 2, 3]
    state = client.delete("/api/demos/2").json()["state"]
    assert state["demos"] == [["a", "b", "c", "d"], ["a", "b", "d", "c"]]
    assert state["demo_ids"] == [1, 3]
    assert state["model"]["notation"] == "<a b {c d}>"
    assert "gone: r-group {a b}" in state["model"]["diff"]
    error = error_of(client.delete("/api/demos/2"), 409)
    assert "there is no demonstration with id 2 (deleted already?)" in error["message"]
    client.delete("/api/demos/1")
    state = client.delete("/api/demos/3").json()["state"]
    assert state["model"] is None and state["question"] is None and state["can_set_actions"]
    assert client.delete("/api/demos/x").status_code == 404
    again = record(client, "a b c d")["state"]
    assert again["demo_ids"] == [4]  # ids are never reused


def test_two_tabs_never_delete_a_demo_they_did_not_see(client: TestClient) -> None:
    """Tab A and tab B show the same three demos; B deletes the first, then A its third."""
    record(client, "a b c d", "b a c d", "a b d c")
    seen = client.get("/api/state").json()  # both tabs loaded this
    third = seen["demo_ids"][2]
    reply = client.delete(f"/api/demos/{seen['demo_ids'][0]}?version={seen['version']}")
    assert reply.status_code == 200  # tab B
    now = reply.json()["state"]
    # tab A, still showing `seen`: refused, and nothing is deleted
    error = error_of(client.delete(f"/api/demos/{third}?version={seen['version']}"), 409)
    assert error["type"] == "StaleError"
    assert error["expected"] == seen["version"] and error["version"] == now["version"]
    assert (
        "the page is out of date" in error["message"] and "nothing was changed" in error["message"]
    )
    assert client.get("/api/state").json()["demos"] == now["demos"]
    # by id (without a version), it removes exactly the demo A showed
    state = client.delete(f"/api/demos/{third}").json()["state"]
    assert state["demos"] == [["b", "a", "c", "d"]]
    # every other change refuses a stale version too
    stale = {"version": seen["version"]}
    for path, body in [
        ("/api/demos", {"demo": ["d", "c", "b", "a"], **stale}),
        ("/api/answer", {"number": 1, "valid": False, **stale}),
    ]:
        assert error_of(post(client, path, body), 409)["type"] == "StaleError"
    fresh = client.get("/api/state").json()["version"]
    assert post(client, "/api/demos", {"demo": list("dcba"), "version": fresh}).status_code == 200
    for bad in ("x", "-1", "1.5", "9" * 40):
        assert (
            "'version' must be an integer"
            in error_of(client.delete(f"/api/demos/1?version={bad}"), 400)["message"]
        )
    assert error_of(post(client, "/api/demos", {"demo": list("abcd"), "version": "3"}), 400)


# -- downloads ----------------------------------------------------------------------------------
def test_downloads_read_back(client: TestClient) -> None:
    assert error_of(client.get("/api/model.json"), 409)["type"] == "StateError"
    record(client, "a b c d", "b a c d")
    reply = client.get("/api/model.json")
    assert reply.headers["content-disposition"] == 'attachment; filename="task.json"'
    assert TEM.from_json(reply.text) == parse("<{a b} c d>")
    reply = client.get("/api/domain.yaml")
    assert reply.headers["content-disposition"] == 'attachment; filename="task.yaml"'
    domain = load_domain(reply.text)
    assert domain.demonstrations == (tuple("abcd"), tuple("bacd"))
    assert str(domain.model) == "<{a b} c d>"


def test_domain_download_keeps_the_preconditions_and_new_demos() -> None:
    client = client_for(create_app(TEA))
    original = load_domain(TEA)
    demo = TEA_DEMO
    reply = record(client, " ".join(demo))
    assert reply["warnings"] == []
    state = reply["state"]
    text = client.get("/api/domain.yaml").text
    assert text.startswith("# Written by templan studio from ")
    domain = load_domain(text)
    assert domain.precedences == original.precedences and domain.initial == original.initial
    assert domain.demonstrations == (*original.demonstrations, tuple(demo))
    assert str(domain.model) == state["model"]["notation"]
    assert str(domain.count()) == state["domain"]["count"] == state["valid_plans"]["count"]
    name = client.get("/api/domain.yaml").headers["content-disposition"]
    assert name == 'attachment; filename="tea.yaml"'


# -- source files ----------------------------------------------------------------------------------
def test_a_domain_file_gives_actions_demos_and_preconditions() -> None:
    client = client_for(create_app(TEA))
    state = client.get("/api/state").json()
    domain = load_domain(TEA)
    assert [a["name"] for a in state["actions"]] == list(domain.actions)
    boil = next(a for a in state["actions"] if a["name"] == "boil_water")
    assert boil["requires"] == ["kettle_full"] and boil["description"].startswith("Switch")
    milk = next(a for a in state["actions"] if a["name"] == "add_milk")
    assert milk["after"] == ["remove_teabag"]
    assert state["demos"] == [list(d) for d in domain.demonstrations]
    assert state["model"]["notation"] == str(domain.model)
    assert state["domain"]["count"] == str(domain.count())
    assert state["domain"]["precedences"] == [["remove_teabag", "add_milk"]]
    assert state["source"]["kind"] == "domain" and state["source"]["name"] == "tea"
    assert 'class="precedence"' in state["model"]["svg"]


def test_a_demo_breaking_a_precondition_is_recorded_with_a_warning(tmp_path: Path) -> None:
    path = tmp_path / "brew.yaml"
    path.write_text("actions:\n  boil: {}\n  cup: {}\n  pour: {after: [boil]}\n")
    client = client_for(create_app(path))
    reply = record(client, "pour boil cup")
    assert reply["warnings"] == [
        "position 0: 'pour' must come after boil (boil comes later, at position 1)"
    ]
    assert reply["state"]["domain"]["count"] == "0"
    assert any("demonstration" in d for d in reply["state"]["domain"]["diagnostics"])


def test_a_written_model_is_generalised_by_new_demos(tmp_path: Path) -> None:
    path = tmp_path / "written.yaml"
    path.write_text('actions: {a: {}, b: {}, c: {}}\nmodel: "<a b c>"\n')
    client = client_for(create_app(path))
    assert client.get("/api/state").json()["model"]["notation"] == "<a b c>"
    state = record(client, "b a c")["state"]
    assert state["model"]["notation"] == "<{a b} c>"
    domain = load_domain(client.get("/api/domain.yaml").text)
    assert str(domain.model) == "<{a b} c>" and domain.demonstrations == (("b", "a", "c"),)
    state = client.delete("/api/demos/1").json()["state"]
    assert state["model"]["notation"] == "<a b c>"


def test_a_demos_file(tmp_path: Path) -> None:
    path = tmp_path / "series1.txt"
    path.write_text((ROOT / "templan" / "data" / "series1_demos.txt").read_text())
    client = client_for(create_app(path))
    state = client.get("/api/state").json()
    assert state["source"] == {"kind": "demos", "path": str(path), "name": "series1"}
    assert state["model"]["notation"] == "{<[a b c d] e f g> {h i j <k l>}}"
    assert [a["name"] for a in state["actions"]] == list("abcdefghijkl")
    assert state["domain"] is None and len(state["demos"]) == 3
    assert client.get("/api/model.json").headers["content-disposition"].endswith('"series1.json"')


def test_bad_files_fail_before_serving(tmp_path: Path) -> None:
    bad = tmp_path / "bad.txt"
    bad.write_text("a b c\na b\n")
    with pytest.raises(DemoError, match=r"bad.txt:2: missing action 'c'"):
        create_app(bad)
    empty = tmp_path / "empty.txt"
    empty.write_text("# nothing\n")
    with pytest.raises(DemoError, match="no demonstrations in the file"):
        create_app(empty)
    broken = tmp_path / "broken.yaml"
    broken.write_text("actions:\n  a: {after: [b]}\n")
    with pytest.raises(templan.DomainError, match=r"broken.yaml:2:15: unknown action 'b'"):
        create_app(broken)
    with pytest.raises(templan.DomainError, match=r"missing\.yaml"):
        create_app(tmp_path / "missing.yaml")
    with pytest.raises(ValueError, match="give one of"):
        Studio(bad, actions=["a"])


def test_huge_counts_are_sent_as_text(tmp_path: Path) -> None:
    names = [f"a{i}" for i in range(1700)]
    path = tmp_path / "big.yaml"
    path.write_text(json.dumps({"actions": {n: {} for n in names}}))  # JSON is YAML
    client = client_for(create_app(path))
    domain = client.get("/api/state").json()["domain"]
    assert (
        domain["count"] is None and domain["count_text"] == "about 3.0 \u00d7 10^4755 valid plans"
    )


# -- a day's work: the session file ---------------------------------------------------------
def tea_copy(tmp_path: Path) -> Path:
    path = tmp_path / "domain.yaml"
    path.write_text(TEA.read_text())
    return path


def answer_open(client: TestClient, valid: bool) -> dict[str, Any]:
    question = client.get("/api/state").json()["question"]
    assert question is not None
    reply = post(client, "/api/answer", {"number": question["number"], "valid": valid})
    assert reply.status_code == 200, reply.text
    return question  # type: ignore[no-any-return]


def test_the_session_is_saved_after_every_change_and_restored(tmp_path: Path) -> None:
    from templan.studio import session

    source = tea_copy(tmp_path)
    saved = tmp_path / "domain.studio.json"
    assert session.default_path(source) == saved
    first = client_for(create_app(source, save=saved))
    assert not saved.exists()  # nothing to save before a change
    start = first.get("/api/state").json()
    assert start["save"] == {"path": str(saved), "saved": True, "error": None, "restored": None}
    record(first, " ".join(TEA_DEMO))
    assert json.loads(saved.read_text())["demonstrations"][-1] == TEA_DEMO
    first.delete(f"/api/demos/{start['demo_ids'][0]}")  # one of the domain file's own
    answer_open(first, False)
    answer_open(first, False)
    before = first.get("/api/state").json()
    assert before["save"]["saved"] and before["teaching"]["asked"] == 2
    # the server stops; a new one reads the session back
    again = client_for(create_app(source, save=saved))
    after = again.get("/api/state").json()
    assert after["demos"] == before["demos"]
    assert after["question"] == before["question"]  # the learner goes on where it stopped
    assert after["teaching"] == before["teaching"]
    assert after["model"]["notation"] == before["model"]["notation"]
    assert after["save"]["restored"] == {
        "path": str(saved),
        "demos": len(before["demos"]),
        "answers": 2,
        "dropped": 0,
    }
    assert source.read_text() == TEA.read_text()  # the domain file is never written
    # an answer "no" survives the restart: a demo against it is still refused
    rejected = json.loads(saved.read_text())["teaching"]["answers"][0]["plan"]
    error = error_of(post(again, "/api/demos", {"demo": rejected}), 422)
    assert "contradicts an earlier answer" in error["message"]


def test_a_new_task_and_its_answers_survive_a_restart(tmp_path: Path) -> None:
    saved = tmp_path / "kitchen.studio.json"
    first = client_for(create_app(save=saved))
    post(first, "/api/actions", {"actions": ["pick", "place", "pour"]})
    record(first, "pick place pour")
    question = answer_open(first, True)  # a yes is a demonstration too
    answer_open(first, False)
    before = first.get("/api/state").json()
    assert before["demos"][-1] == question["plan"]
    again = client_for(create_app(save=saved)).get("/api/state").json()
    assert [a["name"] for a in again["actions"]] == ["pick", "place", "pour"]
    assert not again["can_set_actions"]
    for key in ("demos", "question", "teaching"):
        assert again[key] == before[key], key
    assert again["model"]["notation"] == before["model"]["notation"]


def test_answers_that_no_longer_fit_are_dropped_not_misapplied(tmp_path: Path) -> None:
    saved = tmp_path / "s.json"
    client = client_for(create_app(actions=["a", "b", "c", "d"], save=saved))
    record(client, "a b c d")
    answer_open(client, False)
    data = json.loads(saved.read_text())
    data["teaching"]["answers"][0]["plan"] = ["d", "a", "b", "c"]  # not what is asked first
    saved.write_text(json.dumps(data))
    studio = Studio(actions=["a", "b", "c", "d"], save=saved)
    assert studio.restored == {"path": str(saved), "demos": 1, "answers": 0, "dropped": 1}
    state = studio.state()
    assert state["teaching"] == {"asked": 0, "valid": 0} and state["demos"] == [list("abcd")]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", "not a studio session (not valid JSON"),
        ('{"actions": {"a": {}}}', "no 'templan_studio_session' key"),
        ('{"templan_studio_session": 99}', "session format 99; this templan reads format 1"),
        (
            '{"templan_studio_session": 1, "actions": ["x", "y"]}',
            "it is the session of another task",
        ),
        (
            '{"templan_studio_session": 1, "actions": ["a", "b"], "demonstrations": [["a"]]}',
            "demonstration 1: missing action 'b'",
        ),
        (
            '{"templan_studio_session": 1, "actions": ["a", "b"], "demonstrations": "ab"}',
            "'demonstrations' must be a list",
        ),
        (
            '{"templan_studio_session": 1, "actions": ["a", "b"], "demonstrations": [], '
            '"teaching": {"from": 3}}',
            "'teaching.from' must be a number from 0 to 0",
        ),
    ],
)
def test_a_session_file_that_does_not_fit_stops_the_studio(
    tmp_path: Path, text: str, message: str
) -> None:
    from templan.studio import SessionError

    saved = tmp_path / "s.json"
    saved.write_text(text)
    with pytest.raises(SessionError, match=re.escape(message)) as caught:
        Studio(actions=["a", "b"], save=saved)
    assert str(caught.value).startswith(str(saved))
    assert isinstance(caught.value, templan.TemplanError)
    assert saved.read_text() == text  # never replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]


def test_a_session_file_is_written_atomically_keeping_mode_and_links(tmp_path: Path) -> None:
    target = tmp_path / "real.json"
    link = tmp_path / "link.json"
    studio = Studio(actions=["a", "b"], save=target)
    studio.add_demo(["a", "b"])
    os.chmod(target, 0o600)
    link.symlink_to(target)
    linked = Studio(actions=["a", "b"], save=link)
    assert linked.restored is not None and linked.restored["demos"] == 1
    linked.add_demo(["b", "a"])
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert (target.stat().st_mode & 0o777) == 0o600
    assert json.loads(target.read_text())["demonstrations"] == [["a", "b"], ["b", "a"]]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]  # no temp
    with pytest.raises(templan.studio.SessionError, match="is a folder"):
        Studio(actions=["a", "b"], save=tmp_path)
    with pytest.raises(templan.studio.SessionError, match="no folder"):
        Studio(actions=["a", "b"], save=tmp_path / "missing" / "s.json")


def test_the_session_file_is_never_the_source(tmp_path: Path) -> None:
    from templan.studio import SessionError

    source = tea_copy(tmp_path)
    (tmp_path / "soft.yaml").symlink_to(source)
    os.link(source, tmp_path / "hard.yaml")
    for save in (source, tmp_path / "soft.yaml", tmp_path / "hard.yaml"):
        with pytest.raises(SessionError, match="is the file the studio reads"):
            Studio(source, save=save)
    assert source.read_text() == TEA.read_text()


def test_a_failed_save_is_shown_and_the_work_is_kept(tmp_path: Path) -> None:
    folder = tmp_path / "sessions"
    folder.mkdir()
    client = client_for(create_app(actions=["a", "b"], save=folder / "s.json"))
    record(client, "a b")
    for item in folder.iterdir():
        item.unlink()
    folder.rmdir()
    folder.write_text("now a file")  # writing into it fails from here on
    state = record(client, "b a")["state"]
    assert state["save"]["saved"] is False
    assert state["save"]["error"].startswith(f"could not save the session to {folder / 's.json'}: ")
    assert state["demos"] == [["a", "b"], ["b", "a"]]  # kept in memory


def test_without_a_session_file_nothing_is_written(tmp_path: Path) -> None:
    path = tmp_path / "tea.yaml"
    path.write_text(TEA.read_text())
    before = {p: p.stat().st_mtime_ns for p in tmp_path.iterdir()}
    client = client_for(create_app(path))
    state = record(client, " ".join(TEA_DEMO))["state"]
    assert state["save"] == {"path": None, "saved": False, "error": None, "restored": None}
    client.get("/api/domain.yaml")
    client.get("/api/model.json")
    assert {p: p.stat().st_mtime_ns for p in tmp_path.iterdir()} == before


def test_the_command_saves_next_to_the_source_unless_told(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from click.testing import CliRunner

    import templan.studio as studio_pkg
    from templan.cli import cli

    calls: list[dict[str, Any]] = []
    monkeypatch.setattr(studio_pkg, "serve", lambda source, **kw: calls.append(kw))
    source = tea_copy(tmp_path)
    runner = CliRunner()
    assert runner.invoke(cli, ["studio", str(source)]).exit_code == 0
    assert runner.invoke(cli, ["studio", str(source), "--save", "x.json"]).exit_code == 0
    assert runner.invoke(cli, ["studio", str(source), "--no-save"]).exit_code == 0
    assert runner.invoke(cli, ["studio"]).exit_code == 0
    assert [c["save"] for c in calls] == [
        str(tmp_path / "domain.studio.json"),
        "x.json",
        None,
        None,
    ]
    result = runner.invoke(cli, ["studio", "--save", "x.json", "--no-save"])
    assert result.exit_code == 2 and "not both" in result.stderr


def test_a_shipped_example_keeps_its_session_in_the_current_folder() -> None:
    from templan.studio import default_path

    package = Path(templan.__file__).resolve().parent
    inside = package / "data" / "domains" / "tea" / "domain.yaml"  # as the wheel installs it
    assert default_path(inside) == Path("tea.studio.json")
    assert default_path(package / "data" / "series1_demos.txt") == Path("series1_demos.studio.json")
    assert default_path(TEA) == TEA.with_name("domain.studio.json")  # a checkout: next to it


def test_in_words_counts_as_the_header_does() -> None:
    state = client_for(create_app(TEA)).get("/api/state").json()
    domain = load_domain(TEA)
    header = state["valid_plans"]["count_text"]
    assert header == f"{domain.count()} valid plans" == "24 valid plans"
    first = state["model"]["explain"].splitlines()[0]
    assert first == (
        "12 actions in 4 groups (2 in order, 2 in any order); "
        "with the domain's preconditions, 24 valid plans (the model alone allows 144)."
    )
    rest = state["model"]["explain"].splitlines()[1:]
    assert rest == domain.model.explain().splitlines()[1:]
    # without a domain, the model's own count is the header's
    plain = client_for(create_app(SERIES1)).get("/api/state").json()
    assert plain["valid_plans"]["count_text"] in plain["model"]["explain"].splitlines()[0]


# -- never blocking: counting in the background, searches with budgets ---------------------
def hard_domain(n: int = 60, p: float = 0.05, seed: int = 1) -> dict[str, Any]:
    """A random partial order on `n` actions: its orders take minutes to count."""
    import random

    rng = random.Random(seed)
    actions: dict[str, Any] = {}
    for j in range(n):
        after = [f"x{i}" for i in range(j) if rng.random() < p]
        actions[f"x{j}"] = {"after": after} if after else {}
    return {"name": "poset", "actions": actions}


calls_models: dict[int, list[str]] = {}  # the model each fake count was asked about


def slow_count(monkeypatch: pytest.MonkeyPatch, attempts: int, value: int | None) -> list[Any]:
    """Make Domain.count run out of its budget `attempts` times (then give `value`)."""
    from templan.domain import Domain

    calls: list[Any] = []
    models: list[str] = []
    calls_models[id(calls)] = models

    def count(self: Domain, *, max_states: Any = None, max_seconds: Any = None) -> int:
        calls.append((max_states, max_seconds))
        models.append(str(self.model))
        if value is None or len(calls) <= attempts:
            time.sleep(0 if max_states else min(max_seconds, 0.05))
            raise templan.BudgetExceededError(
                "count",
                states=len(calls),
                max_states=max_states,
                max_seconds=max_seconds,
                lower_bound=10 * len(calls),
            )
        return value

    monkeypatch.setattr(Domain, "count", count)
    return calls


def test_a_long_count_goes_on_in_the_background(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = slow_count(monkeypatch, attempts=3, value=24)
    studio = Studio(TEA, count_wait=0)
    state = studio.state()  # answers at once
    assert state["valid_plans"]["status"] == "counting"
    assert state["valid_plans"]["count"] is None
    assert state["valid_plans"]["count_text"].startswith("counting…")
    assert "counting…" in state["model"]["explain"].splitlines()[0]
    assert studio.settle(30)
    done = studio.state()["valid_plans"]
    assert done == {
        "count": "24",
        "count_text": "24 valid plans",
        "status": "exact",
        "lower_bound": None,
    }
    assert calls == [(None, 0.25), (None, 0.5), (None, 1.0), (None, 2.0)]  # growing budgets
    calls.clear()
    studio.state()
    assert calls == []  # cached for this model


def test_a_count_out_of_budget_gives_a_lower_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    slow_count(monkeypatch, attempts=0, value=None)
    studio = Studio(TEA, count_seconds=0.3, count_wait=0)
    assert studio.state()["domain"]["status"] == "counting"
    assert studio.settle(30)
    plans = studio.state()["valid_plans"]
    assert plans["status"] == "at_least" and plans["count"] is None
    bound = int(plans["lower_bound"])
    assert bound >= 20 and plans["count_text"].startswith(f"at least {bound} valid plans")
    assert "not counted to the end" in plans["count_text"]


def test_a_count_for_a_model_that_is_gone_stops(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = slow_count(monkeypatch, attempts=0, value=None)
    models = calls_models[id(calls)]
    source = tmp_path / "abc.yaml"
    source.write_text("actions: {a: {}, b: {}, c: {}}\ndemonstrations: [[a, b, c]]\n")
    studio = Studio(source, count_seconds=60, count_wait=0)
    old = str(studio.model)
    assert studio.state()["valid_plans"]["status"] == "counting"
    studio.add_demo(["b", "a", "c"])  # another model: the first count is not wanted any more
    new = str(studio.model)
    assert new != old
    time.sleep(1.0)  # the old count stops at its next attempt (each takes 0.05 s here)
    asked = models.count(old)
    time.sleep(0.6)
    assert models.count(old) == asked  # stopped
    assert models.count(new) >= 2  # the new model's count goes on
    studio.close()
    time.sleep(0.6)
    total = len(calls)
    time.sleep(0.6)
    assert len(calls) == total  # closed: nothing counts any more
    assert studio.settle(1)
    # the old model back (the new demo deleted): its count resumes, from the cache
    studio.remove_demo(studio.state()["demo_ids"][-1])
    assert str(studio.model) == old


def test_other_requests_are_answered_while_one_searches(monkeypatch: pytest.MonkeyPatch) -> None:
    import threading

    from templan.domain.planner import Planner

    release = threading.Event()
    entered = threading.Event()
    original = Planner._next_leaves

    def blocked(self: Planner) -> Any:
        entered.set()
        release.wait(30)
        return original(self)

    monkeypatch.setattr(Planner, "_next_leaves", blocked)
    with running(TEA) as server:
        direct = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        answers: list[Any] = []

        def ask_next() -> None:
            request = urllib.request.Request(
                server.url + "api/next",
                data=b'{"prefix": []}',
                headers={"Content-Type": "application/json"},
            )
            with direct.open(request, timeout=60) as reply:
                answers.append(json.load(reply))

        worker = threading.Thread(target=ask_next)
        worker.start()
        assert entered.wait(30)
        try:
            started = time.monotonic()
            with direct.open(server.url + "api/state", timeout=30) as reply:
                assert reply.status == 200  # while the planner is busy
            assert time.monotonic() - started < 10
            assert answers == []
        finally:
            release.set()
            worker.join(60)
        assert answers and answers[0]["valid_next"]


def test_a_planner_out_of_budget_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    from templan.domain.planner import Planner

    original = Planner._next_leaves
    original_completes = Planner._completes

    def out_of_budget(self: Planner) -> None:
        if len(self.prefix) >= 3:
            raise templan.BudgetExceededError("plan", states=9, seconds=2.0, max_seconds=2.0)

    def after_three(self: Planner) -> Any:
        out_of_budget(self)
        return original(self)

    def completes_after_three(self: Planner, leaf: int) -> bool:
        out_of_budget(self)  # a plan's check counts only the completions of its next action
        return original_completes(self, leaf)

    monkeypatch.setattr(Planner, "_next_leaves", after_three)
    monkeypatch.setattr(Planner, "_completes", completes_after_three)
    client = client_for(create_app(TEA))
    error = error_of(post(client, "/api/next", {"prefix": TEA_DEMO[:3]}), 503)
    assert error["type"] == "BudgetExceededError" and error["operation"] == "plan"
    assert "stopped after 9 states" in error["message"]
    assert post(client, "/api/next", {"prefix": TEA_DEMO[:2]}).status_code == 200
    reply = post(client, "/api/check", {"plan": TEA_DEMO}).json()
    assert reply["ok"] and reply["first"] is None  # the verdict is exact all the same
    assert reply["undecided"]["position"] == 3
    assert "stopped after 9 states" in reply["undecided"]["message"]


def test_ctrl_c_stops_the_server_promptly_while_it_searches(tmp_path: Path) -> None:
    import signal
    import threading

    source = tmp_path / "slow.yaml"
    source.write_text(json.dumps(hard_domain()))  # JSON is YAML
    command = [sys.executable, "-m", "templan", "studio", str(source), "--port", "0", "--json"]
    proc = subprocess.Popen(
        [*command, "--no-save"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        lines = [proc.stdout.readline()]  # type: ignore[union-attr]
        while "}" not in lines[-1]:
            lines.append(proc.stdout.readline())  # type: ignore[union-attr]
        url = json.loads("".join(lines))["url"]
        direct = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        with direct.open(url + "api/state", timeout=60) as reply:
            state = json.load(reply)
        # the background count is running (if not, make hard_domain() harder)
        assert state["valid_plans"]["status"] == "counting"

        def ask() -> None:  # a planner question in flight too
            request = urllib.request.Request(
                url + "api/next",
                data=b'{"prefix": []}',
                headers={"Content-Type": "application/json"},
            )
            try:
                direct.open(request, timeout=60).read()
            except OSError:
                pass

        threading.Thread(target=ask, daemon=True).start()
        time.sleep(0.3)
        port = int(url.rsplit(":", 1)[1].strip("/"))
        started = time.monotonic()
        proc.send_signal(signal.SIGINT)
        while True:  # the server stops listening ...
            with socket.socket() as probe:
                if probe.connect_ex(("127.0.0.1", port)) != 0:
                    break
            time.sleep(0.01)
        closed = time.monotonic() - started
        proc.wait(timeout=30)  # ... and the process ends (Python's own teardown after that)
        took = time.monotonic() - started
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate(timeout=30)
    print(f"stopped listening in {closed:.3f} s, exited in {took:.3f} s")
    # The second of the issue is measured by benchmarks/bench_studio.py; here the bounds
    # leave room for a loaded CI machine (1.05 s was seen once at load 4) while still
    # failing a server that waits for its search (the count runs for 30 s and more).
    assert closed < 5.0, f"took {closed:.2f} s to stop listening"
    assert took < 10.0, f"took {took:.2f} s to exit"


# -- HTTP details, and one app per studio ------------------------------------------------------
def test_unknown_paths_and_methods_answer_json(client: TestClient) -> None:
    assert error_of(client.get("/api/nothing"), 404)["type"] == "HTTPError"
    assert error_of(client.get("/api/demos"), 405)["type"] == "HTTPError"
    assert error_of(client.put("/api/state"), 405)["type"] == "HTTPError"


def test_only_loopback_host_names_are_answered_by_default() -> None:
    app = create_app(actions=["a", "b"])
    for base in ("http://127.0.0.1", "http://localhost:8765", "http://[::1]:8765"):
        assert TestClient(app, base_url=base).get("/api/state").status_code == 200
    foreign = TestClient(app, base_url="http://attacker.example")
    error = error_of(foreign.get("/api/state"), 400)
    assert error["type"] == "HostError" and "--allow-host" in error["message"]
    assert error_of(foreign.post("/api/demos", json={"demo": ["a", "b"]}), 400)
    assert app.state.studio.state()["demos"] == []
    assert not foreign.post("/api/demos", json={"demo": ["a", "b"]}).is_success
    anywhere = create_app(actions=["a", "b"], allowed_hosts=None)
    assert TestClient(anywhere, base_url="http://attacker.example").get("/").status_code == 200
    named = create_app(actions=["a", "b"], allowed_hosts="Studio.Local")
    assert TestClient(named, base_url="http://studio.local:80").get("/").status_code == 200


def asgi_status(app: Any, host: str, server: tuple[str, int], method: str = "GET") -> int:
    """Call `app` directly, as uvicorn would for a connection that arrived at `server`."""
    import asyncio

    scope = {
        "type": "http",
        "asgi": {"version": "3.0"},
        "http_version": "1.1",
        "method": method,
        "scheme": "http",
        "path": "/api/state",
        "raw_path": b"/api/state",
        "query_string": b"",
        "root_path": "",
        "headers": [(b"host", host.encode())],
        "client": ("192.0.2.9", 50000),
        "server": server,
    }
    sent: list[dict[str, Any]] = []

    async def receive() -> dict[str, Any]:
        return {"type": "http.request", "body": b"", "more_body": False}

    async def send(message: dict[str, Any]) -> None:
        sent.append(message)

    asyncio.run(app(scope, receive, send))
    return int(sent[0]["status"])


def test_every_interface_keeps_a_host_allow_list(monkeypatch: pytest.MonkeyPatch) -> None:
    """``--host 0.0.0.0`` does not turn the Host check off (DNS rebinding)."""
    import templan.studio as studio_pkg

    monkeypatch.setattr(socket, "gethostname", lambda: "Lab-PC")
    monkeypatch.setattr(socket, "getfqdn", lambda *a: "lab-pc.example.org")
    names = studio_pkg.host_names("0.0.0.0")
    assert names == ("127.0.0.1", "localhost", "::1", "lab-pc", "lab-pc.example.org")
    assert studio_pkg.host_names("::", ["Kiosk.Local", "[fd00::5]"])[-2:] == (
        "kiosk.local",
        "fd00::5",
    )
    for bad in ("", "http://lab-pc", "lab pc", "lab-pc/x", "*"):
        with pytest.raises(ValueError, match="not a host name"):
            studio_pkg.host_names("0.0.0.0", [bad])
    app = create_app(actions=["a", "b"], allowed_hosts=names)
    arrived = ("10.1.2.3", 8765)  # the address a client on the network connected to
    assert asgi_status(app, "10.1.2.3:8765", arrived) == 200
    assert asgi_status(app, "lab-pc:8765", arrived) == 200
    assert asgi_status(app, "LAB-PC.example.org:8765", arrived) == 200
    assert asgi_status(app, "127.0.0.1:8765", ("127.0.0.1", 8765)) == 200
    assert asgi_status(app, "attacker.example:8765", arrived) == 400  # DNS rebinding
    assert asgi_status(app, "10.1.2.4:8765", arrived) == 400  # not the address reached
    assert asgi_status(app, "10.1.2.3:8765", ("attacker.example", 80)) == 400
    # what serve() builds for --host 0.0.0.0 refuses a foreign name too, and says why
    built: list[Any] = []

    class FakeServer:
        def __init__(self, app: Any):
            built.append(app)

        def run(self, sockets: list[socket.socket]) -> None:
            pass

    monkeypatch.setattr(studio_pkg, "_server", FakeServer)
    lines: list[str] = []
    warnings: list[str] = []
    studio_pkg.serve(
        host="0.0.0.0", port=0, allow_hosts=["kiosk"], echo=lines.append, warn=warnings.append
    )
    (served,) = built
    assert error_of(TestClient(served, base_url="http://evil.example").get("/"), 400)
    assert TestClient(served, base_url="http://kiosk:8765").get("/").status_code == 200
    assert TestClient(served, base_url="http://lab-pc:8765").get("/").status_code == 200
    (warning,) = [w for w in warnings if "listening" in w]
    assert "listening on all interfaces (0.0.0.0)" in warning
    assert "can see the recorded demonstrations and change them" in warning
    assert "lab-pc" in warning and "--allow-host" in warning
    assert lines[0].startswith("templan studio: http://127.0.0.1:")  # a URL that works here


def test_another_loopback_address_accepts_its_own_printed_url() -> None:
    """``--host 127.0.0.2``: the URL the studio prints is one it answers."""
    with running(actions=["a", "b"], host="127.0.0.2") as server:
        assert server.url.startswith("http://127.0.0.2:")
        direct = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        with direct.open(server.url + "api/state", timeout=30) as reply:
            assert reply.status == 200
        own = server.url.rstrip("/")
        request = urllib.request.Request(
            server.url + "api/demos",
            data=json.dumps({"demo": ["b", "a"]}).encode(),
            headers={
                "Content-Type": "application/json",
                "Origin": own,
                "Sec-Fetch-Site": "same-origin",
            },
        )
        with direct.open(request, timeout=30) as reply:
            assert reply.status == 200
        assert str(server.studio.model) == "<b a>"


@pytest.mark.parametrize(
    "headers",
    [
        {"Origin": "http://evil.example"},
        {"Origin": "http://evil.example", "Sec-Fetch-Site": "cross-site"},
        {"Sec-Fetch-Site": "cross-site"},
        {"Sec-Fetch-Site": "same-site"},  # another port of this machine is another site
        {"Origin": "http://127.0.0.1:9999"},
        {"Origin": "https://127.0.0.1"},
        {"Origin": "null"},
    ],
)
def test_a_change_from_another_web_site_is_refused(headers: dict[str, str]) -> None:
    client = client_for(create_app(actions=["a", "b"]))
    record(client, "a b")
    before = client.get("/api/state").json()
    for method, path, body in [
        ("POST", "/api/demos", {"demo": ["b", "a"]}),
        ("POST", "/api/answer", {"number": 1, "valid": True}),
        ("DELETE", "/api/demos/1", None),
    ]:
        reply = client.request(method, path, json=body, headers=headers)
        error = error_of(reply, 403)
        assert error["type"] == "OriginError", (method, path)
        assert "takes changes only from its own page, http://127.0.0.1" in error["message"]
    assert client.get("/api/state").json() == before
    # reading is not a change: the browser keeps other sites from reading the answer
    assert client.get("/api/state", headers=headers).status_code == 200


def test_a_change_from_the_studios_own_page_is_accepted() -> None:
    client = TestClient(create_app(actions=["a", "b"]), base_url="http://localhost:8765")
    for headers in [
        {"Origin": "http://localhost:8765", "Sec-Fetch-Site": "same-origin"},
        {"Origin": "HTTP://LOCALHOST:8765"},
        {"Sec-Fetch-Site": "none"},
        {},  # not a browser: curl, scripts
    ]:
        assert client.post("/api/next", json={"prefix": []}, headers=headers).status_code == 200
    own = {"Origin": "http://localhost:8765"}
    assert client.post("/api/demos", json={"demo": ["b", "a"]}, headers=own).status_code == 200


@pytest.mark.parametrize("depth", [1000, 100_000])
def test_a_deeply_nested_body_is_a_json_400(client: TestClient, depth: int) -> None:
    for body in [
        b"[" * depth + b"]" * depth,
        b'{"demo": ' + b"[" * depth + b"]" * depth + b"}",
        b'{"demo": ' + b'{"a": ' * depth + b"1" + b"}" * depth + b"}",
    ]:
        reply = client.post(
            "/api/demos", content=body, headers={"content-type": "application/json"}
        )
        error = error_of(reply, 400)
        assert error["type"] == "RequestError" and "nested too deeply" in error["message"]
    assert client.get("/api/state").json()["demos"] == []


def test_odd_json_values_are_400s_not_500s(client: TestClient) -> None:
    for body, message in [
        (b'{"demo": ["\\ud800", "b", "c", "d"]}', "lone surrogate"),
        (b'{"prefix": ["a", "\\udfff"]}', "lone surrogate"),
        (b'{"demo": ["a"], "version": NaN}', "'version' must be an integer"),
        (b'{"demo": ["a"], "version": 1e999}', "'version' must be an integer"),
        (b'{"demo": ["a"], "version": ' + b"9" * 5000 + b"}", "not valid JSON"),
        (b'{"' + b"k" * 5000 + b'": 1}', "unknown key 'kkkk"),
    ]:
        path = "/api/next" if b"prefix" in body else "/api/demos"
        reply = client.post(path, content=body, headers={"content-type": "application/json"})
        error = error_of(reply, 400)
        assert message in error["message"], body[:60]
        assert len(error["message"]) < 300


def test_an_internal_error_is_a_json_500(monkeypatch: pytest.MonkeyPatch) -> None:
    app = create_app(actions=["a", "b"])

    def broken(self: Studio) -> Any:
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(Studio, "state", broken)
    client = TestClient(app, base_url=LOCAL, raise_server_exceptions=False)
    error = error_of(client.get("/api/state"), 500)
    assert error["type"] == "InternalError" and "ZeroDivisionError" in error["message"]


def test_the_command_refuses_a_bad_allow_host() -> None:
    from click.testing import CliRunner

    from templan.cli import cli

    result = CliRunner().invoke(cli, ["studio", "--allow-host", "http://lab/", "--port", "0"])
    assert result.exit_code == 2 and "not a host name" in result.stderr
    result = CliRunner().invoke(cli, ["studio", "--help"])
    assert "--allow-host NAME" in result.stdout


def test_each_app_has_its_own_studio() -> None:
    one, two = create_app(actions=["a", "b"]), create_app(actions=["a", "b"])
    record(client_for(one), "a b")
    assert client_for(two).get("/api/state").json()["demos"] == []
    studio = Studio(actions=["x", "y"])
    served = create_app(studio)
    assert served.state.studio is studio
    record(client_for(served), "y x")
    assert str(studio.model) == "<y x>"


def test_importing_templan_studio_stays_light() -> None:
    code = (
        "import sys, templan, templan.studio; "
        "print(sorted(m for m in ('starlette', 'uvicorn', 'yaml', 'httpx') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_missing_extra_names_it(monkeypatch: pytest.MonkeyPatch) -> None:
    import templan.studio

    monkeypatch.delattr(templan.studio, "app", raising=False)
    for name in list(sys.modules):
        if name == "templan.studio.app" or name.split(".")[0] == "starlette":
            monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "starlette", None)
    with pytest.raises(ImportError, match=r'pip install "templan\[studio\]"'):
        create_app(actions=["a"])
    monkeypatch.setitem(sys.modules, "uvicorn", None)
    with pytest.raises(ImportError, match=r'pip install "templan\[studio\]"'):
        templan.studio.serve(port=0)


# -- serving ------------------------------------------------------------------------------------
def test_running_listens_on_loopback_only() -> None:
    with running(actions=["a", "b"]) as server:
        assert server.url.startswith("http://127.0.0.1:")
        host, port = server._sock.getsockname()[:2]
        assert host == "127.0.0.1"
        request = urllib.request.Request(
            server.url + "api/demos",
            data=json.dumps({"demo": ["b", "a"]}).encode(),
            headers={"Content-Type": "application/json"},
        )
        direct = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        with direct.open(request) as reply:
            assert json.load(reply)["state"]["model"]["notation"] == "<b a>"
        assert str(server.studio.model) == "<b a>"
    with socket.socket() as probe:  # stopped: the port is closed again
        assert probe.connect_ex(("127.0.0.1", port)) != 0


def test_serve_reads_binds_prints_then_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    import templan.studio as studio_pkg

    ran: list[Any] = []

    class FakeServer:
        def __init__(self, app: Any):
            self.app = app

        def run(self, sockets: list[socket.socket]) -> None:
            ran.append((self.app, sockets[0].getsockname()))

    monkeypatch.setattr(studio_pkg, "_server", FakeServer)
    lines: list[str] = []
    warnings: list[str] = []
    studio_pkg.serve(TEA, port=0, echo=lines.append, warn=warnings.append)
    ((app, (host, port)),) = ran
    assert host == "127.0.0.1" and lines == [
        f"templan studio: http://127.0.0.1:{port}/  (press Ctrl+C to stop)"
    ]
    assert warnings == [
        "templan studio: the session is not saved to a file (give --save FILE to keep it)"
    ]
    assert app.state.studio.state()["source"]["name"] == "tea"
    warnings.clear()
    ran.clear()
    studio_pkg.serve(host="0.0.0.0", port=0, echo=lines.append, warn=warnings.append)
    assert ran[0][1][0] == "0.0.0.0"
    assert ran[0][0].state.studio.state()["can_set_actions"]
    assert "anyone who can reach this machine" in warnings[1]
    # a bad file fails before anything listens, a busy port before anything is printed
    lines.clear()
    with pytest.raises(templan.DomainError):
        studio_pkg.serve(Path("nowhere.yaml"), port=0, echo=lines.append)
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        with pytest.raises(OSError):
            studio_pkg.serve(port=busy.getsockname()[1], echo=lines.append)
    assert lines == []
    with pytest.raises(ValueError, match="port"):
        studio_pkg.serve(port=70000, echo=lines.append)


def test_is_loopback() -> None:
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("[::1]")
    assert is_loopback("localhost") and is_loopback("127.5.0.1")
    assert not is_loopback("0.0.0.0") and not is_loopback("::") and not is_loopback("example.org")


def test_docs_page_lists_every_endpoint() -> None:
    text = (ROOT / "docs" / "studio.md").read_text(encoding="utf-8")
    app = create_app(actions=["a"])
    for route in app.routes:
        path = re.sub(r":\w+\}", "}", getattr(route, "path", ""))
        if path.startswith("/api"):
            for method in sorted(route.methods - {"HEAD"}):  # type: ignore[union-attr]
                assert f"`{method} {path}`" in text, (method, path)
    assert os.path.exists(ROOT / "docs" / "img" / "studio_record.png")


def test_request_size_of_a_large_demo_fits_the_default_limit() -> None:
    names = [f"action_{i:05d}" for i in range(20000)]
    body = json.dumps({"demo": names}).encode()
    assert len(body) < MAX_BODY
    studio = Studio(actions=names)
    client = client_for(create_app(studio))
    reply = client.post("/api/demos", content=body, headers={"content-type": "application/json"})
    assert reply.status_code == 200
    assert studio.model is not None and studio.model.count() == 1


def test_a_100000_deep_chain_at_the_default_recursion_limit() -> None:
    n = 100_000
    assert sys.getrecursionlimit() <= 10_000
    chain = parse("".join(f"{{a{i} " for i in range(n - 1)) + f"a{n - 1}" + "}" * (n - 1))
    # A slow machine must not turn a 100,000-action answer into a budget error (503).
    studio = Studio(model=chain, question_seconds=120, count_seconds=120)
    client = client_for(create_app(studio))
    state = client.get("/api/state").json()
    assert state["model"]["svg"] is None and state["model"]["explain"] is None
    assert state["model"]["count_text"] == "about 5.0 \u00d7 10^30102 valid plans"
    assert state["source"]["kind"] == "model" and len(state["actions"]) == n
    names = [f"a{i}" for i in range(n)]
    reply = post(client, "/api/next", {"prefix": names[: n // 2]}).json()
    assert reply["valid_next"] == names[n // 2 :]  # nested r-groups: any end
    backwards = names[::-1]
    assert post(client, "/api/check", {"plan": backwards}).json()["ok"]
    reply = post(client, "/api/demos", {"demo": backwards}).json()
    assert not reply["changed"] and reply["state"]["demos"] == [backwards]
    error = error_of(post(client, "/api/actions", {"actions": ["x"]}), 409)
    assert error["message"] == "the actions come from the model"


def test_a_model_to_start_from() -> None:
    studio = Studio(model=parse("<a b c>"))
    state = record(client_for(create_app(studio)), "b a c")["state"]
    assert state["model"]["notation"] == "<{a b} c>"
    assert "gone" not in state["model"]["diff"] and state["model"]["svg"] is not None
    with pytest.raises(ValueError, match="give one of"):
        Studio(actions=["a"], model=parse("<a b>"))
