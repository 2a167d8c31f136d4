#!/usr/bin/env python
"""Django's command-line utility for Expressive Motion Studio."""

import os
import sys
from pathlib import Path


def main() -> None:
    here = Path(__file__).resolve().parent
    # Running from a checkout without `pip install -e .` still finds the engine and the apps.
    for root in (here, here.parent / "workers"):
        if str(root) not in sys.path:
            sys.path.insert(0, str(root))
    os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings.dev")
    from django.core.management import execute_from_command_line

    execute_from_command_line(sys.argv)


if __name__ == "__main__":
    main()
