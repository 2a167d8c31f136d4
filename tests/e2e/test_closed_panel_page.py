"""The annotate page of a take whose panel closed: the expert's frozen annotations open
read-only and marking is refused up front, instead of failing with a 409 on Save."""

from __future__ import annotations

import pytest

from laban import services as laban_services
from laban.models import EffortAnnotation

from .test_expert_flow import login, make_take

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def test_a_closed_panel_makes_the_experts_annotations_read_only_on_the_page(
    browser, live_server, django_user_model
):
    take = make_take("punch high", 1.5, 2)
    expert, page, errors = login(
        browser, live_server, django_user_model, "frozen-expert", "laban_expert"
    )
    panel = laban_services.create_panel(name="Pilot", takes=[take], experts=[expert], user=None)
    annotation = laban_services.create_annotation(
        annotator=expert, take=take, data={"start_frame": 0, "end_frame": 30, "weight": 0.8}
    )
    laban_services.close_panel(panel=panel)
    page.goto(f"{live_server.url}/annotate/{take.pk}/")
    page.wait_for_function("() => window.__annotate && window.__annotate.ready", timeout=30_000)
    note = page.locator("#tl-locked")
    note.wait_for()
    assert "Pilot" in note.text_content() and "read-only" in note.text_content()
    page.evaluate(f"() => window.__annotate.select({annotation.pk})")
    assert page.evaluate("() => window.__annotate.state.draft") is None
    assert not page.is_visible("#ed-save") and not page.is_visible("#ed-delete")
    assert "panel closed" in page.text_content("#editor-sub")
    page.keyboard.press("[")
    assert page.evaluate("() => window.__annotate.state.mark.phase") == "idle"
    assert page.is_hidden("#mark-buttons")
    assert EffortAnnotation.objects.get(pk=annotation.pk).weight == 0.8
    assert errors == []
