"""``python -m hri_safety_gym.cli``: the command line (as ``python -m hri_safety_gym``)."""

import sys

from hri_safety_gym.cli import main

sys.exit(main())
