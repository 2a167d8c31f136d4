"""Every page, in every role, on a small database: once the network is idle no page shows a
"Loading…", logs a console error or throws, and no main panel is wider than its box (content
clipped or pushed out of it: scrollWidth > clientWidth + 1)."""

from __future__ import annotations

import re

import pytest
from django.contrib.auth.models import Group
from django.test import Client

from learning.models import Job
from motionlab import synthetic
from motions import services
from motions.models import Take
from surveys import services as survey_services

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]

ROLES = ("viewer", "laban_expert", "researcher", "admin")
# Pages of some roles only; the others get the "your role cannot" page (403), checked too.
ONLY = {
    "/dashboard/": {"researcher", "admin"},
    "/work/": {"laban_expert", "researcher", "admin"},  # My work: panels and surveys
    "/surveys/{campaign}/": {"researcher", "admin"},  # the analysis
    "/survey/{campaign}/": {"laban_expert", "researcher", "admin"},  # player (researchers: preview)
}
# Known 4xx a page asks for and handles, left for later work: the spine page of a rigid take
# asks for its spine first and, on the 404, lists the deformable takes made from it (issue
# 19 item 4 makes the pages know which takes have a spine before asking).
KNOWN_REFUSALS = (re.compile(r"/api/takes/\d+/spine/?$"),)

# The panels a page lays its content in; an element wider than one of them makes it scroll
# sideways or clips what it holds.
PANELS = "main.ems-main, main.ems-main > *, .panel, .ems-main section, .ems-main table"

OVERFLOWING = """(selector) => {
  const out = [];
  for (const el of document.querySelectorAll(selector)) {
    if (!el.getClientRects().length || getComputedStyle(el).visibility === 'hidden') continue;
    const style = getComputedStyle(el);
    // A deliberate scroll box (a wide table's wrapper) scrolls; it does not overflow.
    if (['auto', 'scroll'].includes(style.overflowX)) continue;
    if (el.scrollWidth > el.clientWidth + 1) {
      const id = el.id ? '#' + el.id : '';
      const names = typeof el.className === 'string' ? el.className.trim() : '';
      const cls = names ? '.' + names.split(/\\s+/).join('.') : '';
      out.push(`${el.tagName.toLowerCase()}${id}${cls}: ${el.scrollWidth} > ${el.clientWidth}`);
    }
  }
  return out;
}"""


SHOWN_THOUGH_HIDDEN = """() => [...document.querySelectorAll('[hidden]')]
  .filter((el) => getComputedStyle(el).display !== 'none')
  .map((el) => el.tagName.toLowerCase() + (el.id ? '#' + el.id : '') + ' ' + el.className)"""


def make_take(name: str, intensity: float, seed: int) -> Take:
    return services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=2.0, intensity=intensity, seed=seed),
        meta=services.TakeMeta(name=name, content="punch", style="synthetic"),
        source=Take.Source.SYNTHETIC,
    )


def small_database(researcher) -> dict[str, int]:
    """Two synthetic takes, a finished job, a ready survey campaign over them."""
    from jobs.tasks import run_job

    low = make_take("synthetic punch low", 0.5, 1)
    high = make_take("synthetic punch high", 1.5, 2)
    Take.objects.filter(pk=low.pk).update(intensity="low")
    Take.objects.filter(pk=high.pk).update(intensity="high")
    job = Job.objects.create(
        type="positions", params={"take": low.pk, "force": True}, created_by=researcher
    )
    run_job(job.pk)
    campaign = survey_services.create_campaign(
        data={
            "name": "synthetic punch weight",
            "low_take": low,
            "high_take": high,
            "alphas": [0.0, 1.0, 2.0],
            "factor": "weight",
            "pole": "strong",
        },
        user=researcher,
    )
    run_job(campaign.job_id)
    assert Job.objects.get(pk=campaign.job_id).state == "succeeded"
    return {"low": low.pk, "high": high.pk, "job": job.pk, "campaign": campaign.pk}


def pages(ids: dict[str, int]) -> list[str]:
    """Every page of backend/config/urls.py with an object of the small database."""
    return [
        "/takes/",
        f"/viewer/?takes={ids['low']},{ids['high']}",
        f"/spine/{ids['low']}/",
        "/jobs/",
        "/jobs/new/",
        f"/jobs/{ids['job']}/",
        f"/annotate/{ids['low']}/",
        "/surveys/",
        "/surveys/{campaign}/",
        "/survey/{campaign}/",
        "/dashboard/",
        "/work/",
    ]


def note_console(message, errors: list[str]) -> None:
    # A refused request logs "Failed to load resource"; note_refusal reports it with its URL.
    if message.type == "error" and not message.text.startswith("Failed to load resource"):
        errors.append(f"console: {message.text}")


def note_refusal(response, errors: list[str]) -> None:
    if response.status < 400 or response.request.resource_type == "document":
        return
    url = response.url.split("?", 1)[0]
    if not any(known.search(url) for known in KNOWN_REFUSALS):
        errors.append(f"{response.status} from {response.request.method} {response.url}")


def visible_loading(page) -> list[str]:
    found = page.get_by_text(re.compile(r"Loading"))
    return [found.nth(i).inner_text() for i in range(found.count()) if found.nth(i).is_visible()]


def test_no_page_in_any_role_is_stuck_loading_erring_or_overflowing(
    browser, live_server, django_user_model
):
    users = {}
    for role in ROLES:
        user = django_user_model.objects.create_user(f"walker-{role}", password="x-Test-pw-9")
        user.groups.add(Group.objects.get_or_create(name=role)[0])
        if role == "admin":
            user.is_superuser = user.is_staff = True
            user.save()
        users[role] = user
    ids = small_database(users["researcher"])
    # My work then lists a panel for the expert and for the researcher who made it.
    from laban import services as laban_services

    laban_services.create_panel(
        name="walk panel",
        takes=list(Take.objects.filter(pk__in=[ids["low"], ids["high"]])),
        experts=[users["laban_expert"]],
        user=users["researcher"],
    )
    problems: list[str] = []
    for role, user in users.items():
        client = Client()
        client.force_login(user)
        context = browser.new_context(viewport={"width": 1280, "height": 800})
        context.add_cookies(
            [
                {
                    "name": "sessionid",
                    "value": client.cookies["sessionid"].value,
                    "url": live_server.url,
                }
            ]
        )
        page = context.new_page()
        errors: list[str] = []
        page.on("pageerror", lambda exc, errors=errors: errors.append(f"page error: {exc}"))
        page.on("console", lambda m, errors=errors: note_console(m, errors))
        page.on("response", lambda r, errors=errors: note_refusal(r, errors))
        try:
            for template in pages(ids):
                path = template.format(**ids)
                errors.clear()
                response = page.goto(f"{live_server.url}{path}")
                page.wait_for_load_state("networkidle")
                where = f"{role} {path}"
                status = response.status if response is not None else None
                if role not in ONLY.get(template, set(ROLES)):
                    if status != 403 or "This page is for" not in page.inner_text("main"):
                        problems.append(f"{where}: {status}, not the role page")
                    continue
                if status is None or status >= 400:
                    problems.append(f"{where}: status {status}")
                    continue
                # A last render after the final response; on a loaded machine it can take a
                # moment, so "stuck" means still loading 3 s after the network went idle.
                for _ in range(10):
                    page.wait_for_timeout(300)
                    if not visible_loading(page):
                        break
                for text in visible_loading(page):
                    problems.append(f"{where}: visible {text!r} after the network is idle")
                problems += [f"{where}: {e}" for e in errors]
                # .btn { display: inline-flex } once showed "hidden" buttons (common.css).
                problems += [
                    f"{where}: drawn though hidden: {h}" for h in page.evaluate(SHOWN_THOUGH_HIDDEN)
                ]
                problems += [
                    f"{where}: wider than its panel: {o}"
                    for o in page.evaluate(OVERFLOWING, PANELS)
                ]
        finally:
            context.close()
    assert not problems, "\n".join(problems)
