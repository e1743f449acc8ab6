"""``python -m nlrom.cli``: the ``nlrom`` command."""

import sys

from nlrom.cli import main

sys.exit(main())
