"""Production settings: everything secret or site-specific must come from the environment."""

from django.core.exceptions import ImproperlyConfigured

from .base import *  # noqa: F403
from .base import env

DEBUG = False
SECRET_KEY = env.str("DJANGO_SECRET_KEY", default="")
if len(SECRET_KEY) < 50:
    raise ImproperlyConfigured("DJANGO_SECRET_KEY must be set to a random string of 50+ characters")
# Media storage: the filesystem, or an S3 bucket with EMS_MEDIA_STORAGE=s3 (see base.py).
STORAGES = {
    "default": STORAGES["default"],  # noqa: F405
    "staticfiles": {"BACKEND": "whitenoise.storage.CompressedManifestStaticFilesStorage"},
}
# One cache for every web process: the login throttle (common/throttling.py) counts attempts in
# it, and with Django's default per-process memory each gunicorn worker would grant the full
# budget again. Redis when the stack has one (EMS_CACHE_URL overrides, e.g. another database).
_CACHE_URL = env.str("EMS_CACHE_URL", default="") or REDIS_URL  # noqa: F405
if _CACHE_URL:
    CACHES = {
        "default": {
            "BACKEND": "django.core.cache.backends.redis.RedisCache",
            "LOCATION": _CACHE_URL,
            "KEY_PREFIX": "ems",
            "OPTIONS": {"socket_connect_timeout": 2, "socket_timeout": 2},
        }
    }
SECURE_SSL_REDIRECT = env.bool("DJANGO_SECURE_SSL_REDIRECT", default=True)
SECURE_PROXY_SSL_HEADER = ("HTTP_X_FORWARDED_PROTO", "https")
SESSION_COOKIE_SECURE = True
CSRF_COOKIE_SECURE = True
SECURE_HSTS_SECONDS = env.int("DJANGO_HSTS_SECONDS", default=31536000)
SECURE_HSTS_INCLUDE_SUBDOMAINS = True
SECURE_HSTS_PRELOAD = True
# Container health checks (docker-compose.yml) call /healthz and /readyz over plain HTTP on
# loopback, inside the container: they must not be redirected to HTTPS nor refused as an
# unknown host. Everything else still is.
SECURE_REDIRECT_EXEMPT = [r"^healthz$", r"^readyz$"]
ALLOWED_HOSTS = list(ALLOWED_HOSTS)  # noqa: F405
ALLOWED_HOSTS += [h for h in ("127.0.0.1", "localhost") if h not in ALLOWED_HOSTS]
