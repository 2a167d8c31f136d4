"""What planting the feet did in a generated take, as job results report it."""

from __future__ import annotations

from typing import Any

from motionlab import contact


def feet_mode(feet: str, motion: Any, units: dict[str, str]) -> dict[str, Any]:
    """The feet mode a job ran with (``free`` where no legs are recognised), a note, the units."""
    legs = contact.find_legs(motion.skeleton) if feet == "contact" else []
    note = None
    if feet == "contact" and not legs:
        note = "no legs recognised in this skeleton: the feet were left free"
    return {
        "mode": feet if (feet == "free" or legs) else "free",
        "note": note,
        "units": units.get("units", "unknown"),
    }


def feet_numbers(report: dict[str, Any]) -> dict[str, Any]:
    """One :func:`motionlab.contact.lock_feet` report, rounded for the result."""
    return {
        "frames": report["frames"],
        "max_correction": round(report["max_correction"], 4),
        "max_lift": round(report["max_lift"], 4),
        "max_drop": round(report["max_drop"], 4),
        "max_residual": round(report["max_residual"], 4),
        "max_toe_lift": round(report["max_toe_lift"], 4),
    }
