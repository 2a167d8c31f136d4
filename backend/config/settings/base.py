"""Settings shared by every environment, read from environment variables (12-factor).

Embedded default (no variables set): SQLite and media under ``var/`` of the checkout and a Celery
broker on the local filesystem, so ``make demo`` needs no server. Setting ``DATABASE_URL`` and
``REDIS_URL`` (or ``CELERY_BROKER_URL``) moves the same code onto PostgreSQL and Redis.
"""

from __future__ import annotations

import secrets
from pathlib import Path
from typing import Any

import environ
from django.core.exceptions import ImproperlyConfigured

BACKEND_DIR = Path(__file__).resolve().parent.parent.parent
REPO_ROOT = BACKEND_DIR.parent

env = environ.Env()
environ.Env.read_env(env.str("DJANGO_ENV_FILE", default=str(REPO_ROOT / ".env")), overwrite=False)

VAR_DIR = Path(env.str("EMS_VAR_DIR", default=str(REPO_ROOT / "var")))
DEBUG = env.bool("DJANGO_DEBUG", default=False)


def _local_secret_key() -> str:
    """A random key kept in the git-ignored var/ folder: never a default committed to git."""
    path = VAR_DIR / "secret_key"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(secrets.token_urlsafe(50))
        path.chmod(0o600)
    return path.read_text().strip()


SECRET_KEY = env.str("DJANGO_SECRET_KEY", default="") or _local_secret_key()
ALLOWED_HOSTS = env.list("DJANGO_ALLOWED_HOSTS", default=["localhost", "127.0.0.1", "[::1]"])
CSRF_TRUSTED_ORIGINS = env.list("DJANGO_CSRF_TRUSTED_ORIGINS", default=[])

INSTALLED_APPS = [
    "django.contrib.admin",
    "django.contrib.auth",
    "django.contrib.contenttypes",
    "django.contrib.sessions",
    "django.contrib.messages",
    "django.contrib.staticfiles",
    "rest_framework",
    "rest_framework.authtoken",
    "drf_spectacular",
    # Swagger UI and ReDoc served from our own static files: /api/docs/ works offline.
    "drf_spectacular_sidecar",
    "common",
    "motions",
    "learning",
    "laban",
    "surveys",
    "dashboard",
    "pages",
]

MIDDLEWARE = [
    # Outermost, so that whatever answers an /api/ URL with an error page (a view, another
    # middleware, Django's DEBUG pages) ends up in the JSON error shape.
    "common.middleware.ApiErrorsAsJsonMiddleware",
    "django.middleware.security.SecurityMiddleware",
    "common.middleware.RejectNulInQueryMiddleware",
    "whitenoise.middleware.WhiteNoiseMiddleware",
    "django.contrib.sessions.middleware.SessionMiddleware",
    "django.middleware.common.CommonMiddleware",
    "django.middleware.csrf.CsrfViewMiddleware",
    "django.contrib.auth.middleware.AuthenticationMiddleware",
    "django.contrib.messages.middleware.MessageMiddleware",
    "django.middleware.clickjacking.XFrameOptionsMiddleware",
    "common.middleware.DatabaseUnavailableMiddleware",
]

ROOT_URLCONF = "config.urls"
WSGI_APPLICATION = "config.wsgi.application"

TEMPLATES = [
    {
        "BACKEND": "django.template.backends.django.DjangoTemplates",
        "DIRS": [BACKEND_DIR / "templates"],
        "APP_DIRS": True,
        "OPTIONS": {
            "context_processors": [
                "django.template.context_processors.request",
                "django.contrib.auth.context_processors.auth",
                "django.contrib.messages.context_processors.messages",
                "common.context_processors.roles",
            ]
        },
    }
]

DATABASES = {"default": env.db("DATABASE_URL", default=f"sqlite:///{VAR_DIR / 'db.sqlite3'}")}
_ON_POSTGRESQL = DATABASES["default"]["ENGINE"].endswith("postgresql")
# On PostgreSQL each new connection is a new server process (several ms of CPU on both sides):
# keep connections across requests, and check a kept one at the start of each request so that
# a database restart costs no failed request (one SELECT 1 per request).
DATABASES["default"].setdefault(
    "CONN_MAX_AGE", env.int("DJANGO_CONN_MAX_AGE", default=60 if _ON_POSTGRESQL else 0)
)
DATABASES["default"].setdefault(
    "CONN_HEALTH_CHECKS", env.bool("DJANGO_CONN_HEALTH_CHECKS", default=_ON_POSTGRESQL)
)
if DATABASES["default"]["ENGINE"].endswith("sqlite3"):
    # The web process and the worker write to one SQLite file: wait for the lock, don't fail.
    # IMMEDIATE transactions take the write lock up front; deferred ones that read first and
    # then write fail at once with "database is locked" when two writers meet (no waiting).
    DATABASES["default"].setdefault("OPTIONS", {}).update(timeout=30, transaction_mode="IMMEDIATE")
DEFAULT_AUTO_FIELD = "django.db.models.BigAutoField"

AUTHENTICATION_BACKENDS = [
    "django.contrib.auth.backends.ModelBackend",
    # The admin role (the `admin` group) holds every admin-site permission, as superusers do.
    "common.roles.AdminRoleBackend",
]

AUTH_PASSWORD_VALIDATORS = [
    {"NAME": "django.contrib.auth.password_validation.UserAttributeSimilarityValidator"},
    {"NAME": "django.contrib.auth.password_validation.MinimumLengthValidator"},
    {"NAME": "django.contrib.auth.password_validation.CommonPasswordValidator"},
    {"NAME": "django.contrib.auth.password_validation.NumericPasswordValidator"},
]
LOGIN_URL = "/login/"
LOGIN_REDIRECT_URL = "/takes/"
LOGOUT_REDIRECT_URL = "/login/"

LANGUAGE_CODE = "en-us"
TIME_ZONE = "UTC"
USE_I18N = True
USE_TZ = True

STATIC_URL = "/static/"
STATIC_ROOT = VAR_DIR / "static"
STATICFILES_DIRS = [d for d in [REPO_ROOT / "frontend" / "dist"] if d.is_dir()]


def media_storage(read: environ.Env) -> dict[str, Any]:
    """``STORAGES["default"]``: where frame arrays, models, plots and staged uploads live.

    ``EMS_MEDIA_STORAGE=filesystem`` (the default): MEDIA_ROOT on this machine (or a shared
    volume). ``EMS_MEDIA_STORAGE=s3``: a bucket on any S3-protocol server (AWS S3, MinIO, Ceph)
    through django-storages, so web and worker processes on several machines share one store.
    Credentials come from the environment only (AWS_ACCESS_KEY_ID / AWS_SECRET_ACCESS_KEY, or an
    instance role or AWS_S3_SESSION_PROFILE); nothing here has a default.
    """
    kind = read.str("EMS_MEDIA_STORAGE", default="filesystem").strip().lower()
    if kind in ("", "filesystem", "local"):
        return {"BACKEND": "django.core.files.storage.FileSystemStorage"}
    if kind != "s3":
        raise ImproperlyConfigured(f"EMS_MEDIA_STORAGE must be filesystem or s3, not {kind!r}")
    from botocore.config import Config  # only S3 storage needs botocore

    bucket = read.str("AWS_STORAGE_BUCKET_NAME", default="").strip()
    if not bucket:
        raise ImproperlyConfigured("EMS_MEDIA_STORAGE=s3 needs AWS_STORAGE_BUCKET_NAME")
    endpoint = read.str("AWS_S3_ENDPOINT_URL", default="").strip() or None
    # Self-hosted servers (MinIO...) answer on one host name: path-style addressing by default.
    style = read.str("AWS_S3_ADDRESSING_STYLE", default="path" if endpoint else "auto")
    return {
        "BACKEND": "storages.backends.s3.S3Storage",
        "OPTIONS": {
            "bucket_name": bucket,
            "endpoint_url": endpoint,
            "region_name": read.str("AWS_S3_REGION_NAME", default="").strip() or None,
            "location": read.str("AWS_LOCATION", default="").strip("/"),
            "file_overwrite": True,  # names are fresh UUIDs; a recomputed frame stream replaces
            "default_acl": None,  # objects stay private: the API relays them
            "querystring_expire": 300,
            "max_memory_size": 16 * 1024 * 1024,  # larger reads spill to a temporary file
            "client_config": Config(
                s3={"addressing_style": style},
                signature_version="s3v4",
                connect_timeout=read.int("AWS_S3_CONNECT_TIMEOUT", default=5),
                read_timeout=read.int("AWS_S3_READ_TIMEOUT", default=60),
                retries={
                    "max_attempts": read.int("AWS_S3_MAX_ATTEMPTS", default=3),
                    "mode": "standard",
                },
            ),
        },
    }


STORAGES = {
    "default": media_storage(env),
    "staticfiles": {"BACKEND": "django.contrib.staticfiles.storage.StaticFilesStorage"},
}
MEDIA_ROOT = Path(env.str("MEDIA_ROOT", default=str(VAR_DIR / "media")))
MEDIA_URL = "/media/"

# Upload limits: requests past MAX_UPLOAD_BYTES are refused with 413 before the body is read;
# files above SYNC_IMPORT_MAX_BYTES are imported by a job (202) rather than in the request.
MAX_UPLOAD_BYTES = env.int("EMS_MAX_UPLOAD_BYTES", default=200 * 1024 * 1024)
SYNC_IMPORT_MAX_BYTES = env.int("EMS_SYNC_IMPORT_MAX_BYTES", default=16 * 1024 * 1024)
# The ASF skeleton uploaded beside an AMC (CMU's are about 10 kB).
MAX_ASF_BYTES = env.int("EMS_MAX_ASF_BYTES", default=1024 * 1024)
ALLOWED_UPLOAD_EXTENSIONS = (".bvh", ".c3d", ".trc", ".amc")  # an .amc comes with its .asf
# A take's reference video (POST /api/takes/{id}/video/): MP4 or WebM up to this size.
VIDEO_MAX_BYTES = env.int("EMS_VIDEO_MAX_BYTES", default=2 * 1024 * 1024 * 1024)
FILE_UPLOAD_MAX_MEMORY_SIZE = 4 * 1024 * 1024
DATA_UPLOAD_MAX_MEMORY_SIZE = 4 * 1024 * 1024

REST_FRAMEWORK = {
    "DEFAULT_AUTHENTICATION_CLASSES": [
        "common.authentication.RoleTokenAuthentication",
        "rest_framework.authentication.SessionAuthentication",
    ],
    "DEFAULT_PERMISSION_CLASSES": ["common.permissions.RoleBasedAccess"],
    # JSON bodies nested too deep are a 400, not a RecursionError (common/parsers.py).
    "DEFAULT_PARSER_CLASSES": [
        "common.parsers.BoundedJSONParser",
        "rest_framework.parsers.FormParser",
        "rest_framework.parsers.MultiPartParser",
    ],
    "DEFAULT_PAGINATION_CLASS": "common.pagination.StandardPagination",
    "PAGE_SIZE": 50,
    "DEFAULT_FILTER_BACKENDS": ["common.filters.StrictOrderingFilter"],
    "DEFAULT_SCHEMA_CLASS": "drf_spectacular.openapi.AutoSchema",
    "EXCEPTION_HANDLER": "common.exception_handlers.api_exception_handler",
    "DEFAULT_CONTENT_NEGOTIATION_CLASS": "common.negotiation.FallbackToJSONNegotiation",
    "DEFAULT_THROTTLE_RATES": {"login": env.str("EMS_LOGIN_THROTTLE", default="20/min")},
    # Throttles key on the client address. Unset, DRF takes the client's own X-Forwarded-For
    # header as that address, so a guesser who sends a new one each time is never throttled.
    # 0 (the default) uses REMOTE_ADDR; behind N reverse proxies set EMS_NUM_PROXIES=N.
    "NUM_PROXIES": env.int("EMS_NUM_PROXIES", default=0),
    "TEST_REQUEST_DEFAULT_FORMAT": "json",
    # `?format=` belongs to the export endpoint (bvh|csv), not to DRF's renderer override.
    "URL_FORMAT_OVERRIDE": None,
}

SPECTACULAR_SETTINGS = {
    "TITLE": "Expressive Motion Studio API",
    "DESCRIPTION": "Motion database, Laban annotation, surveys and learning jobs.",
    "VERSION": "0.1.0",
    "SERVE_INCLUDE_SCHEMA": False,
    "SERVE_PERMISSIONS": ["rest_framework.permissions.AllowAny"],
    "COMPONENT_SPLIT_REQUEST": True,
    # The docs pages load Swagger UI and ReDoc from drf-spectacular-sidecar's static files,
    # never from a CDN: they work on a machine without internet.
    "SWAGGER_UI_DIST": "SIDECAR",
    "SWAGGER_UI_FAVICON_HREF": "SIDECAR",
    "REDOC_DIST": "SIDECAR",
    "POSTPROCESSING_HOOKS": [
        "drf_spectacular.hooks.postprocess_schema_enums",
        "common.schema.add_error_responses",
    ],
}

# Celery. Without a broker URL the embedded default is kombu's filesystem transport: a real
# broker and a real worker process, with no server to install.
REDIS_URL = env.str("REDIS_URL", default="")
CELERY_BROKER_URL = env.str("CELERY_BROKER_URL", default="") or REDIS_URL or "filesystem://"
BROKER_DIR = VAR_DIR / "broker"
if CELERY_BROKER_URL.startswith("filesystem://"):
    for _sub in ("queue", "processed", "control"):
        (BROKER_DIR / _sub).mkdir(parents=True, exist_ok=True)
    CELERY_BROKER_TRANSPORT_OPTIONS = {
        "data_folder_in": str(BROKER_DIR / "queue"),
        "data_folder_out": str(BROKER_DIR / "queue"),
        "processed_folder": str(BROKER_DIR / "processed"),
        "control_folder": str(BROKER_DIR / "control"),
        "store_processed": False,
        "polling_interval": 0.2,
    }
else:
    CELERY_BROKER_TRANSPORT_OPTIONS = {
        "visibility_timeout": env.int("EMS_VISIBILITY_TIMEOUT", 3600)
    }
CELERY_TASK_ACKS_LATE = True
CELERY_TASK_REJECT_ON_WORKER_LOST = True
CELERY_WORKER_PREFETCH_MULTIPLIER = 1
CELERY_TASK_SOFT_TIME_LIMIT = env.int("EMS_JOB_SOFT_TIME_LIMIT", default=3600)
CELERY_TASK_TIME_LIMIT = env.int("EMS_JOB_TIME_LIMIT", default=3900)
CELERY_BROKER_CONNECTION_RETRY_ON_STARTUP = True
CELERY_TASK_IGNORE_RESULT = True
# A submission must answer quickly when the broker is down instead of hanging the request.
CELERY_BROKER_CONNECTION_TIMEOUT = 3
CELERY_TASK_PUBLISH_RETRY_POLICY = {"max_retries": 2, "interval_start": 0, "interval_step": 0.5}

LOGGING = {
    "version": 1,
    "disable_existing_loggers": False,
    "handlers": {"console": {"class": "logging.StreamHandler"}},
    "root": {"handlers": ["console"], "level": env.str("DJANGO_LOG_LEVEL", default="INFO")},
    "loggers": {"django.request": {"level": "ERROR"}},
}

SESSION_COOKIE_HTTPONLY = True
CSRF_COOKIE_HTTPONLY = False  # the page scripts read it to send X-CSRFToken
X_FRAME_OPTIONS = "DENY"
SECURE_CONTENT_TYPE_NOSNIFF = True
SECURE_REFERRER_POLICY = "same-origin"

# Folders a researcher may import from by path (the `import` job's `path` parameter).
MOTION_DATA_DIR = env.str("MOTION_DATA_DIR", default="")
EMS_IMPORT_ROOTS = env.list(
    "EMS_IMPORT_ROOTS", default=[MOTION_DATA_DIR] if MOTION_DATA_DIR else []
)
