"""`python -m saddle_planner` runs the `gait` command line."""

import sys

from .cli.gait import main

sys.exit(main())
