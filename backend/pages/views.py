"""Browser pages. Each renders a template whose script (built by Vite) talks to the API."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from django.conf import settings
from django.contrib.auth.decorators import login_required
from django.http import HttpRequest, HttpResponse
from django.shortcuts import redirect, render

from common import exception_handlers as errors
from common.roles import ADMIN, LABAN_EXPERT, RESEARCHER, can_read, has_role, role_names


def _page(
    template: str,
    roles: tuple[str, ...] | None = None,
    extra: Callable[[], dict[str, Any]] | None = None,
) -> Any:
    @login_required
    def view(request: HttpRequest, **kwargs: Any) -> HttpResponse:
        allowed = has_role(request.user, *roles) if roles else can_read(request.user)
        if not allowed:
            labels = {"viewer": "a viewer", "laban_expert": "a Laban expert",
                      "researcher": "a researcher", "admin": "an admin"}  # fmt: skip
            held = sorted(role_names(request.user) & set(labels))
            context = {
                "held": ", ".join(labels[r] for r in held),
                "needed": " or ".join(labels[r].split(" ", 1)[1] + "s" for r in roles or ()),
            }
            return render(request, "pages/no_role.html", context, status=403)
        return render(request, template, extra() if extra else None)

    view.__name__ = template.rsplit("/", 1)[-1].split(".")[0]
    return view


def _upload_limits() -> dict[str, Any]:
    """The upload form states the limits POST /api/takes/ enforces, from the same settings."""
    return {
        "upload_max_bytes": settings.MAX_UPLOAD_BYTES,
        "upload_sync_max_bytes": settings.SYNC_IMPORT_MAX_BYTES,
        "upload_extensions": ",".join(settings.ALLOWED_UPLOAD_EXTENSIONS),
    }


takes = _page("pages/takes.html", extra=_upload_limits)
viewer = _page("pages/viewer.html")
# Rigid vs deformable take, spine curve, length ratios and the exaggeration knob.
spine = _page("pages/spine.html")
jobs = _page("pages/jobs.html")
job = _page("pages/job.html")
job_new = _page("pages/job_new.html")
annotate = _page("pages/annotate.html")
surveys = _page("pages/surveys.html")
# Each page is given to the roles whose API calls it makes (a viewer on the analysis page
# met a 403 from /analysis/ under a page that looked broken): the others get the role page.
survey_analysis = _page("pages/survey_analysis.html", roles=(RESEARCHER, ADMIN))
survey = _page("pages/survey.html", roles=(LABAN_EXPERT, RESEARCHER, ADMIN))
dashboard = _page("pages/dashboard.html", roles=(RESEARCHER, ADMIN))
# My work: an expert's panels and surveys with their own progress; a researcher's panels.
work = _page("pages/work.html", roles=(LABAN_EXPERT, RESEARCHER, ADMIN))


def home(request: HttpRequest) -> HttpResponse:
    return redirect("takes")


def not_found(request: HttpRequest, exception: Exception | None = None) -> HttpResponse:
    if request.path.startswith("/api/"):
        return errors.json_not_found(request, exception)
    return render(request, "404.html", status=404)


def server_error(request: HttpRequest) -> HttpResponse:
    if request.path.startswith("/api/"):
        return errors.json_server_error(request)
    return render(request, "500.html", status=500)
