"""Loading domains: YAML and dicts, every DomainError with its file:line:column."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from templan import DomainError, InconsistentDomainError, TemplanError, parse
from templan.domain import Action, Domain, load_domain

DATA = Path(__file__).resolve().parent / "data" / "domains"

TEA = """\
name: tea
description: Make a cup of tea.
initial: [kettle_empty]
goal: [tea_ready]
actions:
  fill_kettle: {requires: [kettle_empty], adds: [kettle_full], deletes: [kettle_empty]}
  boil: {requires: [kettle_full], adds: [water_hot], description: Switch the kettle on.}
  get_cup: {}
  add_teabag: {after: [get_cup]}
  pour: {requires: [water_hot], after: [add_teabag], adds: [tea_ready]}
demonstrations:
  - [fill_kettle, boil, get_cup, add_teabag, pour]
  - [get_cup, add_teabag, fill_kettle, boil, pour]
"""


def first_line(err: pytest.ExceptionInfo[DomainError]) -> str:
    return str(err.value).splitlines()[0]


def test_load_text() -> None:
    domain = load_domain(TEA)
    assert domain.name == "tea"
    assert domain.description == "Make a cup of tea."
    assert domain.path == "<string>"
    assert str(domain.model) == "<{<fill_kettle boil> <get_cup add_teabag>} pour>"
    assert domain.initial == {"kettle_empty"} and domain.goal == {"tea_ready"}
    assert list(domain.actions) == ["fill_kettle", "boil", "get_cup", "add_teabag", "pour"]
    assert domain.actions["boil"] == Action(
        "boil", requires=("kettle_full",), adds=("water_hot",), description="Switch the kettle on."
    )
    assert domain.precedences == (("get_cup", "add_teabag"), ("add_teabag", "pour"))
    assert domain.demonstrations[1][0] == "get_cup"
    assert domain.facts == {"kettle_empty", "kettle_full", "water_hot", "tea_ready"}
    assert domain.has_state
    assert domain.count() == 2
    with pytest.raises(TypeError):
        domain.actions["x"] = Action("x")  # type: ignore[index]
    m = domain.model
    m.add(["pour", "get_cup", "add_teabag", "fill_kettle", "boil"])
    assert domain.model != m, "the model property returns a copy"


def test_load_file_path_stream_and_bytes(tmp_path: Path) -> None:
    path = tmp_path / "tea.yaml"
    path.write_text(TEA)
    for source in (path, str(path)):
        domain = load_domain(source)
        assert domain.path == str(path)
        assert domain.count() == 2
    with open(path) as f:
        assert load_domain(f).path == str(path)
    stream = io.StringIO(TEA)
    assert load_domain(stream).path == "<stream>"
    assert load_domain(TEA.encode()).path == "<string>"
    nameless = tmp_path / "kitchen.yaml"
    nameless.write_text("actions: {a: {}, b: {}}\n")
    assert load_domain(nameless).name == "kitchen"
    assert load_domain("actions: {a: {}}\n").name == "domain"


def test_missing_and_unreadable_files(tmp_path: Path) -> None:
    with pytest.raises(DomainError, match=r"^nope\.yaml: cannot read the domain file"):
        load_domain("nope.yaml")
    with pytest.raises(DomainError, match="pass a string with a line break"):
        load_domain("actions: {a: {}}")
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes("name: caf\xe9\n".encode("latin-1"))
    with pytest.raises(DomainError, match=r"latin1\.yaml:1:10: not UTF-8 text \(byte 0xe9\)$"):
        load_domain(bad)
    bad.write_bytes(b"name: x\nactions: {a\x80: {}}\n")  # the line and column of the byte
    with pytest.raises(DomainError, match=r"latin1\.yaml:2:12: not UTF-8 text \(byte 0x80\)$"):
        load_domain(bad)
    with pytest.raises(TypeError, match="not int"):
        load_domain(3)  # type: ignore[arg-type]


# -- every DomainError, with its location ---------------------------------------------------
CASES = [
    (
        "name: x\nactions: {a: [1, 2}\n",
        "<string>:2:19: YAML syntax error: expected ',' or ']', but got '}'"
        " (while parsing a flow sequence at line 2)",
    ),
    (
        "actions: {a: {}}\n---\nactions: {b: {}}\n",
        "<string>:2:1: YAML syntax error: found another document"
        " (expected a single document in the stream at line 1)",
    ),
    ("# nothing\n", "<string>:1:1: empty domain file: expected a mapping with an 'actions' key"),
    ("- a\n- b\n", "<string>:1:1: a domain must be a mapping with an 'actions' key, found a list"),
    ("name: x\n", "<string>:1:1: missing key 'actions' (every domain lists its actions)"),
    ("actions: {}\n", "<string>:1:10: actions must list at least one action"),
    ("actions: [a, b]\n", "<string>:1:10: actions must be a mapping, found a list"),
    (
        "name: x\ngoals: [a]\nactions:\n  a: {}\n",
        "<string>:2:1: unknown key 'goals'; expected one of: name, description, initial, goal,"
        " actions, demonstrations, model, distances, start, transitions (did you mean 'goal'?)",
    ),
    (
        "actions:\n  a: {require: [x]}\n",
        "<string>:2:7: unknown key 'require' in action 'a'; expected one of: description,"
        " requires, adds, deletes, after, cost, location (did you mean 'requires'?)",
    ),
    (
        "initial: hand_empty\nactions:\n  a: {}\n",
        "<string>:1:10: initial must be a list of names, found a string (write [hand_empty])",
    ),
    (
        "actions:\n  a: {requires: x}\n",
        "<string>:2:17: requires of 'a' must be a list of names, found a string (write [x])",
    ),
    (
        "actions:\n  a: {adds: {x: 1}}\n",
        "<string>:2:13: adds of 'a' must be a list of names, found a mapping",
    ),
    (
        "actions:\n  a: {deletes: [[x]]}\n",
        "<string>:2:17: deletes of 'a' lists a list, expected a name",
    ),
    (
        "actions:\n  a: {requires: [x y]}\n",
        "<string>:2:18: bad name 'x y' in requires of 'a' (names are non-empty, without"
        " whitespace)",
    ),
    (
        "actions:\n  a: {requires: [x, x]}\n",
        "<string>:2:21: 'x' is listed twice in requires of 'a'",
    ),
    (
        "actions:\n  b: 5\n",
        "<string>:2:6: action 'b' must map to its keys (description, requires, adds, deletes,"
        " after, cost, location) or be empty, found a number",
    ),
    (
        "actions:\n  a: {description: [x]}\n",
        "<string>:2:20: description of 'a' must be a string, found a list",
    ),
    ("name: [x]\nactions: {a: {}}\n", "<string>:1:7: name must be a string, found a list"),
    (
        "actions:\n  grasp: {}\n  lift: {after: [grsp]}\n",
        "<string>:3:18: unknown action 'grsp' in after of 'lift' (did you mean 'grasp'?)",
    ),
    ("actions:\n  a: {after: [a]}\n", "<string>:2:15: action 'a' cannot come after itself"),
    (
        "actions:\n  a: {}\n  b: {requires: [a]}\n",
        "<string>:3:18: requires of 'b' names the action 'a', which is not a fact (no action"
        " adds it); to run 'b' only after 'a', write after: [a]",
    ),
    ("actions:\n  a: {}\n  a: {}\n", "<string>:3:3: duplicate key 'a' (first at line 2)"),
    (
        "actions:\n  'pick up': {}\n",
        "<string>:2:3: bad action name 'pick up' (names are non-empty, without whitespace or"
        " any of <>{}[],)",
    ),
    (
        "actions:\n  ? [a, b]\n  : {}\n",
        "<string>:2:5: keys must be plain names, not lists or mappings",
    ),
    (
        "actions:\n  a: !!python/object:os.system {}\n",
        "<string>:2:6: YAML tag 'tag:yaml.org,2002:python/object:os.system' is not allowed in a"
        " domain file",
    ),
    (
        "actions: {a: {}, b: {}}\ndemonstrations: [a, b]\n",
        "<string>:2:17: demonstrations must be a list of demonstrations, each a list of action"
        " names; found one list of names (write [[a, b, c]] for a single demonstration)",
    ),
    (
        "actions: {a: {}, b: {}}\ndemonstrations: [[a, b], a b]\n",
        "<string>:2:26: demonstration 2 must be a list of action names, found a string"
        " (write [a, b] or a block list)",
    ),
    (
        "actions: {a: {}, b: {}}\ndemonstrations:\n  - a b\n  - b, a\n",
        "<string>:3:3: demonstrations must each be a list of action names; found 2 strings,"
        " such as 'a b' (write - [a, b] for each demonstration)",
    ),
    (
        "actions: {a: {}, b: {}}\ndemos:\n  - [a, b]\n",
        "<string>:2:1: unknown key 'demos'; expected one of: name, description, initial, goal,"
        " actions, demonstrations, model, distances, start, transitions (did you mean"
        " 'demonstrations'?)",
    ),
    (
        "actions: {a: {preconditions: [x]}}\n",
        "<string>:1:15: unknown key 'preconditions' in action 'a'; expected one of: description,"
        " requires, adds, deletes, after, cost, location (did you mean 'requires'?)",
    ),
    (
        "actions: {a: {}, b: {}}\ndemonstrations: {a: b}\n",
        "<string>:2:17: demonstrations must be a list of demonstrations, found a mapping",
    ),
    (
        "actions: {a: {}, b: {}}\ndemonstrations:\n  - [a, bb]\n",
        "<string>:3:5: demonstration 1 lacks 'b' (a demonstration lists every action once)\n"
        "<string>:3:9: unknown action 'bb' in demonstration 1 at position 1 (did you mean 'b'?)",
    ),
    (
        "actions: {a: {}, b: {}}\ndemonstrations:\n  - [a, b, a]\n",
        "<string>:3:12: demonstration 1 repeats 'a' at position 2 (first at position 0)",
    ),
    (
        "actions: {a: {}, b: {}}\ndemonstrations:\n  - [a, b, [c]]\n",
        "<string>:3:12: demonstration 1 lists a list at position 2, expected an action name",
    ),
    (
        "actions: {a: {}, b: {}}\nmodel: '<a b'\n",
        "<string>:2:9: bad model notation: unbalanced '<': never closed at position 0",
    ),
    (
        "actions: {a: {}, b: {}}\nmodel: <a b c>\n",
        "<string>:2:8: unknown action 'c' in model",
    ),
    (
        "actions: {a: {}, b: {}, c: {}}\nmodel: <a b>\n",
        "<string>:2:8: model lacks 'c' (the model must have every action of 'actions')",
    ),
    (
        "actions: {a: {}, b: {}}\nmodel: [a, b]\n",
        "<string>:2:8: model must be a string in bracket notation, found a list",
    ),
    (
        "actions: {a: {}, b: {}, c: {}}\nmodel: <a b c>\ndemonstrations:\n  - [a, b, c]\n"
        "  - [b, a, c]\n",
        "<string>:5:5: demonstration 2 is not a plan of the model: position 0: 'b' is out of"
        " order in <a b c> (expected 'a')",
    ),
]


@pytest.mark.parametrize(
    ("text", "message"), CASES, ids=[m.split(": ", 1)[1][:40] for _, m in CASES]
)
def test_every_domain_error(text: str, message: str) -> None:
    with pytest.raises(DomainError) as err:
        load_domain(text)
    assert str(err.value) == message
    assert err.value.path == "<string>"
    assert len(err.value.problems) == message.count("\n") + 1
    loc, _ = message.split(": ", 1)
    _, line, column = loc.split(":")
    assert (err.value.line, err.value.column) == (int(line), int(column))
    assert err.value.problems and err.value.problems[0].reason == err.value.reason
    assert isinstance(err.value, (ValueError, TemplanError))


def test_error_fields() -> None:
    with pytest.raises(DomainError) as err:
        load_domain("actions:\n  grasp: {}\n  lift: {after: [grsp]}\n")
    e = err.value
    assert (e.path, e.line, e.column, e.action, e.key) == (
        "<string>",
        3,
        18,
        "lift",
        "actions.lift.after[0]",
    )
    assert e.location() == "<string>:3:18"


def test_files_name_their_path() -> None:
    path = DATA / "bad_syntax.yaml"
    with pytest.raises(DomainError) as err:
        load_domain(path)
    assert str(err.value).startswith(f"{path}:3:37: YAML syntax error: expected ',' or ']'")


def test_all_problems_at_once() -> None:
    path = DATA / "bad_schema.yaml"
    with pytest.raises(DomainError) as err:
        load_domain(path)
    lines = str(err.value).splitlines()
    assert lines == [
        f"{path}:3:10: initial must be a list of names, found a string (write [hand_empty])",
        f"{path}:10:5: unknown key 'require' in action 'place_cup'; expected one of:"
        " description, requires, adds, deletes, after, cost, location (did you mean 'requires'?)",
        f"{path}:12:13: unknown action 'plce_cup' in after of 'pour_water'"
        " (did you mean 'place_cup' or 'pickup_cup'?)",
        f"{path}:15:5: demonstration 2 lacks 'place_cup' (a demonstration lists every action once)",
        f"{path}:15:30: unknown action 'plaec_cup' in demonstration 2 at position 2"
        " (did you mean 'place_cup' or 'pickup_cup'?)",
        f"{path}:16:1: unknown key 'goals'; expected one of: name, description, initial, goal,"
        " actions, demonstrations, model, distances, start, transitions (did you mean 'goal'?)",
    ]
    assert len(err.value.problems) == 6
    assert [p.line for p in err.value.problems] == [3, 10, 12, 15, 15, 16]


def test_dict_errors_name_the_key() -> None:
    with pytest.raises(DomainError) as err:
        Domain.from_dict({"actions": {"a": {"after": ["b"]}, "c": {"requires": "x"}}, "nme": 1})
    assert str(err.value).splitlines() == [
        "<domain>: nme: unknown key 'nme'; expected one of: name, description, initial, goal,"
        " actions, demonstrations, model, distances, start, transitions (did you mean 'name'?)",
        "<domain>: actions.c.requires: requires of 'c' must be a list of names, found a string"
        " (write [x])",
        "<domain>: actions.a.after[0]: unknown action 'b' in after of 'a'",
    ]
    assert err.value.line is None and err.value.path is None
    with pytest.raises(DomainError, match=r"^<domain>: actions\.1: keys must be names"):
        Domain.from_dict({"actions": {1: {}}})
    with pytest.raises(DomainError, match="must be a mapping"):
        Domain.from_dict([])  # type: ignore[arg-type]
    with pytest.raises(DomainError, match=r"actions\.a\.requires\[0\]: requires of .a. lists"):
        Domain.from_dict({"actions": {"a": {"requires": [3]}}})


def test_from_dict_accepts_tuples_and_a_model_object() -> None:
    model = parse("<a {b c}>")
    domain = Domain.from_dict(
        {"actions": {"a": {}, "b": {"after": ("a",)}, "c": None}, "model": model}
    )
    assert domain.model == model
    assert domain.count() == 2
    with pytest.raises(DomainError, match="model lacks 'd'"):
        Domain.from_dict({"actions": {x: {} for x in "abcd"}, "model": model})


# -- the model: demonstrations, notation, both, neither -------------------------------------------
def test_neither_demos_nor_model_is_one_u_group() -> None:
    assert str(load_domain("actions: {a: {}, b: {}, c: {}}\n").model) == "[a b c]"
    assert str(load_domain("actions: {a: {}, b: {}}\n").model) == "{a b}"
    single = load_domain("actions: {a: {requires: [x]}}\ninitial: [x]\n")
    assert str(single.model) == "a" and single.count() == 1
    assert list(single.plans()) == [("a",)]
    assert single.planner().valid_next() == ("a",)


def test_model_and_demos_must_agree_and_the_model_wins() -> None:
    # The demos only show two orders, but the model says [a b c]: the model is the TEM.
    domain = load_domain(
        "actions: {a: {}, b: {}, c: {}}\nmodel: '[a b c]'\n"
        "demonstrations:\n  - [a, b, c]\n  - [b, a, c]\n"
    )
    assert str(domain.model) == "[a b c]"
    assert domain.count() == 6
    assert len(domain.demonstrations) == 2


def test_names_written_as_numbers_or_booleans_stay_names() -> None:
    domain = load_domain("actions:\n  18: {}\n  19: {after: [18]}\n  on: {}\n")
    assert list(domain.actions) == ["18", "19", "on"]
    assert domain.precedences == (("18", "19"),)


def test_null_entries_are_empty() -> None:
    domain = load_domain("actions:\n  a:\n  b: {after: }\ninitial:\ndemonstrations:\n")
    assert domain.actions["a"] == Action("a")
    assert domain.initial == frozenset()


def test_strict_loading_raises_inconsistent_domain_error() -> None:
    text = "actions:\n  a: {after: [b]}\n  b: {}\nmodel: <a b>\n"
    assert load_domain(text).count() == 0  # loads by default
    with pytest.raises(InconsistentDomainError) as err:
        load_domain(text, strict=True)
    assert str(err.value).splitlines() == [
        "<string>:2:15: 'a' after 'b' contradicts the s-group <a b>, which puts 'a' first",
        "<string>: the domain has no valid plan: its precedences contradict the model",
    ]
    assert isinstance(err.value, DomainError)
    with pytest.raises(InconsistentDomainError):
        Domain.from_dict({"actions": {"a": {"requires": ["x"]}}}, strict=True)
    assert load_domain(TEA, strict=True).count() == 2


def test_to_dict_round_trip() -> None:
    domain = load_domain(TEA)
    data = domain.to_dict()
    assert data["actions"]["boil"] == {
        "description": "Switch the kettle on.",
        "requires": ["kettle_full"],
        "adds": ["water_hot"],
    }
    again = Domain.from_dict(data)
    assert again.model == domain.model
    assert set(again.plans()) == set(domain.plans())
    assert again.description == domain.description
    assert repr(again) == "<Domain 'tea': 5 actions, 2 precedences, 7 state conditions>"
