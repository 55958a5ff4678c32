"""``python -m scenarios.cli`` = ``ctwin``."""

import sys

try:
    from scenarios.cli.main import main
except KeyboardInterrupt:  # Ctrl-C while the entry point itself imports
    print("ctwin: interrupted", file=sys.stderr)
    sys.exit(130)

sys.exit(main())
