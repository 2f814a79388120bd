"""``python -m flapjax.cli``: the ``flapjax`` command."""

import sys

from flapjax.cli import main

sys.exit(main())
