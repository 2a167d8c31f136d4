"""In the browser: agreement shows alpha, AC2 and rwg together on one colour scale (dashboard
and annotate page), and a jobs list row names its takes, its worker and its run time; none of
it overflows its panel."""

from __future__ import annotations

from datetime import timedelta

import pytest
from django.contrib.auth.models import Group
from django.utils import timezone

from laban import services as laban_services
from learning.models import Job

from .test_every_page import OVERFLOWING, PANELS
from .test_expert_flow import login, make_take

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def crowded_space(take, django_user_model) -> None:
    """Three experts rate Space "Direct" in three spans (the paradox: alpha < 0)."""
    rows = {"ann": (0.9, 0.6, 0.8), "bob": (0.7, 1.0, 0.9), "cy": (1.0, 0.8, 0.6)}
    for name, values in rows.items():
        expert = django_user_model.objects.create_user(name, password="x-Test-pw-9")
        expert.groups.add(Group.objects.get_or_create(name="laban_expert")[0])
        for k, v in enumerate(values):
            laban_services.create_annotation(
                annotator=expert,
                take=take,
                data={"start_frame": 20 * k, "end_frame": 20 * (k + 1), "space": v},
            )


def figures(page, scope: str) -> dict[str, str]:
    return page.evaluate(
        """(scope) => Object.fromEntries([...document.querySelectorAll(scope + ' [data-stat]')]
             .map((e) => [e.dataset.stat, e.dataset.level]))""",
        scope,
    )


def test_agreement_shows_alpha_ac2_and_rwg_together_on_one_scale(
    browser, live_server, django_user_model
):
    take = make_take("punch high", 1.5, 2)
    crowded_space(take, django_user_model)
    _, page, errors = login(browser, live_server, django_user_model, "res", "researcher")
    page.goto(f"{live_server.url}/dashboard/")
    cell = f'#agreement-body tr[data-take="{take.pk}"] td[data-factor="space"]'
    page.wait_for_selector(cell)
    # alpha is negative (red), AC2 and rwg high (green): the same three as the API reports.
    assert figures(page, cell) == {"alpha": "low", "ac2": "high", "rwg": "high"}
    assert "stable when ratings crowd one pole" in page.text_content("#agreement-explain")
    assert page.text_content(".alpha-legend") == "< 0.6670.667–0.8≥ 0.8"
    page.locator("#agreement-table").screenshot(path="/tmp/ems-e2e-agreement-dashboard.png")
    assert page.evaluate(OVERFLOWING, PANELS) == []

    page.goto(f"{live_server.url}/annotate/{take.pk}/")
    cell = '.ag-table tr.ag-whole td[data-factor="space"]'
    page.wait_for_selector(cell, timeout=30_000)
    assert figures(page, cell) == {"alpha": "low", "ac2": "high", "rwg": "high"}
    legend = page.text_content(".ag-legend")
    page.locator("#agreement-panel").screenshot(path="/tmp/ems-e2e-agreement-annotate.png")
    assert "AC2 (Gwet’s AC2)" in legend and "≥ 0.8" in legend
    assert page.evaluate(OVERFLOWING, PANELS) == []
    assert errors == []


def test_a_jobs_row_names_its_takes_worker_and_run_time(browser, live_server, django_user_model):
    low, high = make_take("punch low", 0.5, 1), make_take("punch high", 1.5, 2)
    now = timezone.now()
    job = Job.objects.create(
        type="interpolate",
        params={"low_take": low.pk, "high_take": high.pk, "alphas": [0.5, 2.0], "timing": "blend"},
        state="succeeded",
        worker="celery@lab-node-7",
        started_at=now - timedelta(seconds=75),
        finished_at=now,
    )
    _, page, errors = login(browser, live_server, django_user_model, "res", "researcher")
    page.goto(f"{live_server.url}/jobs/")
    row = page.locator(f'#jobs-body tr[data-job="{job.pk}"]')
    row.wait_for()
    page.wait_for_function("() => window.__jobs.types.length > 0")  # the defaults are known
    inputs = row.locator(".job-inputs")
    assert inputs.text_content() == "low take: punch low · high take: punch high · alphas 0.5, 2"
    assert row.locator("a.job-input-take").first.get_attribute("href") == (
        f"/viewer/?takes={low.pk}"
    )
    assert row.locator(".run-time").text_content() == "1m 15s"
    assert row.locator(".job-worker").text_content() == "on celery@lab-node-7"
    page.locator("#jobs-table").screenshot(path="/tmp/ems-e2e-jobs-row.png")
    assert page.evaluate(OVERFLOWING, PANELS) == []
    assert errors == []
