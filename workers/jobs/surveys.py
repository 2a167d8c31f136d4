"""The survey generation job: DTW-aligned clips per segment and alpha, then the questions."""

from __future__ import annotations

from typing import Any

from django.db import transaction

from learning.models import Job
from motionlab.kinematics import Motion
from motionlab.laban import interpolation
from motions import services as motion_services
from motions.models import Take
from surveys import services as survey_services
from surveys.models import Campaign, Clip, SurveySegment

from .context import JobContext


def _slice(motion: Motion, start: int, end: int) -> Motion:
    return Motion(
        skeleton=motion.skeleton,
        frame_time=motion.frame_time,
        rotations=motion.rotations[start:end],
        translations=motion.translations[start:end],
    )


def handle_survey_generate(job: Job, ctx: JobContext) -> dict[str, Any]:
    """Generate (or, before any expert saw it, regenerate) a campaign's clips and questions.

    A campaign already served to experts is refused and left as it is: regenerating would
    delete their answers (``surveys.services.check_regenerable``, also checked on submit).
    The clip takes are stored one by one (each take its own short transaction, as every job's
    outputs); only the swap to the new clips and questions is one transaction, so SQLite's
    write lock is held for that alone. If the job fails or is cancelled before the swap, the
    job runner discards the takes it stored (``learning.services.discard_outputs``).
    """
    campaign = Campaign.objects.select_related("low_take", "high_take").get(
        pk=job.params["campaign"]
    )
    survey_services.check_regenerable(campaign, job=job)
    # No expert is served from a campaign while its clips are being replaced. Not a campaign
    # closed since it was read: generating would open it again.
    if not (
        Campaign.objects.filter(pk=campaign.pk)
        .exclude(state=Campaign.State.CLOSED)
        .update(state=Campaign.State.GENERATING)
    ):
        raise survey_services.closed_error(campaign, "its clips cannot be generated again")
    try:
        units = motion_services.inherited_units([campaign.low_take, campaign.high_take])
        segments = list(campaign.segments.all())
        clips: list[Clip] = []
        if campaign.effort_jobs.exists():
            clips = _effort_clips(job, campaign, segments[0], units, ctx)
            segments = []  # an Effort campaign's one segment is the whole take, done above
        else:
            low = motion_services.load_motion(campaign.low_take)
            high = motion_services.load_motion(campaign.high_take)
            alphas = sorted(set(campaign.alphas) | {0.0, 1.0})
        for i, seg in enumerate(segments):
            ctx.progress(0.05 + 0.8 * i / len(segments), f"segment {seg.name}: aligning")
            lo = _slice(low, seg.low_start, seg.low_end)
            hi = _slice(high, seg.high_start, seg.high_end)
            # "aligned" timing: every clip on the common DTW axis, so pairs play in step; feet
            # planted, so an extrapolated clip does not float or slide beside its control
            # (the controls, alpha 0 and 1, are the warped inputs untouched).
            motions = interpolation.interpolate(lo, hi, alphas, timing="aligned", feet="contact")
            by_alpha = dict(zip(alphas, motions, strict=True))
            ctx.progress(0.05 + 0.8 * (i + 0.5) / len(segments), f"segment {seg.name}: storing")
            # Stored in a shuffled order, so the takes' ids (which experts see) do not follow
            # alpha (seeded per campaign and segment, see surveys.services.clip_order).
            for alpha in survey_services.clip_order(campaign, seg, alphas):
                take = _store_clip(job, campaign, seg, alpha, by_alpha[alpha], units)
                clips.append(Clip(segment=seg, alpha=alpha, take=take))
        ctx.progress(0.9, "storing questions")
        with transaction.atomic():
            # Again inside the transaction: an expert may have been served in the meantime.
            survey_services.check_regenerable(campaign, job=job)
            survey_services.discard_clips(campaign)
            Clip.objects.bulk_create(clips)
            n = survey_services.build_questions(campaign)
    except BaseException:
        # Nothing of the swap was kept: a campaign that had questions still has all of them.
        survives = campaign.questions.exists()
        Campaign.objects.filter(pk=campaign.pk).update(
            state=Campaign.State.READY if survives else Campaign.State.FAILED
        )
        raise
    Campaign.objects.filter(pk=campaign.pk).update(state=Campaign.State.READY, job=job)
    ordered = Clip.objects.filter(segment__campaign=campaign).order_by("segment__order", "alpha")
    return {
        "campaign": campaign.pk,
        "clips": len(clips),
        "questions": n,
        # in segment and alpha order, for researchers (experts cannot read survey jobs)
        "takes": list(ordered.values_list("take_id", flat=True)),
    }


def _effort_clips(
    job: Job, campaign: Campaign, seg: SurveySegment, units: dict[str, str], ctx: JobContext
) -> list[Clip]:
    """An Effort campaign's clips: a blind copy of each edit at its knob value, and of the
    unedited take at 0 (the control), stored in a shuffled order like every campaign's."""
    takes = survey_services.effort_clip_takes(campaign)
    clips = []
    for i, value in enumerate(survey_services.clip_order(campaign, seg, sorted(takes))):
        ctx.progress(0.05 + 0.8 * i / len(takes), f"storing the clip at {value:+g}")
        motion = motion_services.load_motion(Take.objects.get(pk=takes[value]))
        clip = _store_clip(job, campaign, seg, value, motion, units, effort_take=takes[value])
        clips.append(Clip(segment=seg, alpha=value, take=clip))
    return clips


def _store_clip(
    job: Job,
    campaign: Campaign,
    seg: SurveySegment,
    alpha: float,
    motion: Motion,
    units: dict[str, str],
    effort_take: int | None = None,
) -> Take:
    return motion_services.create_take_from_motion(
        motion=motion,
        meta=motion_services.TakeMeta(
            name=f"{campaign.name} · {seg.name} · α={alpha:g}",
            content=campaign.low_take.content,
            labels={"survey": str(campaign.pk)},
        ),
        source=Take.Source.GENERATED,
        provenance={
            "job": job.pk,
            "type": "survey_generate",
            "campaign": campaign.pk,
            "segment": seg.name,
            "alpha": alpha,
            **(
                {"effort_take": effort_take, "factor": campaign.factor}
                if effort_take is not None
                else {
                    "timing": "aligned",
                    "feet": "contact",
                    "low_range": [seg.low_start, seg.low_end],
                    "high_range": [seg.high_start, seg.high_end],
                }
            ),
            **units,
        },
        source_takes=[campaign.low_take, campaign.high_take],
        source_job=job,
        created_by=job.created_by,
    )


HANDLERS = {"survey_generate": handle_survey_generate}
