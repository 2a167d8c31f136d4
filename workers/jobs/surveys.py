"""The survey generation job: DTW-aligned clips per segment and alpha, then the questions."""

from __future__ import annotations

from typing import Any

from django.db import transaction

from learning.models import Job
from motionlab.kinematics import Motion
from motions import services as motion_services
from motions.models import Take
from surveys import services as survey_services
from surveys.models import Campaign, Clip

from .context import JobContext


def _slice(motion: Motion, start: int, end: int) -> Motion:
    return Motion(
        skeleton=motion.skeleton,
        frame_time=motion.frame_time,
        rotations=motion.rotations[start:end],
        translations=motion.translations[start:end],
    )


def handle_survey_generate(job: Job, ctx: JobContext) -> dict[str, Any]:
    from motionlab.laban import interpolation

    campaign = Campaign.objects.select_related("low_take", "high_take").get(
        pk=job.params["campaign"]
    )
    try:
        low = motion_services.load_motion(campaign.low_take)
        high = motion_services.load_motion(campaign.high_take)
        alphas = sorted(set(campaign.alphas) | {0.0, 1.0})
        segments = list(campaign.segments.all())
        clip_ids = []
        generated = []
        for i, seg in enumerate(segments):
            ctx.progress(0.05 + 0.75 * i / len(segments), f"segment {seg.name}: aligning")
            lo = _slice(low, seg.low_start, seg.low_end)
            hi = _slice(high, seg.high_start, seg.high_end)
            # "aligned" timing: every clip on the common DTW axis, so pairs play in step.
            generated.append((seg, interpolation.interpolate(lo, hi, alphas, timing="aligned")))
        ctx.progress(0.85, "storing clips and questions")
        # All clips and questions in one transaction: a killed worker leaves no partial survey.
        with transaction.atomic():
            for seg, motions in generated:
                seg.clips.all().delete()
                for alpha, motion in zip(alphas, motions, strict=True):
                    take = motion_services.create_take_from_motion(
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
                            "timing": "aligned",
                            "low_range": [seg.low_start, seg.low_end],
                            "high_range": [seg.high_start, seg.high_end],
                            **motion_services.inherited_units(
                                [campaign.low_take, campaign.high_take]
                            ),
                        },
                        source_takes=[campaign.low_take, campaign.high_take],
                        source_job=job,
                        created_by=job.created_by,
                    )
                    clip_ids.append(Clip.objects.create(segment=seg, alpha=alpha, take=take).pk)
            n = survey_services.build_questions(campaign)
    except BaseException:
        Campaign.objects.filter(pk=campaign.pk).update(state=Campaign.State.FAILED)
        raise
    Campaign.objects.filter(pk=campaign.pk).update(state=Campaign.State.READY)
    return {
        "campaign": campaign.pk,
        "clips": len(clip_ids),
        "questions": n,
        "takes": [c.take_id for c in Clip.objects.filter(pk__in=clip_ids)],
    }


HANDLERS = {"survey_generate": handle_survey_generate}
