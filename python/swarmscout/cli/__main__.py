"""``python -m swarmscout.cli``: the same as the ``swarmscout`` command."""

import sys

from . import main

sys.exit(main())
