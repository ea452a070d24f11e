"""`python -m agile_wrist` is the `agile-wrist` command."""

import sys

from .cli import main

sys.exit(main())
