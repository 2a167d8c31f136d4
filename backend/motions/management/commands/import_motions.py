"""``manage.py import_motions DIR [--performer P] [--label K=V ...]``

Imports every BVH, C3D, TRC and AMC file under DIR (recursively; an AMC with the ASF beside
it, ``motions.services.asf_for``: ``01_02.amc`` with ``01.asf``) with a progress bar, skips the
files that cannot be read and ends with a summary: per file, imported, imported with warnings
(which: what was read leniently) or refused (why), then the totals. Exit status 1 when any file
failed, so scripts notice. A file whose bytes a take already holds is skipped and listed with
that take's id (``duplicate_take``; not a failure, so a folder imports again safely), unless
``--allow-duplicate``. ``--performer`` is an id (which must exist) or a name (made if new).

Intensity: ``--intensity`` for every file when given; else a Bandai Namco sidecar whose style
is an intensity level sets it (active -> high, exhausted -> low, normal -> neutral;
``motions.services.STYLE_INTENSITY``), which the summary counts and the take's provenance
records (``intensity_from_style``); every other take is neutral.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

from django.core.management.base import BaseCommand, CommandError
from tqdm import tqdm

from common.errors import ServiceError
from motions import services
from motions.models import Take


class Command(BaseCommand):
    help = (
        "Import BVH, C3D, TRC and ASF/AMC files from a folder (recursively) into the motion "
        "database."
    )

    def add_arguments(self, parser: Any) -> None:
        parser.add_argument("folder", help="folder (or single file) to import")
        parser.add_argument(
            "--performer", help="performer id or name for every imported take (a name is made)"
        )
        parser.add_argument("--session", help="capture session name for every imported take")
        parser.add_argument(
            "--intensity",
            choices=Take.Intensity.values,
            default="",
            help="intensity of every imported take (default: from a Bandai Namco style "
            "where it names one, else neutral)",
        )
        parser.add_argument(
            "--label", action="append", default=[], metavar="K=V", help="free label, repeatable"
        )
        parser.add_argument(
            "--allow-duplicate",
            action="store_true",
            help="import files whose bytes a take already holds (else they are skipped)",
        )
        parser.add_argument("--no-progress", action="store_true", help="no progress bar")

    def handle(self, *args: Any, **opts: Any) -> None:
        root = Path(opts["folder"]).expanduser()
        if not root.exists():
            raise CommandError(f"{root} does not exist")
        labels: dict[str, str] = {}
        for item in opts["label"]:
            key, sep, value = item.partition("=")
            if not sep or not key.strip():
                raise CommandError(f"--label expects K=V, got {item!r}")
            labels[key.strip()] = value.strip()
        files = services.motion_files(root)
        if not files:
            raise CommandError(f"no .bvh, .c3d, .trc or .amc files under {root}")
        try:
            services.find_performer(opts.get("performer"))
        except ServiceError as exc:
            raise CommandError(str(exc)) from exc
        failed: list[tuple[Path, str]] = []
        duplicates: list[tuple[Path, services.DuplicateTake]] = []
        imported = 0
        outcomes: list[str] = []  # one line per file, in the order they were read
        from_style: Counter[tuple[str, str]] = Counter()  # (style, intensity) -> takes
        bar = tqdm(files, unit="file", disable=opts["no_progress"], file=self.stderr)
        for path in bar:
            bar.set_postfix_str(path.name[-40:])
            meta = services.TakeMeta(
                performer=opts.get("performer"),
                session=opts.get("session"),
                intensity=opts["intensity"],
                labels=dict(labels),
            )
            try:
                take = services.import_motion_path(
                    path=path, meta=meta, allow_duplicate=opts["allow_duplicate"]
                )
            except services.DuplicateTake as exc:
                duplicates.append((path, exc))
                outcomes.append(f"  duplicate   {path}: same bytes as take {exc.take_id}")
                continue
            except (ServiceError, OSError) as exc:
                failed.append((path, str(exc)))
                outcomes.append(f"  refused     {path}: {exc}")
                continue
            imported += 1
            warned = take.provenance.get("import_warnings") or []
            if warned:
                outcomes.append(f"  warnings    {path} (take {take.pk}): {'; '.join(warned)}")
            else:
                outcomes.append(f"  imported    {path} (take {take.pk})")
            noted = take.provenance.get("intensity_from_style")
            if noted:
                from_style[(noted["style"], noted["intensity"])] += 1
        bar.close()
        self.stdout.write("Per file (imported; warnings: imported with warnings; refused: why):")
        for line in outcomes:
            self.stdout.write(line)
        with_warnings = sum(1 for line in outcomes if line.startswith("  warnings"))
        self.stdout.write(
            f"Imported {imported} of {len(files)} file(s) from {root}"
            + (f", {with_warnings} with warnings." if with_warnings else ".")
        )
        if from_style:
            counts = ", ".join(
                f"{n} {style} -> {level}" for (style, level), n in sorted(from_style.items())
            )
            self.stdout.write(
                f"Intensity set from the Bandai Namco style for {sum(from_style.values())} "
                f"take(s): {counts} (other styles: neutral; --intensity overrides)."
            )
        if duplicates:
            self.stdout.write(
                f"Skipped {len(duplicates)} duplicate(s) (duplicate_take; --allow-duplicate "
                "imports them):"
            )
            for path, dup in duplicates:
                self.stdout.write(f"  {path}: same bytes as take {dup.take_id}")
        if failed:
            self.stdout.write(
                self.style.WARNING(f"{len(failed)} file(s) failed (refused above, with why).")
            )
            raise SystemExit(1)
