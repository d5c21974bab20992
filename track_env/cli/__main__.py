"""``python -m track_env.cli``: the same as the ``track-env`` console script."""

import sys

from track_env.cli import main

sys.exit(main())
