"""Survey campaigns: creation, clip and question generation, serving, responses."""

from __future__ import annotations

import functools
import hashlib
import hmac
import logging
import random
from contextlib import nullcontext
from typing import Any

from django.conf import settings
from django.db import IntegrityError, connection, transaction
from django.db.models import ProtectedError
from django.utils import timezone

from common.errors import ServiceError
from laban.models import FACTORS, POLES
from learning.limits import ALPHA_RANGE, MAX_ALPHAS, MAX_DTW_CELLS  # one bound for jobs and surveys
from learning.models import Job
from learning.services import submit_job
from motions import storage
from motions.models import Take

from .models import (
    Campaign,
    Clip,
    Question,
    Response,
    Serve,
    SurveySegment,
    closed_error,
    generating_job,
)

log = logging.getLogger(__name__)

DEFAULT_ALPHAS = [-2.0, -1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0]

# Bounds of a campaign. They are generous for a real study and keep one generation job (and
# its one transaction, which holds SQLite's write lock) to seconds and megabytes:
# - alphas: the dissertation's grid (7.5) is 9 values in [-2, 2]; 16, as the interpolate job
#   allows (learning.limits.MAX_ALPHAS).
# - segments: a phrase splits into a handful of components (7.2); 50 is far beyond that.
# - questions_per_segment (repetitions of each alpha/control pair): repeated items measure an
#   expert's consistency, and 2-3 repetitions do; 20 is generous.
# - MAX_QUESTIONS: an expert answers "hundreds of questions" in a sitting (7.5); 5,000 at
#   ~5 s each is 7 hours of one expert's answering, beyond any real campaign.
# - MAX_DTW_CELLS: each segment's DTW costs low x high frames in time and memory (measured:
#   3,000 x 3,000 frames 6 s and 260 MB, 6,000 x 6,000 31 s and 700 MB); 16 million cells is
#   one 4,000-frame pair (33 s a side at 120 fps; a phrase of 7.2 lasts about 10 s).
# - MAX_CLIP_FRAMES: frames stored over all clips (each segment's aligned length, at most
#   low + high - 1, per alpha; about 1 kB a frame with its frame stream): 10 s phrases at
#   120 fps with the default alphas store about 22,000; 200,000 bounds the media a campaign
#   can add to some 200 MB.
MAX_SEGMENTS = 50
MAX_REPETITIONS = 20
MAX_QUESTIONS = 5_000
MAX_CLIP_FRAMES = 200_000
SEGMENT_NAME_MAX = 200  # SurveySegment.name's max_length
CONTROL_ALPHAS = {"high": [1.0], "low": [0.0], "both": [1.0, 0.0]}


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
        message = f"{what} must be [start, end) within [0, {take.frame_count}]"
        # The form lists fields, not the message: the field error must say what is wrong.
        raise ServiceError(message, fields={"segments": [message]})
    return int(rng[0]), int(rng[1])


def question_count(
    *, alphas: list[float], controls: str, repetitions: int, segments: int, attention_checks: bool
) -> int:
    """How many questions :func:`build_questions` makes for these settings."""
    pairs = sum(1 for a in set(alphas) for c in CONTROL_ALPHAS[controls] if a != c)
    return segments * (pairs * repetitions + (2 if attention_checks else 0))


def check_regenerable(campaign: Campaign, *, job: Job | None = None) -> None:
    """Refuse (409) to generate ``campaign``'s clips again (:meth:`Campaign.check_regenerable`)."""
    campaign.check_regenerable(job=job)


def discard_clips(campaign: Campaign) -> int:
    """Delete a campaign's questions, clips and the clips' takes with their media files.

    Call inside the transaction that stores the new clips: the files go only once it commits.
    A clip take something else protects (another campaign uses it as its low or high take) is
    kept, without its clip. Returns how many takes went.
    """
    take_ids = list(
        Clip.objects.filter(segment__campaign=campaign).values_list("take_id", flat=True)
    )
    campaign.questions.all().delete()
    Clip.objects.filter(segment__campaign=campaign).delete()
    takes = Take.objects.filter(pk__in=take_ids)
    dirs = list(takes.values_list("data_path", flat=True))
    try:
        # One delete for all (what motions.services.delete_take does for one take): deleting
        # hundreds one by one would hold SQLite's write lock for seconds.
        with transaction.atomic():
            takes.delete()
    except ProtectedError:
        return _discard_one_by_one(campaign, take_ids)
    for take_dir in dirs:
        transaction.on_commit(functools.partial(storage.remove_take_dir, take_dir))
    return len(dirs)


def _discard_one_by_one(campaign: Campaign, take_ids: list[int]) -> int:
    removed = 0
    for take in Take.objects.filter(pk__in=take_ids):
        try:
            with transaction.atomic():
                take.delete()
        except ProtectedError:
            log.warning("campaign %s: clip take %s is used elsewhere; kept", campaign.pk, take.pk)
            continue
        transaction.on_commit(functools.partial(storage.remove_take_dir, take.data_path))
        removed += 1
    return removed


def clip_order(campaign: Campaign, segment: SurveySegment, alphas: list[float]) -> list[float]:
    """The order in which a segment's clips are created: shuffled, so take ids (which experts
    see) do not follow alpha. Seeded per campaign and segment with the server's secret (see
    :func:`_seed`): a regeneration makes the same order, and nobody can recompute it from the
    ids."""
    order = list(alphas)
    random.Random(_seed("clips", campaign.pk, segment.pk)).shuffle(order)
    # A shuffle may still come out in alpha order (1 in 60 for five clips, either way round):
    # then the ids would follow alpha after all. Two swapped clips break it, still seeded.
    if len(order) > 2 and order in (sorted(order), sorted(order, reverse=True)):
        order[0], order[1] = order[1], order[0]
    return order


def _check_generation_cost(rows: list[dict[str, Any]], alphas: list[float]) -> None:
    """Refuse segments whose alignment or clips would exceed the job's budget (see above)."""
    cells = sum((r["low_end"] - r["low_start"]) * (r["high_end"] - r["high_start"]) for r in rows)
    if cells > MAX_DTW_CELLS:
        raise ServiceError(
            f"the segments' alignments would cost {cells} DTW cells (low x high frames, summed); "
            f"at most {MAX_DTW_CELLS}: use shorter or fewer segments",
            fields={"segments": [f"{cells} DTW cells; at most {MAX_DTW_CELLS}"]},
        )
    per_alpha = sum(
        r["low_end"] - r["low_start"] + r["high_end"] - r["high_start"] - 1 for r in rows
    )
    frames = per_alpha * len(set(alphas) | {0.0, 1.0})
    if frames > MAX_CLIP_FRAMES:
        raise ServiceError(
            f"the clips could hold up to {frames} frames; at most {MAX_CLIP_FRAMES}: use "
            "shorter or fewer segments, or fewer alphas",
            fields={"segments": [f"up to {frames} clip frames; at most {MAX_CLIP_FRAMES}"]},
        )


def _effort_edits(job_ids: list[int]) -> tuple[Take, str, dict[float, int], list[Job]]:
    """The source take, the factor turned, ``{knob value: edited take id}`` and the jobs of an
    Effort campaign; a 400 naming the job for anything that is not one factor of one take."""
    jobs = {j.pk: j for j in Job.objects.filter(pk__in=job_ids)}
    values: dict[float, int] = {}
    factors, sources = set(), set()
    for pk in job_ids:
        job = jobs.get(pk)
        if job is None or job.type != "effort_edit":
            raise ServiceError(
                f"job {pk} is not an effort_edit job", fields={"effort_job": [f"job {pk}"]}
            )
        if job.state != Job.State.SUCCEEDED:
            raise ServiceError(
                f"effort_edit job {pk} has not succeeded (it is {job.state})",
                fields={"effort_job": [f"job {pk} is {job.state}"]},
            )
        result = job.result or {}
        sources.add(result.get("source_take"))
        family = result.get("family")
        if family:
            factors.add(family["factor"])
            members = [(m["value"], m["take"]) for m in family["members"]]
        else:
            turned = [f for f in FACTORS if (result.get("knobs") or {}).get(f)]
            if len(turned) != 1:
                raise ServiceError(
                    f"effort_edit job {pk} turns {len(turned)} knobs; a campaign asks about one "
                    "factor, so each edit must turn exactly one",
                    fields={"effort_job": [f"job {pk}"]},
                )
            factors.update(turned)
            members = [(float(result["knobs"][turned[0]]), result["take"])]
        for value, take_id in members:
            if value in values:
                raise ServiceError(
                    f"knob value {value:g} appears twice", fields={"effort_job": [f"{value:g}"]}
                )
            values[float(value)] = int(take_id)
    if len(sources) != 1 or len(factors) != 1:
        raise ServiceError(
            "the effort_edit jobs must be edits of one take turning one factor; got takes "
            f"{sorted(map(str, sources))} and factors {sorted(factors)}",
            fields={"effort_job": ["one take, one factor"]},
        )
    source_id = next(iter(sources))
    source = (
        Take.objects.filter(pk=int(source_id)).select_related("skeleton").first()
        if isinstance(source_id, int)
        else None
    )
    if source is None or Take.objects.filter(pk__in=values.values()).count() != len(values):
        raise ServiceError(
            "the edited take or one of its edits no longer exists",
            fields={"effort_job": ["takes gone"]},
        )
    return source, next(iter(factors)), values, [jobs[pk] for pk in job_ids]


def _create_effort_campaign(data: dict[str, Any], user: Any) -> Campaign:
    source, factor, values, jobs = _effort_edits(data["effort_job"])
    if data.get("factor") and data["factor"] != factor:
        raise ServiceError(
            f"the edits turn {factor}, not {data['factor']}", fields={"factor": [factor]}
        )
    pole = data.get("pole") or POLES[factor][1]
    check_factor_pole(factor, pole)
    repetitions = data.get("questions_per_segment", 1)
    if not 1 <= repetitions <= MAX_REPETITIONS:
        raise ServiceError(
            f"questions_per_segment must lie in [1, {MAX_REPETITIONS}]",
            fields={"questions_per_segment": [f"in [1, {MAX_REPETITIONS}]"]},
        )
    with transaction.atomic():
        campaign = Campaign.objects.create(
            name=data["name"],
            low_take=source,
            high_take=source,
            alphas=sorted(values),
            controls=Campaign.Controls.LOW,
            questions_per_segment=repetitions,
            factor=factor,
            pole=pole,
            attention_checks=data.get("attention_checks", True),
            created_by=user,
        )
        campaign.effort_jobs.set(jobs)
        SurveySegment.objects.create(
            campaign=campaign,
            name="whole take",
            low_start=0,
            low_end=source.frame_count,
            high_start=0,
            high_end=source.frame_count,
            factor=factor,
            pole=pole,
            order=0,
        )
        job = submit_job(
            job_type="survey_generate", params={"campaign": campaign.pk}, user=user, on_commit=True
        )
        campaign.job = job
        campaign.save(update_fields=["job"])
    return campaign


def effort_clip_takes(campaign: Campaign) -> dict[float, int]:
    """``{knob value: take id}`` of an Effort campaign's clips: the edits, and 0 the source."""
    _, _, values, _ = _effort_edits(list(campaign.effort_jobs.values_list("pk", flat=True)))
    return {0.0: campaign.low_take_id, **values}


def create_campaign(*, data: dict[str, Any], user: Any) -> Campaign:
    """Campaign, segments and its generation job in one transaction; the job runs on commit.

    With ``effort_job`` the campaign tests Effort knobs: its clips are the edits those jobs made
    and the control is the unedited take (:func:`effort_clip_takes`).
    """
    if data.get("effort_job") is not None:
        return _create_effort_campaign(data, user)
    low, high = data["low_take"], data["high_take"]
    if low.skeleton is None or not low.skeleton.same_joints(high.skeleton):
        raise ServiceError(
            "low_take and high_take must be skeleton takes of one skeleton",
            fields={"high_take": ["skeleton differs from low_take"]},
        )
    alphas = data.get("alphas") or DEFAULT_ALPHAS
    lo, hi = ALPHA_RANGE
    if any(not lo <= a <= hi for a in alphas):
        within = f"in [{lo:g}, {hi:g}]"
        raise ServiceError(f"alphas must lie {within}", fields={"alphas": [within]})
    if len(set(alphas)) > MAX_ALPHAS:
        raise ServiceError(
            f"at most {MAX_ALPHAS} alphas", fields={"alphas": [f"at most {MAX_ALPHAS} values"]}
        )
    check_factor_pole(data["factor"], data["pole"])
    segments = data.get("segments") or [
        {
            "name": "whole take",
            "low_range": [0, low.frame_count],
            "high_range": [0, high.frame_count],
        }
    ]
    if len(segments) > MAX_SEGMENTS:
        raise ServiceError(
            f"at most {MAX_SEGMENTS} segments",
            fields={"segments": [f"at most {MAX_SEGMENTS} segments"]},
        )
    repetitions = data.get("questions_per_segment", 1)
    if not 1 <= repetitions <= MAX_REPETITIONS:
        raise ServiceError(
            f"questions_per_segment must lie in [1, {MAX_REPETITIONS}]",
            fields={"questions_per_segment": [f"in [1, {MAX_REPETITIONS}]"]},
        )
    controls = data.get("controls", Campaign.Controls.BOTH)
    total = question_count(
        alphas=alphas,
        controls=controls,
        repetitions=repetitions,
        segments=len(segments),
        attention_checks=data.get("attention_checks", True),
    )
    if total > MAX_QUESTIONS:
        raise ServiceError(
            f"the campaign would have {total} questions; at most {MAX_QUESTIONS} "
            "(fewer segments, alphas or questions_per_segment)",
            fields={"questions_per_segment": [f"{total} questions; at most {MAX_QUESTIONS}"]},
        )
    rows = []
    for i, seg in enumerate(segments):
        if not isinstance(seg, dict) or not seg.get("name") or not isinstance(seg["name"], str):
            message = f"segment {i + 1} needs a name"
            raise ServiceError(message, fields={"segments": [message]})
        if len(seg["name"]) > SEGMENT_NAME_MAX:
            message = f"segment {i + 1}'s name is longer than {SEGMENT_NAME_MAX} characters"
            raise ServiceError(message, fields={"segments": [message]})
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
    _check_generation_cost(rows, alphas)
    with transaction.atomic():
        campaign = Campaign.objects.create(
            name=data["name"],
            low_take=low,
            high_take=high,
            alphas=sorted(set(alphas)),
            controls=controls,
            questions_per_segment=repetitions,
            factor=data["factor"],
            pole=data["pole"],
            attention_checks=data.get("attention_checks", True),
            created_by=user,
        )
        for row in rows:
            SurveySegment.objects.create(campaign=campaign, **row)
        job = submit_job(
            job_type="survey_generate",
            params={"campaign": campaign.pk},
            user=user,
            on_commit=True,
        )
        campaign.job = job
        campaign.save(update_fields=["job"])
    return campaign


def build_questions(campaign: Campaign) -> int:
    """Questions for every segment, alpha, control and repetition, plus attention checks.

    Stored in a shuffled order (seeded like :func:`clip_order`): experts see question ids, and
    ids in creation order would tell each question's alpha, control and which ones are the
    attention checks, from the campaign's public settings.
    """
    controls = CONTROL_ALPHAS[campaign.controls]
    rows: list[Question] = []
    for seg in campaign.segments.all():
        clips = {c.alpha: c for c in seg.clips.all()}
        for alpha in campaign.alphas:
            for control_alpha in controls:
                if alpha == control_alpha:
                    continue  # a clip against itself is the identical-pair check
                for rep in range(campaign.questions_per_segment):
                    rows.append(
                        Question(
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
                    )
        if campaign.attention_checks:
            rows.append(
                Question(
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
            )
            top = max(campaign.alphas)
            # The most extrapolated clip against the low control: the high pole is obvious.
            rows.append(
                Question(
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
            )
    random.Random(_seed("questions", campaign.pk)).shuffle(rows)
    with transaction.atomic():
        campaign.questions.all().delete()
        # Inserted in the shuffled order (ids follow it; whatever order a database gave them
        # in a batch, it could not bring back the alpha order it never saw).
        Question.objects.bulk_create(rows, batch_size=500)
    return len(rows)


def _seed(*parts: Any) -> int:
    """A seed from ``parts`` keyed with the server's secret key.

    Orders, sides and clip ids must be stable (a sitting is resumable) but not computable by an
    expert who reads this code and knows the ids: a plain hash of the ids would be.
    """
    key = settings.SECRET_KEY.encode()
    digest = hmac.new(key, ":".join(map(str, parts)).encode(), hashlib.sha256).hexdigest()
    return int(digest[:12], 16)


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

    question, response, serve, clip, campaign = (
        q(m._meta.db_table) for m in (Question, Response, Serve, Clip, Campaign)
    )
    # The answer path reads the campaign's state under a share lock (PostgreSQL) until its
    # insert commits: close_campaign's FOR UPDATE waits for it, or it waits for the close and
    # then reads "closed". Answers share the lock, so they never wait for one another. SQLite
    # needs none: its IMMEDIATE transactions already run one writer at a time.
    share = " FOR SHARE OF cp" if vendor == "postgresql" else ""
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
        # the same, with the campaign's state read (and share-locked) in the same statement
        "answer": (
            f"SELECT qn.{col(Question, 'factor')}, qn.{col(Question, 'pole')}, "
            f"g.{col(Clip, 'take')}, c.{col(Clip, 'take')}, s.{col(Serve, 'generated_on_left')}, "
            f"cp.{col(Campaign, 'state')} "
            f"FROM {question} qn "
            f"INNER JOIN {campaign} cp "
            f"ON cp.{col(Campaign, 'id')} = qn.{col(Question, 'campaign')} "
            f"INNER JOIN {clip} g ON g.{col(Clip, 'id')} = qn.{col(Question, 'generated')} "
            f"INNER JOIN {clip} c ON c.{col(Clip, 'id')} = qn.{col(Question, 'control')} "
            f"LEFT JOIN {serve} s ON s.{col(Serve, 'question')} = qn.{col(Question, 'id')} "
            f"AND s.{col(Serve, 'expert')} = %s "
            f"WHERE qn.{col(Question, 'id')} = %s AND qn.{col(Question, 'campaign')} = %s{share}"
        ),
    }


def _fetch(name: str, params: list[Any]) -> list[tuple[Any, ...]]:
    with connection.cursor() as cursor:
        cursor.execute(_sql(connection.vendor)[name], params)
        return cursor.fetchall()


def close_campaign(*, campaign: Campaign) -> Campaign:
    """Stop a campaign taking answers (researchers and admins, ``POST .../close/``).

    Its answers and analysis stay as they are. Closing twice keeps the first close time; a
    campaign whose clips are still being generated cannot be closed (409: wait for its job,
    which may fail instead).
    """
    with transaction.atomic():
        campaign = Campaign.objects.select_for_update().get(pk=campaign.pk)
        # A queued generation would set the campaign ready again when it runs (it refuses a
        # closed one, but an expert could be served in between): wait for it too.
        if campaign.state == Campaign.State.GENERATING or generating_job(campaign) is not None:
            raise ServiceError(
                f"campaign {campaign.pk} is still generating its clips: close it once its job "
                "has finished",
                code="conflict",
                status_code=409,
            )
        if campaign.state != Campaign.State.CLOSED:
            campaign.state = Campaign.State.CLOSED
            campaign.closed_at = timezone.now()
            campaign.save(update_fields=["state", "closed_at"])
    return campaign


def _check_answerable(campaign: Campaign) -> None:
    """Refuse (409) to serve or take answers unless the campaign is ready.

    A closed campaign takes no more answers, also from an expert whose page still shows a
    question served before it closed: its results stay as they were when it closed. The
    codes tell such a refusal from "you already answered this question" (``conflict``),
    which a client may treat as saved.
    """
    if campaign.state == Campaign.State.READY:
        return
    if campaign.state == Campaign.State.CLOSED:
        raise closed_error(campaign, "it takes no more answers")
    raise ServiceError(
        f"the campaign is {campaign.state}, not ready",
        code="campaign_not_ready",
        status_code=409,
    )


def next_question(*, campaign: Campaign, expert: Any, ahead: int = 0) -> dict[str, Any] | None:
    """The expert's next unanswered question in their order; recorded as served to them.

    The hot path of a survey sitting: two reads (the campaign's questions with whether this
    expert answered each; the chosen question with its clips and any stored side) and, the
    first time a question is shown, one insert of its side.
    """
    _check_answerable(campaign)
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
    return _shown(qid, left, right, factor, pole, len(answered), len(order))


def _shown(
    qid: int, left: int, right: int, factor: str, pole: str, answered: int, total: int
) -> dict[str, Any]:
    """A question as the player shows it: its two clips in screen order and the prompt."""
    return {
        "id": qid,
        "left": left,
        "right": right,
        "prompt": prompt(factor, pole),
        "factor": factor,
        "pole": pole,
        "answered": answered,
        "total": total,
        "remaining": total - answered,
    }


def preview_question(*, campaign: Campaign, user: Any, position: int = 0) -> dict[str, Any] | None:
    """The question at ``position`` of ``user``'s order, exactly as an expert is shown it, with
    nothing written: no serve, no response (a researcher previewing a campaign).

    The order and sides are the ones :func:`next_question` would give this user (the same
    seeds), so stepping through positions 0, 1, ... walks the sitting an expert would have.
    A closed campaign can still be previewed; one still generating (or failed) cannot.
    Returns ``None`` past the last question.
    """
    if campaign.state not in (Campaign.State.READY, Campaign.State.CLOSED):
        _check_answerable(campaign)
    order = _shuffled([qid for qid, _ in _fetch("order", [user.pk, campaign.pk])], campaign, user)
    if not 0 <= position < len(order):
        return None
    qid = order[position]
    factor, pole, gen, ctl, _stored = _fetch("question", [user.pk, qid, campaign.pk])[0]
    left, right = (gen, ctl) if _side(qid, user) else (ctl, gen)
    shown = _shown(qid, left, right, factor, pole, position, len(order))
    return {**shown, "preview": True, "position": position}


def record_response(*, campaign: Campaign, expert: Any, data: dict[str, Any]) -> Response:
    """Store the expert's answer to a question served to them; exactly one per question.

    One read (the question in this campaign with the side it was served on and the
    campaign's state, share-locked) and one insert, in one transaction: an answer racing
    :func:`close_campaign` is stored before the close (its ``created_at`` precedes
    ``closed_at``) or refused with 409 ``campaign_closed``, never stored after it. The
    database's unique constraint refuses a second answer, also between concurrent posts.
    """
    _check_answerable(campaign)  # the state the request read: refuse early, no transaction
    # Beyond the id column's range no question can match (and SQLite refuses such a number).
    if not 0 < data["question"] < 2**63:
        raise ServiceError("no such question in this campaign", fields={"question": ["unknown"]})
    try:
        with transaction.atomic():
            found = _fetch("answer", [expert.pk, data["question"], campaign.pk])
            if not found:
                raise ServiceError(
                    "no such question in this campaign", fields={"question": ["unknown"]}
                )
            *_, stored_side, state = found[0]
            if state != campaign.state:  # closed (or reopened) since the request read it
                campaign.state = state
                _check_answerable(campaign)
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
