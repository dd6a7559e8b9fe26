"""The studio end to end, in a real headless Chromium driven by Playwright.

Chromium comes from Debian's package (``apt-get install -y chromium``), never
from ``playwright install``: the browser is launched by its path,
``/usr/bin/chromium`` (or ``$TEMPLAN_CHROMIUM``).  Each test serves its own
studio in a background thread (uvicorn, a free port on 127.0.0.1).

Every screen is photographed; ``pytest tests/test_studio_browser.py
--update-golden`` copies the pictures to ``docs/img/studio_*.png``.
"""

from __future__ import annotations

import json
import os
import random
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import BrowserContext, Page, sync_playwright

from templan import TEM, learn
from templan.domain import load_domain
from templan.studio import running

ROOT = Path(__file__).resolve().parent.parent
# Relative to ROOT (the tests chdir there), so the page shows the names a user types.
TEA = Path("domains", "tea", "domain.yaml")
SERIES1 = Path("templan", "data", "series1_demos.txt")
ROBOT = Path("domains", "robot_kitting", "domain.yaml")
CHROMIUM = os.environ.get("TEMPLAN_CHROMIUM", "/usr/bin/chromium")
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
# Every wait is for a state of the page (an attribute the page sets once an answer has
# arrived and been drawn), never for a time; this bound only keeps a broken page from
# hanging the suite, and is generous so that a loaded machine is not a failure.
TIMEOUT_MS = 90_000


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator[BrowserContext]:
    """Chromium with a fresh profile, shared by the tests of this file."""
    if not Path(CHROMIUM).exists():
        pytest.fail(
            f"no Chromium at {CHROMIUM}: install Debian's package with "
            "`apt-get update && apt-get install -y chromium` (or set TEMPLAN_CHROMIUM)"
        )
    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            str(profile),
            executable_path=CHROMIUM,
            args=ARGS,
            headless=True,
            viewport={"width": 1280, "height": 820},
            accept_downloads=True,
        )
        context.set_default_timeout(TIMEOUT_MS)
        try:
            yield context
        finally:
            context.close()


@pytest.fixture(autouse=True)
def at_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)


@pytest.fixture
def shots(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Any]:
    """``shots(page, name)`` photographs the page; kept in docs/img with --update-golden."""
    taken: list[Path] = []

    def shoot(page: Page, name: str, full_page: bool = False) -> None:
        path = tmp_path / f"studio_{name}.png"
        page.screenshot(path=str(path), full_page=full_page)
        assert path.stat().st_size > 10_000  # a real picture, not a blank page
        taken.append(path)

    yield shoot
    if request.config.getoption("--update-golden"):
        for path in taken:
            shutil.copyfile(path, ROOT / "docs" / "img" / path.name)


def open_page(browser: BrowserContext, url: str) -> Page:
    page = browser.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda err: errors.append(str(err)))

    def console(msg: Any) -> None:
        # Chromium logs every 4xx answer; the tests check those answers themselves.
        if msg.type == "error" and not msg.text.startswith("Failed to load resource"):
            errors.append(msg.text)

    page.on("console", console)
    page.goto(url)
    page.wait_for_selector("body[data-version]", state="attached")  # the state has arrived
    idle(page)
    page.wait_for_selector("#studio:not([hidden]), #setup:not([hidden])")
    page.errors = errors  # type: ignore[attr-defined]
    return page


def idle(page: Page) -> None:
    """Wait until every handler of the page has finished: answers arrived and drawn."""
    page.wait_for_selector('body[data-pending="0"]', state="attached")


def click_actions(page: Page, actions: Any) -> None:
    for action in actions:
        page.click(f'.card[data-action="{action}"]')


def enabled_cards(page: Page, prefix_length: int) -> list[str]:
    """The actions whose cards can be clicked, once the guide has answered for the prefix."""
    page.wait_for_selector(f'#cards[data-pending="0"][data-guide-for="{prefix_length}"]')
    cards = page.locator(".card:enabled")
    return [cards.nth(i).get_attribute("data-action") or "" for i in range(cards.count())]


def test_record_two_demos_and_watch_the_model_change(browser: BrowserContext, shots: Any) -> None:
    with running() as server:
        page = open_page(browser, server.url)
        page.fill("#setup-actions", "pick_cup\nplace_cup\npour_water\nadd_milk")
        shots(page, "setup")
        page.click("#setup-form button[type=submit]")
        page.wait_for_selector("#studio:not([hidden])")
        assert page.locator(".card").count() == 4
        assert page.is_visible("#no-model")

        click_actions(page, ["pick_cup", "place_cup", "pour_water"])
        assert page.locator("#sequence .chip").all_text_contents() == [
            "1pick_cup",
            "2place_cup",
            "3pour_water",
        ]
        assert page.is_disabled("#submit")
        page.click("#undo")
        click_actions(page, ["pour_water", "add_milk"])
        shots(page, "record")
        page.click("#submit")
        idle(page)
        page.wait_for_selector("#model-text:not([hidden])")
        first = page.text_content("#model-text")
        assert first == "<pick_cup place_cup pour_water add_milk>"
        assert "Demonstration 1 recorded" in (page.text_content("#message") or "")
        assert page.locator("#sequence .chip").count() == 0

        click_actions(page, ["place_cup", "pick_cup"])
        page.click("#clear")
        click_actions(page, ["place_cup", "pick_cup", "pour_water", "add_milk"])
        page.click("#submit")
        idle(page)
        second = page.text_content("#model-text")
        assert second != first and second == "<{pick_cup place_cup} pour_water add_milk>"
        assert "+ new r-group {pick_cup place_cup}" in (page.text_content("#diff") or "")
        assert page.locator("#model-svg svg rect.halo.added").count() >= 1
        assert page.text_content("#plans") == "2 valid plans"
        assert page.locator("#demos .demo").count() == 2
        assert str(server.studio.model) == second

        # the learner's question: answering it changes the model too
        assert page.is_visible("#question-panel")
        question = server.studio.state()["question"]
        assert page.text_content("#question-text") == question["explanation"]
        shots(page, "model")
        page.click("#answer-no")
        idle(page)
        assert page.text_content("#question-number") == f"question {question['number'] + 1}"
        shots(page, "question")

        with page.expect_download() as download:
            page.click("#download-model")
        path = download.value.path()
        assert TEM.from_json(Path(path).read_text()) == server.studio.model
        assert download.value.suggested_filename == "task.json"
        assert page.errors == []  # type: ignore[attr-defined]


def test_guided_mode_offers_exactly_the_planners_valid_next(
    browser: BrowserContext, shots: Any
) -> None:
    domain = load_domain(TEA)
    rng = random.Random(6)  # a plan that is not one of tea's demonstrations
    with running(TEA) as server:
        page = open_page(browser, server.url)
        page.check("#guide")
        planner = domain.planner()
        for step in range(len(domain.actions)):
            offered = enabled_cards(page, step)
            assert sorted(offered) == sorted(planner.valid_next()), planner.prefix
            greyed = page.locator(".card.greyed").count()
            assert greyed == len(domain.actions) - step - len(offered)
            if step == 5:
                assert "True now:" in (page.text_content("#facts") or "")
                shots(page, "guide")
            action = rng.choice(offered)
            page.click(f'.card[data-action="{action}"]')
            planner.step(action)
        assert enabled_cards(page, len(domain.actions)) == []
        assert planner.done and domain.validate(planner.prefix)
        assert tuple(planner.prefix) not in domain.demonstrations
        assert "valid plan" in (page.text_content("#message") or "")
        page.click("#submit")
        idle(page)
        assert server.studio.state()["demos"][-1] == list(planner.prefix)
        assert page.errors == []  # type: ignore[attr-defined]


def test_guided_mode_without_a_domain_follows_the_model(browser: BrowserContext) -> None:
    model = learn(line.split() for line in SERIES1.read_text().splitlines()[2:])
    rng = random.Random(1)
    with running(SERIES1) as server:
        assert server.studio.model == model
        page = open_page(browser, server.url)
        page.click("#mode-check")
        page.check("#guide")
        ex = model.executor()
        for step in range(6):
            offered = enabled_cards(page, step)
            assert sorted(offered) == sorted(ex.valid_next()), ex.prefix
            action = rng.choice(offered)
            page.click(f'.card[data-action="{action}"]')
            ex.step(action)
        page.click("#undo")
        ex.undo()
        assert sorted(enabled_cards(page, 5)) == sorted(ex.valid_next())


def test_a_wrong_plan_is_flagged_at_its_first_violation(
    browser: BrowserContext, shots: Any
) -> None:
    with running(SERIES1) as server:
        model = server.studio.model
        assert model is not None
        page = open_page(browser, server.url)
        page.click("#mode-check")
        assert page.is_visible("#check") and not page.is_visible("#submit")
        plan = list("abcdefgkhijl")  # after k, only l can come: h splits <k l> apart
        verdict = model.check(plan)
        bad = verdict.problems[0].position
        assert not verdict and bad is not None
        click_actions(page, plan)
        page.click("#check")
        idle(page)
        chips = page.locator("#sequence .chip")
        assert chips.nth(bad).get_attribute("class") == "chip bad"
        assert all(chips.nth(i).get_attribute("class") == "chip ok" for i in range(bad))
        message = page.text_content("#message") or ""
        assert f"Step {bad + 1} (h) is not valid: it would split apart <k l>" in message
        assert "Valid there: l" in message
        shots(page, "check")

        page.click("#clear")
        good = list("abcdefgkljih")
        assert model.accepts(good)
        click_actions(page, good)
        page.click("#check")
        idle(page)
        assert page.locator("#sequence .chip.ok").count() == len(good)
        assert "Valid" in (page.text_content("#message") or "")
        assert json.loads(json.dumps(server.studio.check(good)))["ok"]
        assert page.errors == []  # type: ignore[attr-defined]


def test_two_tabs_never_delete_a_demo_they_did_not_see(browser: BrowserContext) -> None:
    with running(actions=["a", "b", "c"]) as server:
        for demo in ("a b c", "b a c", "a c b"):
            server.studio.add_demo(demo.split())
        tab_a = open_page(browser, server.url)
        tab_b = open_page(browser, server.url)
        tab_b.click('#demos .demo[data-id="1"] button')  # B deletes the first demo
        idle(tab_b)
        assert tab_b.locator("#demos .demo").count() == 2
        tab_a.click('#demos .demo[data-id="3"] button')  # A, not reloaded, its third
        idle(tab_a)
        message = tab_a.text_content("#message") or ""
        assert "another tab or window changed the studio first" in message
        assert server.studio.state()["demo_ids"] == [2, 3]  # nothing more was deleted
        shown = tab_a.locator("#demos .demo")
        assert [shown.nth(i).get_attribute("data-id") for i in range(shown.count())] == [
            "2",
            "3",
        ]
        tab_a.click('#demos .demo[data-id="3"] button')  # now it is up to date: deleted
        idle(tab_a)
        assert server.studio.state()["demos"] == [["b", "a", "c"]]
        assert tab_a.errors == [] and tab_b.errors == []  # type: ignore[attr-defined]
        tab_a.close()
        tab_b.close()


def test_a_domain_screen_shows_preconditions_on_the_cards(
    browser: BrowserContext, shots: Any
) -> None:
    with running(TEA) as server:
        page = open_page(browser, server.url)
        milk = page.locator('.card[data-action="add_milk"] .card-extra')
        assert milk.text_content() == "after remove_teabag"
        assert page.locator("#model-svg svg path.precedence").count() >= 1
        assert page.text_content("#plans") == (
            f"{server.studio.state()['domain']['count_text']} "
            f"(the model alone: {server.studio.state()['model']['count_text']})"
        )
        shots(page, "domain", full_page=True)
        with page.expect_download() as download:
            page.click("#download-domain")
        again = load_domain(Path(download.value.path()))
        assert again.count() == load_domain(TEA).count()


# -- a day's work ------------------------------------------------------------------------------
TEA_DEMO = [  # a valid plan of tea that is not one of its demonstrations
    *("get_cup", "get_teabag", "put_teabag_in_cup", "fill_kettle", "boil_water"),
    *("pour_water", "steep", "remove_teabag", "add_milk", "add_sugar", "stir", "serve"),
]


def closing_asks(page: Page) -> bool:
    """Does closing the page ask first (``beforeunload``)?  The page stays open if it does."""
    import time

    from playwright.sync_api import Error

    dialogs: list[str] = []

    def on_dialog(dialog: Any) -> None:
        dialogs.append(dialog.type)
        dialog.dismiss()  # stay on the page

    page.on("dialog", on_dialog)
    page.close(run_before_unload=True)
    deadline = time.monotonic() + TIMEOUT_MS / 1000
    while not dialogs and not page.is_closed() and time.monotonic() < deadline:
        try:  # either it asks, or it closes: wait for whichever comes
            page.wait_for_timeout(20)
        except Error:  # closed meanwhile
            break
    assert dialogs in ([], ["beforeunload"])
    return bool(dialogs)


def test_the_session_survives_a_restart(browser: BrowserContext, tmp_path: Path) -> None:
    source = tmp_path / "domain.yaml"
    source.write_text(TEA.read_text())
    saved = tmp_path / "domain.studio.json"
    with running(source, save=saved) as server:
        page = open_page(browser, server.url)
        assert "Saved to" in (page.text_content("#save-status") or "")
        click_actions(page, TEA_DEMO[:4])
        assert closing_asks(page)  # clicks not submitted yet: leaving would lose them
        click_actions(page, TEA_DEMO[4:])
        page.keyboard.press("Enter")  # submits
        idle(page)
        assert server.studio.state()["demos"][-1] == TEA_DEMO
        assert json.loads(saved.read_text())["demonstrations"][-1] == TEA_DEMO
        assert not closing_asks(page)  # everything is saved: it just closes
    with running(source, save=saved) as server:  # the next morning
        page = open_page(browser, server.url)
        assert page.locator("#demos .demo").count() == 4
        assert page.locator("#demos .demo .demo-text").nth(3).text_content() == " ".join(TEA_DEMO)
        assert f"Restored 4 demonstrations from {saved}" in (page.text_content("#message") or "")
        page.close()


def test_without_a_session_file_leaving_asks(browser: BrowserContext) -> None:
    with running(actions=["a", "b"]) as server:
        page = open_page(browser, server.url)
        assert "Not saved to a file" in (page.text_content("#save-status") or "")
        assert not closing_asks(page)  # nothing done yet
    with running(actions=["a", "b"]) as server:
        page = open_page(browser, server.url)
        click_actions(page, ["b", "a"])
        page.click("#submit")
        idle(page)
        assert closing_asks(page)  # a demo that only this server holds
        page.close()


def test_recording_a_demo_again_says_so_and_adds_nothing(browser: BrowserContext) -> None:
    with running(TEA) as server:
        page = open_page(browser, server.url)
        first = list(load_domain(TEA).demonstrations[0])
        click_actions(page, first)
        page.click("#submit")
        idle(page)
        assert (page.text_content("#message") or "") == (
            "Already recorded, as demonstration 1: nothing changed."
        )
        assert page.locator("#demos .demo").count() == len(server.studio.state()["demos"]) == 3
        assert "flash" in (page.get_attribute('#demos .demo[data-id="1"]', "class") or "")
        assert page.locator("#sequence .chip").count() == 0
        assert page.errors == []  # type: ignore[attr-defined]
        page.close()


def test_in_words_agrees_with_the_header(browser: BrowserContext) -> None:
    with running(TEA) as server:
        page = open_page(browser, server.url)
        assert page.text_content("#plans") == "24 valid plans (the model alone: 144 valid plans)"
        page.click("#explain-box summary")
        first = (page.text_content("#explain") or "").splitlines()[0]
        assert "with the domain's preconditions, 24 valid plans" in first
        assert "(the model alone allows 144)" in first
        assert server.studio.state()["valid_plans"]["count_text"] == "24 valid plans"
        page.close()


def test_check_then_record_does_not_keep_the_checked_plan(browser: BrowserContext) -> None:
    with running(SERIES1) as server:
        page = open_page(browser, server.url)
        page.click("#mode-check")
        click_actions(page, list("abc"))
        page.click("#check")
        idle(page)
        page.click("#mode-record")
        idle(page)
        assert page.locator("#sequence .chip").count() == 0
        assert page.locator(".card.used").count() == 0
        assert page.is_disabled("#submit")
        click_actions(page, ["d"])
        page.click("#mode-check")  # each mode keeps its own sequence
        idle(page)
        assert page.locator("#sequence .chip-name").all_text_contents() == ["a", "b", "c"]
        page.click("#mode-record")
        idle(page)
        assert page.locator("#sequence .chip-name").all_text_contents() == ["d"]
        assert len(server.studio.state()["demos"]) == 3
        page.close()


def test_ctrl_z_undoes_and_enter_submits_or_checks(browser: BrowserContext) -> None:
    with running(actions=["a", "b", "c"]) as server:
        page = open_page(browser, server.url)
        click_actions(page, ["c", "a", "b"])
        page.keyboard.press("Control+z")
        idle(page)
        assert page.locator("#sequence .chip-name").all_text_contents() == ["c", "a"]
        page.keyboard.press("Enter")  # not every action yet: nothing happens
        idle(page)
        assert server.studio.state()["demos"] == []
        click_actions(page, ["b"])
        page.keyboard.press("Enter")
        idle(page)
        assert server.studio.state()["demos"] == [["c", "a", "b"]]
        page.click("#mode-check")
        click_actions(page, ["a", "c"])
        page.keyboard.press("Enter")
        idle(page)
        assert "Step 1 (a) is not valid" in (page.text_content("#message") or "")
        page.close()


def test_at_800_px_the_model_comes_before_the_question(browser: BrowserContext) -> None:
    with running(TEA) as server:
        page = open_page(browser, server.url)
        assert server.studio.state()["question"] is not None
        wide = {name: page.locator(name).bounding_box() for name in ("#work", "#model-panel")}
        assert wide["#model-panel"]["x"] > wide["#work"]["x"]  # type: ignore[index]
        page.set_viewport_size({"width": 800, "height": 900})
        page.wait_for_function("document.documentElement.clientWidth <= 800")
        boxes = {
            name: page.locator(name).bounding_box()
            for name in ("#work", "#model-panel", "#question-panel", "#demos-panel")
        }
        tops = [box["y"] for box in boxes.values()]  # type: ignore[index]
        assert tops == sorted(tops), boxes  # cards, model, question, demos: one column
        assert boxes["#model-panel"]["x"] == boxes["#question-panel"]["x"]  # type: ignore[index]
        page.close()


NAME_LINES = """() => {
  const text = document.getElementById("model-text").firstChild;
  const lines = [];
  for (const match of text.textContent.matchAll(/[^\\s<>{}\\[\\]]+/g)) {
    const range = document.createRange();
    range.setStart(text, match.index);
    range.setEnd(text, match.index + match[0].length);
    lines.push([...new Set([...range.getClientRects()].map((r) => Math.round(r.top)))]);
  }
  return lines;
}"""


def test_the_notation_never_breaks_a_name(browser: BrowserContext) -> None:
    from templan import parse

    names = [f"approach_tray_with_part_number_{i}" for i in range(8)]
    model = parse("<{" + " ".join(names[:4]) + "} [" + " ".join(names[4:]) + "]>")
    with running(model=model) as server:
        page = open_page(browser, server.url)
        page.set_viewport_size({"width": 800, "height": 900})
        page.wait_for_function("document.documentElement.clientWidth <= 800")
        lines = page.evaluate(NAME_LINES)
        assert len(lines) == len(names)
        assert all(len(tops) == 1 for tops in lines), lines  # each name on one line
        assert len({tops[0] for tops in lines}) > 1  # and the notation does wrap
        assert server.studio.model == model
        page.close()


# -- never blocking --------------------------------------------------------------------------------
def test_deleting_every_demo_of_robot_kitting_keeps_the_page_usable(
    browser: BrowserContext, tmp_path: Path
) -> None:
    import time
    import urllib.request

    from templan.studio import Studio

    source = tmp_path / "domain.yaml"
    source.write_text(ROBOT.read_text())
    domain = load_domain(source)
    studio = Studio(source, count_seconds=5, question_seconds=2)
    direct = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    with running(studio) as server:
        page = open_page(browser, server.url)
        for _ in range(len(domain.demonstrations)):
            page.click("#demos .demo:first-child button")
            idle(page)
            started = time.monotonic()  # the server answers others meanwhile
            with direct.open(server.url + "api/state", timeout=30) as reply:
                assert reply.status == 200
            assert time.monotonic() - started < 10
        assert page.locator("#demos .demo").count() == 0
        assert page.is_visible("#no-model")
        page.wait_for_selector('body[data-counting="0"]', state="attached")
        header = page.text_content("#plans") or ""
        assert header.endswith("valid plans") or header.startswith("at least"), header
        # and the page is still a tool: follow the guide to a valid plan and record it
        page.check("#guide")
        emptied = server.studio.domain  # the domain without demonstrations: any order
        assert emptied is not None and emptied.demonstrations == ()
        planner = emptied.planner()
        for step in range(len(domain.actions)):
            offered = enabled_cards(page, step)
            if page.get_attribute("#cards", "data-undecided") == "1":
                offered = [a for a in planner.valid_next()]  # the guide could not tell
            action = sorted(offered)[0]
            assert planner.is_valid(action)
            page.click(f'.card[data-action="{action}"]')
            planner.step(action)
        page.click("#submit")
        idle(page)
        assert server.studio.state()["demos"] == [list(planner.prefix)]
        assert page.errors == []  # type: ignore[attr-defined]
        page.close()


def test_a_slow_count_says_counting_then_at_least(
    browser: BrowserContext, monkeypatch: pytest.MonkeyPatch
) -> None:
    import time

    from templan import BudgetExceededError
    from templan.domain import Domain
    from templan.studio import Studio

    calls: list[float] = []

    def count(self: Domain, *, max_states: Any = None, max_seconds: Any = None) -> int:
        calls.append(max_seconds)
        time.sleep(min(max_seconds or 0.1, 0.3))
        raise BudgetExceededError("count", max_seconds=max_seconds, lower_bound=7 * len(calls))

    monkeypatch.setattr(Domain, "count", count)
    studio = Studio(TEA, count_seconds=3, count_wait=0)
    with running(studio) as server:
        page = open_page(browser, server.url)
        assert (page.text_content("#plans") or "").startswith("counting…")
        assert page.get_attribute("body", "data-counting") == "1"
        click_actions(page, TEA_DEMO[:3])  # the page is usable meanwhile
        assert page.locator("#sequence .chip").count() == 3
        page.wait_for_selector('body[data-counting="0"]', state="attached")
        header = page.text_content("#plans") or ""
        bound = int(server.studio.state()["valid_plans"]["lower_bound"])
        assert header.startswith(f"at least {bound} valid plans (not counted to the end in ")
        assert page.locator("#sequence .chip").count() == 3  # the redraw kept the clicks
        page.close()


def test_a_planner_out_of_budget_leaves_the_cards_clickable(
    browser: BrowserContext, monkeypatch: pytest.MonkeyPatch
) -> None:
    from templan import BudgetExceededError
    from templan.domain.planner import Planner

    original = Planner._next_leaves
    original_completes = Planner._completes

    def out_of_budget(self: Planner) -> None:
        if len(self.prefix) >= 2:
            raise BudgetExceededError("plan", states=5, seconds=2.0, max_seconds=2.0)

    def tired(self: Planner) -> Any:
        out_of_budget(self)
        return original(self)

    def tired_completes(self: Planner, leaf: int) -> bool:
        out_of_budget(self)  # a plan's check counts only the completions of its next action
        return original_completes(self, leaf)

    monkeypatch.setattr(Planner, "_next_leaves", tired)
    monkeypatch.setattr(Planner, "_completes", tired_completes)
    with running(TEA) as server:
        page = open_page(browser, server.url)
        page.check("#guide")
        click_actions(page, TEA_DEMO[:2])
        offered = enabled_cards(page, 2)
        assert page.get_attribute("#cards", "data-undecided") == "1"
        assert sorted(offered) == sorted(set(TEA_DEMO) - set(TEA_DEMO[:2]))  # every unused card
        assert "cannot tell which actions avoid a dead end" in (page.text_content("#message") or "")
        page.uncheck("#guide")
        page.click("#mode-check")
        click_actions(page, TEA_DEMO)
        page.click("#check")
        idle(page)
        message = page.text_content("#message") or ""
        assert message.startswith("Valid: the model and the domain accept this plan.")
        assert "From step 3 on, dead ends were not looked for" in message
        assert page.errors == []  # type: ignore[attr-defined]
        page.close()
