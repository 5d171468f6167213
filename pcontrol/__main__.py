"""``python -m pcontrol``: the ``pcontrol`` command line (:mod:`pcontrol.apps.cli`)."""

import sys

from .apps.cli import main

sys.exit(main())
