"""``python -m hri_safety_gym``: the command line."""

import sys

from hri_safety_gym.cli import main

sys.exit(main())
