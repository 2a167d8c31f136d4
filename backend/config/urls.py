from typing import Any

from dashboard.api import DashboardView
from django.contrib import admin
from django.contrib.auth import views as auth_views
from django.urls import include, path, re_path
from drf_spectacular.views import SpectacularAPIView, SpectacularSwaggerSplitView
from rest_framework.routers import DefaultRouter

from common.api import Healthz, Me, ObtainToken, OfflineRedoc, Readyz
from common.throttling import throttle_login
from laban.api import (
    EffortAnnotationViewSet,
    ExpertsView,
    PanelViewSet,
    TakeAgreementView,
    TakeAnnotationsEafView,
    TakeEffortView,
)
from learning.api import JobTypesView, JobViewSet, TakeEffortPreviewView, TrainedModelViewSet
from motions.api import (
    CaptureSessionViewSet,
    PerformerViewSet,
    SegmentViewSet,
    SkeletonViewSet,
    TakeViewSet,
)
from motions.views_gaps import TakeGapsView
from motions.views_spine import TakeSpineView
from motions.views_video import TakeVideoFileView, TakeVideoView
from pages import views as pages
from surveys.api import CampaignViewSet

# Every API URL answers with and without its trailing slash. With the slash only, a POST,
# PATCH or DELETE without it meets Django's APPEND_SLASH: a RuntimeError (500) with DEBUG on
# and a 301 that drops the body with DEBUG off. The slash form stays the canonical one: the
# schema (drf-spectacular drops the regex's "?") and the README write it.
OPTIONAL_SLASH = "/?"

router = DefaultRouter()
router.trailing_slash = OPTIONAL_SLASH
router.include_root_view = False
router.register("takes", TakeViewSet, basename="take")
router.register("performers", PerformerViewSet, basename="performer")
router.register("sessions", CaptureSessionViewSet, basename="session")
router.register("skeletons", SkeletonViewSet, basename="skeleton")
router.register("segments", SegmentViewSet, basename="segment")
router.register("jobs", JobViewSet, basename="job")
router.register("models", TrainedModelViewSet, basename="trainedmodel")
router.register("annotations", EffortAnnotationViewSet, basename="annotation")
router.register("panels", PanelViewSet, basename="panel")
router.register("surveys", CampaignViewSet, basename="survey")


def api_path(route: str, view: Any, name: str) -> Any:
    """The API view at ``route`` (a regex without anchors or trailing slash), with or without
    the slash, as the router's routes."""
    return re_path(rf"^{route}{OPTIONAL_SLASH}$", view, name=name)


TAKE = r"takes/(?P<pk>[0-9]+)"  # what <int:pk> matches

api: list = [
    api_path("auth/token", ObtainToken.as_view(), name="api-token"),
    api_path("me", Me.as_view(), name="api-me"),
    api_path("job-types", JobTypesView.as_view(), name="api-job-types"),
    api_path("experts", ExpertsView.as_view(), name="api-experts"),
    api_path("dashboard", DashboardView.as_view(), name="api-dashboard"),
    api_path(f"{TAKE}/agreement", TakeAgreementView.as_view(), name="take-agreement"),
    api_path(f"{TAKE}/effort", TakeEffortView.as_view(), name="take-effort"),
    api_path(f"{TAKE}/annotations/eaf", TakeAnnotationsEafView.as_view(), name="take-eaf"),
    api_path(f"{TAKE}/effort/preview", TakeEffortPreviewView.as_view(), name="take-effort-preview"),
    api_path(f"{TAKE}/spine", TakeSpineView.as_view(), name="take-spine"),
    api_path(f"{TAKE}/gaps", TakeGapsView.as_view(), name="take-gaps"),
    api_path(f"{TAKE}/video", TakeVideoView.as_view(), name="take-video"),
    api_path(f"{TAKE}/video/file", TakeVideoFileView.as_view(), name="take-video-file"),
    api_path("schema", SpectacularAPIView.as_view(), name="api-schema"),
    # The split view's initialiser is a script file of its own, not an inline script.
    api_path("docs", SpectacularSwaggerSplitView.as_view(url_name="api-schema"), name="api-docs"),
    api_path("redoc", OfflineRedoc.as_view(url_name="api-schema"), name="api-redoc"),
    path("", include(router.urls)),
]

# The browser login forms share the token endpoint's throttle (common/throttling.py).
admin.site.login = throttle_login(admin.site.login)  # type: ignore[method-assign,assignment]

urlpatterns = [
    path("api/", include(api)),
    path("healthz", Healthz.as_view(), name="healthz"),
    path("readyz", Readyz.as_view(), name="readyz"),
    path("admin/", admin.site.urls),
    path("login/", throttle_login(auth_views.LoginView.as_view()), name="login"),
    path("logout/", auth_views.LogoutView.as_view(), name="logout"),
    path("", pages.home, name="home"),
    path("takes/", pages.takes, name="takes"),
    path("viewer/", pages.viewer, name="viewer"),
    path("spine/<int:pk>/", pages.spine, name="spine"),
    path("jobs/", pages.jobs, name="jobs"),
    path("jobs/new/", pages.job_new, name="job-new"),
    path("jobs/<int:pk>/", pages.job, name="job"),
    path("annotate/<int:pk>/", pages.annotate, name="annotate"),
    path("surveys/", pages.surveys, name="surveys"),
    path("surveys/<int:pk>/", pages.survey_analysis, name="survey-analysis"),
    path("survey/<int:pk>/", pages.survey, name="survey"),
    path("dashboard/", pages.dashboard, name="dashboard"),
    path("work/", pages.work, name="work"),
]

handler404 = "pages.views.not_found"
handler500 = "pages.views.server_error"
