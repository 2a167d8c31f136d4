import os
import sys
from pathlib import Path

_repo = Path(__file__).resolve().parents[2]
for _p in (_repo / "backend", _repo / "workers"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))
os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings.prod")

from django.core.wsgi import get_wsgi_application  # noqa: E402

application = get_wsgi_application()
