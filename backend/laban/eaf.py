"""ELAN interchange: a take's Effort annotations as an EAF 3.0 document and back.

The file is written and read with pympi-ling (``pympi.Elan``), never as hand-made XML. Layout
(the README's "ELAN interchange" section says the same for users):

* one **span tier** per annotator and body region, ``TIER_ID`` ``<region>@<annotator>`` with
  ELAN's ``ANNOTATOR`` attribute set to the annotator (and ``PARTICIPANT`` to the performer);
  an annotator's overlapping spans in one region go to ``<region>@<annotator> 2``, ``3``, ...,
  since ELAN keeps one annotation at a time per tier. Its annotations are the spans, their
  value a readable summary (``Direct 0.35, Light 0.2``) that the import ignores;
* under each span tier, **child tiers** (``Symbolic_Association``: one value per span) named
  ``<span tier> <field>`` for ``space``, ``weight``, ``time``, ``flow`` (the signed value,
  ``+0.35``; the linguistic types ``ems-<factor>`` carry a controlled vocabulary of the
  annotation form's grid, -1 to +1 in steps of 0.05, each entry described by its pole), and
  ``state_drive`` (controlled vocabulary of the 10 states and drives), ``confidence`` and
  ``comment`` where the annotation has them;
* times in milliseconds: frame ``f`` is at ``round(f * 1000 / fps)`` ms, and a time reads back
  as ``round(ms * fps / 1000)``, so every frame survives the round trip up to 1000 fps;
* the take's reference video, when it has one, as the ``MEDIA_DESCRIPTOR`` (its URL on this
  server, ``TIME_ORIGIN`` its offset), and the take as ``PROPERTY`` elements.

Reading maps tiers the same way: a top-level tier's body region comes from its name (the part
before ``@``: a region key such as ``right_arm`` or its label, any case, spaces or
underscores; a trailing lane number ignored), its annotator from ``ANNOTATOR`` or else the
part after ``@``; each child tier's field from its linguistic type (``ems-<field>``) or the
last word of its name. Whatever cannot be mapped is a ServiceError naming the tier.
"""

from __future__ import annotations

import os
import re
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from pympi import Elan

from common.errors import PayloadTooLarge, ServiceError
from motions.models import Take

from . import services
from .models import FACTORS, POLES, BodyRegion, EffortAnnotation, StateDrive

EAF_VERSION = "3.0"
EAF_SCHEMA = "http://www.mpi.nl/tools/elan/EAFv3.0.xsd"
LANG = "eng"
#: The annotation form's grid: the Effort controlled vocabularies hold these values.
GRID = tuple(round(-1 + 0.05 * k, 2) for k in range(41))
#: The child tiers' fields, in the order they are written.
CHILD_FIELDS = (*FACTORS, "state_drive", "confidence", "comment")
#: Upload limit for an EAF file (a corpus file of thousands of annotations is a few MB).
MAX_EAF_BYTES = 20 * 1024 * 1024


def frame_ms(frame: int, fps: float) -> int:
    return round(frame * 1000 / fps)


def ms_frame(ms: int, fps: float) -> int:
    return round(ms * fps / 1000)


def grid_value(v: float) -> str:
    """The text of a factor value: ``+0.35`` (a CV entry) on the grid, else the exact number."""
    on_grid = abs(round(v * 20) - v * 20) < 1e-9
    if on_grid:
        r = round(v, 2)
        return "0.00" if r == 0 else f"{r:+.2f}"
    return repr(float(v))


def pole_text(factor: str, v: float) -> str:
    if v == 0:
        return "not exhibited"
    low, high = POLES[factor]
    return f"{(high if v > 0 else low).capitalize()} {abs(v):g}"


def span_summary(a: EffortAnnotation) -> str:
    parts = [pole_text(f, getattr(a, f)) for f in FACTORS if getattr(a, f) != 0]
    return ", ".join(parts) or "no Effort marked"


def _cv_id(field: str) -> str:
    return f"ems-{field.replace('_', '-')}"


def _vocabularies(eaf: Any) -> None:
    eaf.add_language(LANG, "http://cdb.iso.org/lg/CDB-00130975-001", "English (eng)")
    for factor in FACTORS:
        cv = _cv_id(factor)
        eaf.add_controlled_vocabulary(cv)
        low, high = POLES[factor]
        eaf.add_cv_description(cv, LANG, f"Effort {factor}: -1 {low} .. +1 {high}, 0 not exhibited")
        for k, v in enumerate(GRID):
            eaf.add_cv_entry(cv, f"{cv}-{k}", [(grid_value(v), LANG, pole_text(factor, v))])
    cv = _cv_id("state_drive")
    eaf.add_controlled_vocabulary(cv)
    eaf.add_cv_description(cv, LANG, "Laban states (two factors) and drives (three factors)")
    for value, label in StateDrive.choices:
        eaf.add_cv_entry(cv, f"{cv}-{value}", [(value, LANG, str(label))])
    eaf.add_linguistic_type("ems-span")
    for field in CHILD_FIELDS:
        params = {
            "LINGUISTIC_TYPE_ID": _cv_id(field),
            "TIME_ALIGNABLE": "false",
            "GRAPHIC_REFERENCES": "false",
            "CONSTRAINTS": "Symbolic_Association",
        }
        if field in (*FACTORS, "state_drive"):
            params["CONTROLLED_VOCABULARY_REF"] = _cv_id(field)
        eaf.add_linguistic_type(_cv_id(field), param_dict=params)


def _lanes(items: list[EffortAnnotation]) -> dict[int, int]:
    """Greedy packing: annotation id -> lane, so no tier holds two overlapping spans."""
    ends: list[int] = []
    lanes: dict[int, int] = {}
    for a in sorted(items, key=lambda x: (x.start_frame, x.end_frame, x.pk)):
        lane = next((i for i, end in enumerate(ends) if end <= a.start_frame), len(ends))
        if lane == len(ends):
            ends.append(0)
        ends[lane] = a.end_frame
        lanes[a.pk] = lane
    return lanes


@dataclass(frozen=True)
class Media:
    """The take's reference video as the EAF links it."""

    url: str
    mime_type: str
    relative_url: str = ""
    time_origin_ms: int = 0


def export_eaf(
    *, take: Take, annotations: Iterable[EffortAnnotation], media: Media | None = None
) -> bytes:
    """The EAF 3.0 document of ``annotations`` (all on ``take``), UTF-8 XML bytes."""
    fps = float(take.fps)
    eaf = Elan.Eaf(author="Expressive Motion Studio")
    eaf.adocument.update(
        {"VERSION": EAF_VERSION, "FORMAT": EAF_VERSION, "xsi:noNamespaceSchemaLocation": EAF_SCHEMA}
    )
    eaf.remove_tier("default")
    eaf.remove_linguistic_type("default-lt")
    eaf.header["TIME_UNITS"] = "milliseconds"
    if media is not None:
        eaf.add_linked_file(
            media.url,
            relpath=media.relative_url or None,
            mimetype=media.mime_type,
            time_origin=media.time_origin_ms or None,
        )
    eaf.properties = [
        ("lastUsedAnnotation", 0),
        ("ems:take", take.pk),
        ("ems:take_name", take.name),
        ("ems:fps", fps),
        ("ems:frame_count", take.frame_count),
    ]
    _vocabularies(eaf)
    performer = take.performer.name if take.performer is not None else None
    groups: dict[tuple[str, str], list[EffortAnnotation]] = {}
    for a in annotations:
        groups.setdefault((a.annotator.username, a.body_region), []).append(a)
    regions = list(BodyRegion.values)
    for (who, region), items in sorted(
        groups.items(), key=lambda g: (g[0][0], regions.index(g[0][1]))
    ):
        lanes = _lanes(items)
        for a in sorted(items, key=lambda x: (x.start_frame, x.pk)):
            tier = f"{region}@{who}" + (f" {lanes[a.pk] + 1}" if lanes[a.pk] else "")
            if tier not in eaf.tiers:
                eaf.add_tier(tier, ling="ems-span", part=performer, ann=who)
                for field in CHILD_FIELDS:
                    eaf.add_tier(f"{tier} {field}", ling=_cv_id(field), parent=tier, ann=who)
            start, end = frame_ms(a.start_frame, fps), frame_ms(a.end_frame, fps)
            eaf.add_annotation(tier, start, end, span_summary(a))
            # Past the middle (rounded up): inside this span and after the previous one's end,
            # so pympi refers to this annotation even when spans touch at 1 ms apart.
            at = (start + end + 1) // 2
            for factor in FACTORS:
                eaf.add_ref_annotation(f"{tier} {factor}", tier, at, grid_value(getattr(a, factor)))
            if a.state_drive:
                eaf.add_ref_annotation(f"{tier} state_drive", tier, at, a.state_drive)
            if a.confidence is not None:
                eaf.add_ref_annotation(f"{tier} confidence", tier, at, repr(float(a.confidence)))
            if a.comment:
                eaf.add_ref_annotation(f"{tier} comment", tier, at, a.comment)
    # ELAN numbers the annotations it adds from here on.
    eaf.properties[0] = ("lastUsedAnnotation", eaf.maxaid)
    text = Elan.to_string(eaf, pretty=True)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n' + text).encode("utf-8")


# ---- reading -----------------------------------------------------------------------------------


def _squash(text: str) -> str:
    return re.sub(r"[\s_\-]+", "", text).lower()


_REGIONS = {_squash(v): v for v in BodyRegion.values} | {
    _squash(str(label)): v for v, label in BodyRegion.choices
}
_FIELDS = {_squash(f): f for f in CHILD_FIELDS} | {
    "statedrive": "state_drive",
    "state": "state_drive",
}


def _tier_region(tier_id: str) -> str | None:
    head = tier_id.split("@", 1)[0]
    head = re.sub(r"\s+\d+$", "", head.strip())  # a lane number: "right_arm@ann 2"
    return _REGIONS.get(_squash(head))


def _tier_annotator(tier_id: str, attrs: dict[str, str]) -> str:
    if attrs.get("ANNOTATOR", "").strip():
        return attrs["ANNOTATOR"].strip()
    if "@" in tier_id:
        return re.sub(r"\s+\d+$", "", tier_id.split("@", 1)[1].strip())
    return ""


def _child_field(eaf: Any, tier_id: str, attrs: dict[str, str]) -> str | None:
    ling = attrs.get("LINGUISTIC_TYPE_REF", "")
    if ling.startswith("ems-"):
        field = _FIELDS.get(_squash(ling[4:]))
        if field:
            return field
    words = re.split(r"[\s:/]+", tier_id.strip())
    return _FIELDS.get(_squash(words[-1])) if words else None


def _read(data: bytes) -> Any:
    """pympi's Eaf of the bytes, or a 400 saying the file is no EAF."""
    # EAF declares no DTD; a file that does is refused before any XML parser sees its
    # entities (entity expansion, external entities), whatever the installed expat allows.
    if re.search(rb"<!(DOCTYPE|ENTITY)", data):
        raise ServiceError(
            "not an ELAN annotation file: EAF documents have no DOCTYPE or ENTITY declarations",
            fields={"file": ["DOCTYPE and ENTITY declarations are not accepted"]},
        )
    fd, path = tempfile.mkstemp(suffix=".eaf")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        return Elan.Eaf(path, suppress_version_warning=True)
    except Exception as exc:  # pympi raises bare Exception, KeyError, ValueError... for bad files
        raise ServiceError(
            f"not an ELAN annotation file (EAF XML): {exc}",
            fields={"file": ["not an EAF document"]},
        ) from exc
    finally:
        os.unlink(path)


def _unmatched(tier: str, annotation: str, why: str) -> ServiceError:
    """A child value that belongs to no span would be lost (the factor read as not shown)."""
    return ServiceError(
        f"tier {tier!r}: annotation {annotation} {why}; nothing was imported",
        fields={"tiers": [tier]},
    )


def _seconds(ms: int) -> str:
    return f"{ms / 1000:.3f} s"


def parse_eaf(data: bytes, *, take: Take) -> tuple[list[dict[str, Any]], list[str]]:
    """Annotation rows for ``services.import_annotations`` from an EAF file, and each row's
    tier (for messages). Rows are numbered tier by tier, in time order within a tier."""
    if len(data) > MAX_EAF_BYTES:
        raise PayloadTooLarge(
            f"the EAF file is {len(data)} bytes; the limit is {MAX_EAF_BYTES} bytes"
        )
    eaf = _read(data)
    units = eaf.header.get("TIME_UNITS", "milliseconds")
    if units != "milliseconds":
        raise ServiceError(
            f"the EAF file counts time in {units!r}; only milliseconds can be mapped to frames",
            fields={"file": ["TIME_UNITS must be milliseconds"]},
        )
    fps = float(take.fps)
    order = sorted(eaf.tiers, key=lambda t: eaf.tiers[t][3])
    attrs = {t: eaf.tiers[t][2] for t in order}
    # A tier without annotations carries nothing (ELAN's new documents hold an empty
    # "default" tier): it is left out, with its children, whatever its name.
    empty = {t for t in order if not eaf.tiers[t][0] and not eaf.tiers[t][1]}
    order = [t for t in order if t not in empty and attrs[t].get("PARENT_REF") not in empty]
    tops = [t for t in order if not attrs[t].get("PARENT_REF")]
    children: dict[str, list[tuple[str, str]]] = {t: [] for t in tops}
    problems: list[str] = []
    for t in order:
        parent = attrs[t].get("PARENT_REF")
        if not parent:
            if _tier_region(t) is None:
                problems.append(
                    f"tier {t!r}: its name names no body region (name it <region>@<annotator>, "
                    f"the region one of {', '.join(BodyRegion.values)})"
                )
            continue
        field = _child_field(eaf, t, attrs[t])
        if parent not in children:
            problems.append(f"tier {t!r}: its parent tier {parent!r} is not a span tier")
        elif field is None:
            problems.append(
                f"tier {t!r}: no annotation field in its name or linguistic type (one of "
                f"{', '.join(CHILD_FIELDS)})"
            )
        else:
            children[parent].append((t, field))
    if problems:
        raise ServiceError(
            "the EAF file has tiers that cannot be mapped to annotations; nothing was imported: "
            + "; ".join(problems),
            fields={"tiers": problems},
        )
    rows: list[dict[str, Any]] = []
    names: list[str] = []
    for tier in tops:
        spans = []
        for aid, (ts1, ts2, _value, _svg) in eaf.tiers[tier][0].items():
            start, end = eaf.timeslots.get(ts1), eaf.timeslots.get(ts2)
            if start is None or end is None:
                raise ServiceError(
                    f"tier {tier!r}: annotation {aid} has an unaligned time slot; align it in "
                    "ELAN first; nothing was imported",
                    fields={"tiers": [tier]},
                )
            spans.append((int(start), int(end), aid))
        spans.sort()
        values: dict[str, dict[str, str]] = {aid: {} for _, _, aid in spans}
        for child, field in children[tier]:
            for cid, (ref, value, _prev, _svg) in eaf.tiers[child][1].items():
                if ref not in values:
                    raise _unmatched(child, cid, f"refers to {ref}, which is not on {tier!r}")
                values[ref][field] = value or ""
            for cid, (ts1, ts2, value, _svg) in eaf.tiers[child][0].items():
                # A time-aligned child (Included_In) belongs to the parent span that holds it.
                c0, c1 = eaf.timeslots.get(ts1), eaf.timeslots.get(ts2)
                holder = next(
                    (
                        aid
                        for s0, s1, aid in spans
                        if c0 is not None and c1 is not None and s0 <= int(c0) and int(c1) <= s1
                    ),
                    None,
                )
                if holder is None:
                    raise _unmatched(child, cid, "lies inside no annotation of its parent tier")
                values[holder][field] = value or ""
        region = _tier_region(tier)
        who = _tier_annotator(tier, attrs[tier])
        for k, (start, end, aid) in enumerate(spans, start=1):
            where = f"tier {tier!r}, annotation {k} ({_seconds(start)}–{_seconds(end)})"
            first, last = ms_frame(start, fps), ms_frame(end, fps)
            if last <= first:
                raise ServiceError(
                    f"{where}: spans less than one frame at {fps:g} fps; nothing was imported",
                    fields={"row": [len(rows) + 1], "tiers": [tier]},
                )
            given = {
                "take": take.pk,
                "annotator": who,
                "start_frame": first,
                "end_frame": last,
                "body_region": region,
                **{f: v.strip() for f, v in values[aid].items() if f != "comment"},
                "comment": values[aid].get("comment", ""),
            }
            rows.append(services.validated_row(given, number=len(rows) + 1, where=where))
            names.append(f"tier {tier!r}")
    return rows, names
