"""The domains shipped in domains/: they load cleanly, their preconditions matter."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from templan import learn
from templan.domain import Domain, load_domain, plan_from_solution

DOMAINS = Path(__file__).resolve().parent.parent / "domains"
FOLDERS = sorted(p.parent.name for p in DOMAINS.glob("*/domain.yaml"))


def test_at_least_five_domains() -> None:
    assert len(FOLDERS) >= 5
    index = (DOMAINS / "README.md").read_text()
    for name in FOLDERS:
        assert f"[{name}]({name}/README.md)" in index


@pytest.fixture(params=FOLDERS)
def domain(request: pytest.FixtureRequest) -> Domain:
    return load_domain(DOMAINS / request.param / "domain.yaml", strict=True)


def test_loads_cleanly(domain: Domain) -> None:
    assert domain.name == Path(domain.path or "").parent.name
    assert domain.description
    assert domain.diagnose() == []
    assert domain.demonstrations


def test_demonstrations_validate_and_teach_the_model(domain: Domain) -> None:
    for demo in domain.demonstrations:
        verdict = domain.validate(demo)
        assert verdict, (demo, str(verdict))
    assert learn(domain.demonstrations) == domain.model


def test_preconditions_remove_model_plans(domain: Domain) -> None:
    count = domain.count()
    assert 0 < count < domain.model.count()
    plans = list(domain.plans())
    assert len(plans) == len(set(plans)) == count
    valid = set(plans)
    assert all(domain.validate(p) for p in plans)
    rejected = [p for p in domain.model.plans() if p not in valid]
    assert rejected and not any(domain.validate(p) for p in rejected[:50])
    # Without its preconditions the domain allows every plan of the model.
    bare = domain.to_dict()
    bare.pop("initial", None)
    bare.pop("goal", None)
    bare["actions"] = {a: {} for a in bare["actions"]}
    assert Domain.from_dict(bare).count() == domain.model.count()


def test_each_kind_of_precondition_is_needed(domain: Domain) -> None:
    """Dropping the precedences, or the state, lets more plans through (when there are any)."""
    data = domain.to_dict()
    if domain.precedences:
        no_after = {
            **data,
            "actions": {
                a: {k: v for k, v in e.items() if k != "after"} for a, e in data["actions"].items()
            },
        }
        assert Domain.from_dict(no_after).count() > domain.count()
    if domain.has_state:
        no_state = {k: v for k, v in data.items() if k not in ("initial", "goal")}
        no_state["actions"] = {
            a: {k: v for k, v in e.items() if k in ("after", "description")}
            for a, e in data["actions"].items()
        }
        assert Domain.from_dict(no_state).count() >= domain.count()


def test_planner_walks_to_a_valid_plan(domain: Domain) -> None:
    rng = random.Random(0)
    for _ in range(5):
        planner = domain.planner()
        while not planner.done:
            options = planner.valid_next()
            assert options, planner.prefix
            planner.step(rng.choice(options))
        assert domain.validate(planner.prefix)
    assert domain.sample(rng) in set(domain.plans())


def test_readme_states_the_counts(domain: Domain) -> None:
    readme = (Path(domain.path or "").parent / "README.md").read_text()
    assert f"allows {domain.model.count()} plans" in readme
    assert f"keep {domain.count()} of them" in readme


@pytest.mark.parametrize("name", ["tea", "bookshelf_assembly"])
def test_csp_agrees_on_small_shipped_domains(name: str) -> None:
    domain = load_domain(DOMAINS / name / "domain.yaml")
    solutions = {plan_from_solution(s) for s in domain.to_csp().getSolutions()}
    assert solutions == set(domain.plans())


def test_readme_commands_print_what_they_say(domain: Domain) -> None:
    """The README's commands name the example (they run from any directory) and run;
    `domain count` prints the count they show."""
    import re
    import shlex

    from click.testing import CliRunner

    from templan.cli import cli

    name = Path(domain.path or "").parent.name
    readme = (Path(domain.path or "").parent / "README.md").read_text()
    commands = re.findall(r"^templan (.*?)(?:\s+#\s*(.*))?$", readme, re.MULTILINE)
    assert any(c.startswith(f"domain count {name}") for c, _ in commands)
    for command, shown in commands:
        args = shlex.split(command)
        assert name in args, command
        result = CliRunner().invoke(cli, args)
        assert result.exit_code == 0, (command, result.stderr)
        if args[:2] == ["domain", "count"]:
            assert result.stdout == f"{domain.count()}\n" and shown == str(domain.count())
        if args[:2] == ["domain", "next"]:
            assert result.stdout.split() == list(domain.planner().valid_next())
