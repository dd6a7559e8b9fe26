"""to_dict/from_dict/to_json/from_json: round trips and clear errors."""

from __future__ import annotations

import json
import pickle

import pytest
from hypothesis import given

from templan import TEM, ModelFormatError, learn, parse
from templan._reference import ref_text

from strategies import models


@given(models(max_actions=12))
def test_round_trip(nested: object) -> None:
    model = parse(ref_text(nested))
    again = TEM.from_json(model.to_json())
    assert again == model and str(again) == str(model)
    assert TEM.from_dict(model.to_dict()) == model
    assert pickle.loads(pickle.dumps(model)) == model


def test_round_trip_keeps_demo_count_and_learning() -> None:
    model = learn([list("abcd"), list("bacd")])
    again = TEM.from_json(model.to_json())
    assert again.n_demos == 2
    assert model.add(list("abdc")) == again.add(list("abdc"))
    assert again == model
    data = json.loads(model.to_json())
    assert data == {
        "format": "templan.tem",
        "version": 1,
        "actions": ["a", "b", "c", "d"],
        "model": "<{a b} {c d}>",
        "n_demos": 3,
    }


def test_empty_model_round_trip() -> None:
    assert TEM.from_json(TEM().to_json()) == TEM()


@pytest.mark.parametrize(
    ("data", "pattern"),
    [
        ([], "expected a dict"),
        ({}, "model: missing key"),
        ({"model": 5}, "model: expected notation text, got int"),
        ({"model": "<a b"}, "model: unbalanced"),
        ({"model": "<a b>", "extra": 1}, "unknown key 'extra'"),
        ({"model": "<a b>", "format": "other"}, "format: expected 'templan.tem'"),
        ({"model": "<a b>", "version": 99}, "version: unsupported version 99"),
        ({"model": "<a b>", "version": "1"}, "version: unsupported"),
        ({"model": "<a b>", "actions": ["b", "a"]}, "actions: not in the order"),
        ({"model": "<a b>", "actions": ["a", "c"]}, "actions: do not match.*not in the model: c"),
        ({"model": "<a b>", "actions": "ab"}, "actions: expected a list"),
        ({"model": "<a b>", "n_demos": -1}, "n_demos: expected a count"),
        ({"model": "<a b>", "n_demos": True}, "n_demos: expected a count"),
    ],
)
def test_from_dict_errors(data: object, pattern: str) -> None:
    with pytest.raises(ModelFormatError, match=pattern):
        TEM.from_dict(data)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("", "not valid JSON"),
        ("{", "not valid JSON"),
        ("[1]", "expected a dict"),
        (b"\xff", "not valid JSON"),
        ("[" * 100000, "JSON nested too deeply to read"),
    ],
)
def test_from_json_errors(text: str | bytes, pattern: str) -> None:
    with pytest.raises(ModelFormatError, match=pattern):
        TEM.from_json(text)


def test_from_json_rejects_non_text() -> None:
    with pytest.raises(ModelFormatError, match="expected JSON text"):
        TEM.from_json(5)  # type: ignore[arg-type]
