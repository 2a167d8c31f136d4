"""``manage.py import_motions DIR [--performer P] [--label K=V ...]``

Imports every BVH and C3D file under DIR (recursively) with a progress bar, skips the files
that cannot be read and ends with a summary of what failed and why. Exit status 1 when any file
failed, so scripts notice.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from django.core.management.base import BaseCommand, CommandError
from tqdm import tqdm

from common.errors import ServiceError
from motions import services
from motions.models import Take


class Command(BaseCommand):
    help = "Import BVH and C3D files from a folder (recursively) into the motion database."

    def add_arguments(self, parser: Any) -> None:
        parser.add_argument("folder", help="folder (or single file) to import")
        parser.add_argument("--performer", help="performer name for every imported take")
        parser.add_argument("--session", help="capture session name for every imported take")
        parser.add_argument(
            "--intensity", choices=Take.Intensity.values, default=Take.Intensity.NEUTRAL
        )
        parser.add_argument(
            "--label", action="append", default=[], metavar="K=V", help="free label, repeatable"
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
            raise CommandError(f"no .bvh or .c3d files under {root}")
        failed: list[tuple[Path, str]] = []
        imported = 0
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
                services.import_motion_path(path=path, meta=meta)
            except (ServiceError, OSError) as exc:
                failed.append((path, str(exc)))
                continue
            imported += 1
        bar.close()
        self.stdout.write(f"Imported {imported} of {len(files)} file(s) from {root}.")
        if failed:
            self.stdout.write(self.style.WARNING(f"{len(failed)} file(s) failed:"))
            for path, reason in failed:
                self.stdout.write(f"  {path}: {reason}")
            raise SystemExit(1)
