"""`python -m spice` runs the `spice` command."""

import sys

from spice.cli import main

sys.exit(main())
