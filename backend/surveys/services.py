"""Survey campaigns: creation, clip and question generation, serving, responses."""

from __future__ import annotations

import functools
import hashlib
import random
from contextlib import nullcontext
from typing import Any

from django.db import IntegrityError, connection, transaction

from common.errors import ServiceError
from laban.models import FACTORS, POLES
from learning.models import Job
from motions.models import Take

from .models import Campaign, Clip, Question, Response, Serve, SurveySegment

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
    return _shuffled(ids, campaign, expert)


def _shuffled(ids: list[int], campaign: Campaign, expert: Any) -> list[int]:
    random.Random(_seed("order", campaign.pk, expert.pk)).shuffle(ids)
    return ids


def _side(question_id: int, expert: Any) -> bool:
    """Whether the generated clip goes on the left: fixed per question and expert."""
    return random.Random(_seed("side", question_id, expert.pk)).random() < 0.5


def _single_statement() -> Any:
    """Context for one INSERT that the database may refuse (a unique constraint).

    In autocommit one statement is atomic on its own, and a refused one leaves nothing behind,
    so no BEGIN/COMMIT round trips are spent on it; inside a caller's transaction a savepoint
    keeps a refusal from breaking that transaction.
    """
    return transaction.atomic() if connection.in_atomic_block else nullcontext()


@functools.cache
def _sql(vendor: str) -> dict[str, str]:
    """The hot path's reads, written once per database vendor from the models' tables.

    Building these joins with the ORM on every request costs several times what the database
    spends answering them; the statements themselves are plain, portable SQL.
    """
    q = connection.ops.quote_name

    def col(model: Any, field: str) -> str:
        return q(model._meta.get_field(field).column)

    question, response, serve, clip = (
        q(m._meta.db_table) for m in (Question, Response, Serve, Clip)
    )
    return {
        # every question of the campaign, in id order, and whether this expert answered it
        "order": (
            f"SELECT qn.{col(Question, 'id')}, r.{col(Response, 'id')} FROM {question} qn "
            f"LEFT JOIN {response} r ON r.{col(Response, 'question')} = qn.{col(Question, 'id')} "
            f"AND r.{col(Response, 'expert')} = %s "
            f"WHERE qn.{col(Question, 'campaign')} = %s ORDER BY qn.{col(Question, 'id')}"
        ),
        # one question with its clips' takes and the side it was served on to this expert
        "question": (
            f"SELECT qn.{col(Question, 'factor')}, qn.{col(Question, 'pole')}, "
            f"g.{col(Clip, 'take')}, c.{col(Clip, 'take')}, s.{col(Serve, 'generated_on_left')} "
            f"FROM {question} qn "
            f"INNER JOIN {clip} g ON g.{col(Clip, 'id')} = qn.{col(Question, 'generated')} "
            f"INNER JOIN {clip} c ON c.{col(Clip, 'id')} = qn.{col(Question, 'control')} "
            f"LEFT JOIN {serve} s ON s.{col(Serve, 'question')} = qn.{col(Question, 'id')} "
            f"AND s.{col(Serve, 'expert')} = %s "
            f"WHERE qn.{col(Question, 'id')} = %s AND qn.{col(Question, 'campaign')} = %s"
        ),
    }


def _fetch(name: str, params: list[Any]) -> list[tuple[Any, ...]]:
    with connection.cursor() as cursor:
        cursor.execute(_sql(connection.vendor)[name], params)
        return cursor.fetchall()


def next_question(*, campaign: Campaign, expert: Any, ahead: int = 0) -> dict[str, Any] | None:
    """The expert's next unanswered question in their order; recorded as served to them.

    The hot path of a survey sitting: two reads (the campaign's questions with whether this
    expert answered each; the chosen question with its clips and any stored side) and, the
    first time a question is shown, one insert of its side.
    """
    if campaign.state != Campaign.State.READY:
        raise ServiceError(
            f"the campaign is {campaign.state}, not ready", code="conflict", status_code=409
        )
    rows = _fetch("order", [expert.pk, campaign.pk])
    answered = {qid for qid, response in rows if response is not None}
    order = _shuffled([qid for qid, _ in rows], campaign, expert)
    pending = [q for q in order if q not in answered]
    if len(pending) <= ahead:
        return None
    qid = pending[ahead]
    factor, pole, gen, ctl, stored_side = _fetch("question", [expert.pk, qid, campaign.pk])[0]
    if stored_side is None:
        generated_on_left = _side(qid, expert)
        try:
            with _single_statement():
                Serve.objects.create(
                    question_id=qid, expert=expert, generated_on_left=generated_on_left
                )
        except IntegrityError:
            pass  # a concurrent call stored it first, with the same side (a function of both)
    else:
        generated_on_left = bool(stored_side)
    left, right = (gen, ctl) if generated_on_left else (ctl, gen)
    return {
        "id": qid,
        "left": left,
        "right": right,
        "prompt": prompt(factor, pole),
        "factor": factor,
        "pole": pole,
        "answered": len(answered),
        "total": len(order),
        "remaining": len(pending),
    }


def record_response(*, campaign: Campaign, expert: Any, data: dict[str, Any]) -> Response:
    """Store the expert's answer to a question served to them; exactly one per question.

    One read (the question in this campaign with the side it was served on) and one insert;
    the database's unique constraint refuses a second answer, also between concurrent posts.
    """
    # Beyond the id column's range no question can match (and SQLite refuses such a number).
    in_range = 0 < data["question"] < 2**63
    found = _fetch("question", [expert.pk, data["question"], campaign.pk]) if in_range else []
    if not found:
        raise ServiceError("no such question in this campaign", fields={"question": ["unknown"]})
    stored_side = found[0][4]
    if stored_side is None:
        raise ServiceError(
            "this question was not served to you",
            code="not_served",
            fields={"question": ["not served to this expert"]},
        )
    choice = data["choice"]
    chose_generated = None
    if choice != Response.Choice.CANNOT_TELL:
        chose_generated = (choice == Response.Choice.LEFT) == bool(stored_side)
    try:
        with _single_statement():
            return Response.objects.create(
                question_id=data["question"],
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
