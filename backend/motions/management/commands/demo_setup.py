"""Prepare the demo database: roles, an admin account, and demo takes.

Idempotent: a second run reuses what the first built. The admin password is random and printed
once (or taken from DJANGO_SUPERUSER_PASSWORD); it is never stored anywhere but the hash.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path
from typing import Any

from django.contrib.auth import get_user_model
from django.contrib.auth.models import Group
from django.core.management.base import BaseCommand

from laban import services as laban_services
from learning import services as job_services
from motionlab import synthetic
from motionlab.laban import effort as le
from motions import services
from motions.models import Take


class Command(BaseCommand):
    help = "Create the demo admin and demo takes (synthetic, or real files from MOTION_DATA_DIR)."

    def handle(self, *args: Any, **opts: Any) -> None:
        self._admin()
        data_dir = os.environ.get("MOTION_DATA_DIR", "")
        if Take.objects.exists():
            self.stdout.write(
                f"Demo database already has {Take.objects.count()} take(s); reusing it."
            )
            inferred = services.backfill_bvh_units()
            if inferred:
                self.stdout.write(f"Gave {inferred} BVH take(s) the length unit of their size.")
            fixed = services.backfill_generated_units()
            if fixed:
                self.stdout.write(f"Gave {fixed} generated take(s) their sources' length unit.")
            return
        self._synthetic()
        if data_dir and Path(data_dir).is_dir():
            report = services.import_folder(root=Path(data_dir), meta=services.TakeMeta())
            self.stdout.write(
                f"Imported {report['imported']} of {report['files']} file(s) from {data_dir}"
                f" ({len(report['failed'])} failed)."
            )

    def _admin(self) -> None:
        User = get_user_model()
        username = os.environ.get("DJANGO_SUPERUSER_USERNAME") or "admin"
        password = os.environ.get("DJANGO_SUPERUSER_PASSWORD")
        user = User.objects.filter(username=username).first()
        if user is not None and not password:
            self.stdout.write(f"Admin account '{username}' exists; its password is unchanged.")
            return
        shown = password or secrets.token_urlsafe(12)
        if user is None:
            user = User.objects.create_superuser(username=username, email="", password=shown)
        else:
            user.set_password(shown)
            user.save()
        user.groups.add(Group.objects.get(name="admin"))
        if password:
            self.stdout.write(f"Admin account '{username}' uses DJANGO_SUPERUSER_PASSWORD.")
        else:
            self.stdout.write(
                self.style.SUCCESS(
                    f"Admin account created. Username: {username}  Password: {shown}\n"
                    "  (shown once; set DJANGO_SUPERUSER_PASSWORD to choose your own)"
                )
            )

    def _synthetic(self) -> None:
        n = 0
        for i, name in enumerate(synthetic.PHRASES):
            for level, value in (("low", 0.5), ("high", 1.5)):
                motion = synthetic.phrase(name, intensity=value, seed=i * 2 + (level == "high"))
                services.create_take_from_motion(
                    motion=motion,
                    meta=services.TakeMeta(
                        name=f"synthetic {name} ({level})",
                        performer="Synthetic figure",
                        content=name,
                        style=level,
                        intensity=level,
                        labels={"synthetic": "true"},
                    ),
                    source=Take.Source.SYNTHETIC,
                    provenance={
                        "units": "cm",
                        "generator": "motionlab.synthetic.phrase",
                        "phrase": name,
                        "intensity": value,
                    },
                )
                n += 1
        self.stdout.write(f"Created {n} synthetic demo takes (labelled synthetic).")
        self._spine()
        self._effort()

    def _spine(self) -> None:
        """A rig with a deforming five-joint spine, and a job that makes its deformable take.

        The job runs on the demo's worker once it starts, so the spine view (/spine/<take>/)
        has a take with stored spine data to show right away.
        """
        take = services.create_take_from_motion(
            motion=synthetic.spine_rig(seconds=6.0, fps=60.0, seed=0, style=1.2),
            meta=services.TakeMeta(
                name="synthetic spine rig (CMU joint names)",
                performer="Synthetic figure",
                content="spine",
                labels={"synthetic": "true"},
            ),
            source=Take.Source.SYNTHETIC,
            provenance={"units": "cm", "generator": "motionlab.synthetic.spine_rig"},
        )
        owner = get_user_model().objects.filter(is_superuser=True).order_by("pk").first()
        try:
            job = job_services.submit_job(
                job_type="spine_exaggerate", params={"take": take.pk, "c": 1.0}, user=owner
            )
        except Exception as exc:  # the demo still works without it; say why
            self.stdout.write(f"Could not queue the spine demo job: {exc}")
            return
        self.stdout.write(
            f"Queued job {job.pk} (spine_exaggerate on take {take.pk}); its deformable take "
            "appears in /takes/ and opens in /spine/<take>/."
        )

    #: The demo's Effort takes: SYNTHETIC phrases whose Space, Weight, Time and Flow the
    #: generator sets (``motionlab.laban.effort.synthetic_effort_takes``).
    EFFORT_TAKES = 12

    def _effort(self) -> None:
        """SYNTHETIC Effort takes, annotated by a documented rule, and the jobs that make an
        Effort model, a machine suggestion and one edited family from them.

        The rule: each take gets one whole-body annotation over the frames the generator
        defines, holding the generator's own four factor values, by the user
        ``synthetic-annotator`` (who cannot log in) and marked synthetic in its comment. These
        are not expert data; they show the knobs working after ``make demo``.
        """
        motions, targets, _, params = le.synthetic_effort_takes(
            self.EFFORT_TAKES, seconds=4.0, seed=11
        )
        User = get_user_model()
        annotator, made = User.objects.get_or_create(username="synthetic-annotator")
        if made:
            annotator.set_unusable_password()
            annotator.save()
        annotator.groups.add(Group.objects.get(name="laban_expert"))
        takes = []
        for i, (motion, target, p) in enumerate(zip(motions, targets, params, strict=True)):
            take = services.create_take_from_motion(
                motion=motion,
                meta=services.TakeMeta(
                    name=f"synthetic effort {p['phrase']} {i + 1}",
                    performer="Synthetic figure",
                    content=p["phrase"],
                    style="synthetic effort",
                    labels={"synthetic": "true", "effort": "generator"},
                ),
                source=Take.Source.SYNTHETIC,
                provenance={
                    "units": "cm",
                    "generator": "motionlab.laban.effort.synthetic_effort_takes",
                    "effort": {k: v for k, v in p.items() if k in le.FACTORS},
                },
            )
            rated = [t for t in range(len(target)) if all(x == x for x in target[t])]
            laban_services.create_annotation(
                annotator=annotator,
                take=take,
                data={
                    "start_frame": rated[0],
                    "end_frame": rated[-1] + 1,
                    **{f: max(-1.0, min(1.0, float(target[rated[0]][k])))
                       for k, f in enumerate(le.FACTORS)},
                    "comment": "SYNTHETIC: the generator's own factor values (demo rule)",
                },
            )  # fmt: skip
            takes.append(take)
        owner = get_user_model().objects.filter(is_superuser=True).order_by("pk").first()
        jobs: list[tuple[str, dict[str, Any]]] = [
            ("effort_train", {"takes": [t.pk for t in takes]}),
            ("effort_predict", {"take": takes[0].pk}),
            ("effort_edit", {"take": takes[0].pk, "family": {"factor": "time", "values": [-1, 1]}}),
        ]
        queued = []
        for job_type, job_params in jobs:
            try:
                queued.append(
                    job_services.submit_job(job_type=job_type, params=job_params, user=owner)
                )
            except Exception as exc:  # the demo still works without them; say why
                self.stdout.write(f"Could not queue the {job_type} demo job: {exc}")
                return
        self.stdout.write(
            f"Created {len(takes)} synthetic Effort takes with synthetic annotations; queued "
            + ", ".join(f"{j.type} (job {j.pk})" for j in queued)
            + f". The knobs are on /viewer/?takes={takes[0].pk}."
        )
