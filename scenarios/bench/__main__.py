"""``python -m scenarios.bench TARGET`` = ``ctwin bench TARGET``."""

import sys

from scenarios.bench import command
from scenarios.cli.common import script_main

sys.exit(script_main(command))
