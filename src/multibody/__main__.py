"""``python -m multibody``: the ``multibody`` command."""

import sys

from .cli import main

sys.exit(main())
