"""``python -m scenarios.cli`` = ``ctwin``."""

import sys

try:
    from scenarios.cli.main import entry
except KeyboardInterrupt:  # Ctrl-C while the entry point itself imports
    print("ctwin: interrupted", file=sys.stderr)
    sys.exit(130)

entry()
