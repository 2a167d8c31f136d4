"""Survey campaigns: creation, clip and question generation, serving, responses."""

from __future__ import annotations

import hashlib
import random
from typing import Any

from django.db import IntegrityError, transaction

from common.errors import ServiceError
from laban.models import FACTORS, POLES
from learning.models import Job
from motions.models import Take

from .models import Campaign, Question, Response, Serve, SurveySegment

DEFAULT_ALPHAS = [-2.0, -1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0]


def prompt(factor: str, pole: str) -> str:
    return f"Which animation better demonstrates {pole.capitalize()} {factor.capitalize()}?"


def check_factor_pole(factor: str, pole: str, where: str = "") -> None:
    if factor not in FACTORS:
        raise ServiceError(
            f"{where}factor must be one of {', '.join(FACTORS)}", fields={"factor": list(FACTORS)}
        )
    if pole not in POLES[factor]:
        raise ServiceError(
            f"{where}pole of {factor} must be one of {', '.join(POLES[factor])}",
            fields={"pole": list(POLES[factor])},
        )


def _check_range(rng: Any, take: Take, what: str) -> tuple[int, int]:
    if (
        not isinstance(rng, list | tuple)
        or len(rng) != 2
        or not all(isinstance(v, int) for v in rng)
        or not 0 <= rng[0] < rng[1] <= take.frame_count
    ):
        raise ServiceError(
            f"{what} must be [start, end) within [0, {take.frame_count}]",
            fields={"segments": [what]},
        )
    return int(rng[0]), int(rng[1])


def create_campaign(*, data: dict[str, Any], user: Any) -> Campaign:
    """Campaign, segments and its generation job in one transaction; the job runs on commit."""
    from learning.services import enqueue_on_commit

    low, high = data["low_take"], data["high_take"]
    if low.skeleton_id is None or low.skeleton_id != high.skeleton_id:
        raise ServiceError(
            "low_take and high_take must be skeleton takes of one skeleton",
            fields={"high_take": ["skeleton differs from low_take"]},
        )
    alphas = data.get("alphas") or DEFAULT_ALPHAS
    if any(not -2.0 <= a <= 2.0 for a in alphas):
        raise ServiceError("alphas must lie in [-2, 2]", fields={"alphas": ["in [-2, 2]"]})
    check_factor_pole(data["factor"], data["pole"])
    segments = data.get("segments") or [
        {
            "name": "whole take",
            "low_range": [0, low.frame_count],
            "high_range": [0, high.frame_count],
        }
    ]
    rows = []
    for i, seg in enumerate(segments):
        if not isinstance(seg, dict) or not seg.get("name"):
            raise ServiceError(f"segment {i + 1} needs a name", fields={"segments": [i]})
        factor = seg.get("factor") or data["factor"]
        pole = seg.get("pole") or data["pole"]
        check_factor_pole(factor, pole, f"segment {seg['name']!r}: ")
        ls, le = _check_range(seg.get("low_range"), low, f"segment {seg['name']!r} low_range")
        hs, he = _check_range(seg.get("high_range"), high, f"segment {seg['name']!r} high_range")
        rows.append(
            dict(
                name=seg["name"],
                low_start=ls,
                low_end=le,
                high_start=hs,
                high_end=he,
                factor=factor,
                pole=pole,
                order=i,
            )
        )
    with transaction.atomic():
        campaign = Campaign.objects.create(
            name=data["name"],
            low_take=low,
            high_take=high,
            alphas=sorted(set(alphas)),
            controls=data.get("controls", Campaign.Controls.BOTH),
            questions_per_segment=data.get("questions_per_segment", 1),
            factor=data["factor"],
            pole=data["pole"],
            attention_checks=data.get("attention_checks", True),
            created_by=user,
        )
        for row in rows:
            SurveySegment.objects.create(campaign=campaign, **row)
        job = Job.objects.create(
            type="survey_generate", params={"campaign": campaign.pk}, created_by=user
        )
        campaign.job = job
        campaign.save(update_fields=["job"])
        enqueue_on_commit(job)
    return campaign


def build_questions(campaign: Campaign) -> int:
    """Questions for every segment, alpha, control and repetition, plus attention checks."""
    controls = {"high": [1.0], "low": [0.0], "both": [1.0, 0.0]}[campaign.controls]
    made = 0
    with transaction.atomic():
        campaign.questions.all().delete()
        for seg in campaign.segments.all():
            clips = {c.alpha: c for c in seg.clips.all()}
            for alpha in campaign.alphas:
                for control_alpha in controls:
                    if alpha == control_alpha:
                        continue  # a clip against itself is the identical-pair check
                    for rep in range(campaign.questions_per_segment):
                        Question.objects.create(
                            campaign=campaign,
                            segment=seg,
                            generated=clips[alpha],
                            control=clips[control_alpha],
                            control_kind="high" if control_alpha == 1.0 else "low",
                            alpha=alpha,
                            factor=seg.factor,
                            pole=seg.pole,
                            repetition=rep,
                        )
                        made += 1
            if campaign.attention_checks:
                Question.objects.create(
                    campaign=campaign,
                    segment=seg,
                    kind=Question.Kind.IDENTICAL,
                    generated=clips[1.0],
                    control=clips[1.0],
                    control_kind="high",
                    alpha=1.0,
                    factor=seg.factor,
                    pole=seg.pole,
                )
                top = max(campaign.alphas)
                # The most extrapolated clip against the low control: the high pole is obvious.
                Question.objects.create(
                    campaign=campaign,
                    segment=seg,
                    kind=Question.Kind.OBVIOUS,
                    generated=clips[top],
                    control=clips[0.0],
                    control_kind="low",
                    alpha=top,
                    factor=seg.factor,
                    pole=seg.pole,
                )
                made += 2
    return made


def _seed(*parts: Any) -> int:
    return int(hashlib.sha256(":".join(map(str, parts)).encode()).hexdigest()[:12], 16)


def question_order(campaign: Campaign, expert: Any) -> list[int]:
    """Each expert's own random (but stable, so resumable) order of the questions."""
    ids = list(campaign.questions.order_by("id").values_list("id", flat=True))
    random.Random(_seed("order", campaign.pk, expert.pk)).shuffle(ids)
    return ids


def next_question(*, campaign: Campaign, expert: Any, ahead: int = 0) -> dict[str, Any] | None:
    if campaign.state != Campaign.State.READY:
        raise ServiceError(
            f"the campaign is {campaign.state}, not ready", code="conflict", status_code=409
        )
    order = question_order(campaign, expert)
    answered = set(
        Response.objects.filter(question__campaign=campaign, expert=expert).values_list(
            "question_id", flat=True
        )
    )
    pending = [q for q in order if q not in answered]
    if len(pending) <= ahead:
        return None
    qid = pending[ahead]
    question = Question.objects.select_related("generated", "control").get(pk=qid)
    left_generated = random.Random(_seed("side", qid, expert.pk)).random() < 0.5
    serve, _ = Serve.objects.get_or_create(
        question=question, expert=expert, defaults={"generated_on_left": left_generated}
    )
    gen, ctl = question.generated.take_id, question.control.take_id
    left, right = (gen, ctl) if serve.generated_on_left else (ctl, gen)
    return {
        "id": question.pk,
        "left": left,
        "right": right,
        "prompt": prompt(question.factor, question.pole),
        "factor": question.factor,
        "pole": question.pole,
        "answered": len(answered),
        "total": len(order),
        "remaining": len(pending),
    }


def record_response(*, campaign: Campaign, expert: Any, data: dict[str, Any]) -> Response:
    question = Question.objects.filter(pk=data["question"], campaign=campaign).first()
    if question is None:
        raise ServiceError("no such question in this campaign", fields={"question": ["unknown"]})
    serve = Serve.objects.filter(question=question, expert=expert).first()
    if serve is None:
        raise ServiceError(
            "this question was not served to you",
            code="not_served",
            fields={"question": ["not served to this expert"]},
        )
    choice = data["choice"]
    chose_generated = None
    if choice != Response.Choice.CANNOT_TELL:
        chose_generated = (choice == Response.Choice.LEFT) == serve.generated_on_left
    try:
        with transaction.atomic():
            return Response.objects.create(
                question=question,
                expert=expert,
                choice=choice,
                chose_generated=chose_generated,
                response_ms=data.get("response_ms"),
                note=data.get("note", ""),
                new_quality=bool(data.get("new_quality", False)),
            )
    except IntegrityError as exc:
        raise ServiceError(
            "you already answered this question", code="conflict", status_code=409
        ) from exc
