"""``python -m furniplan.cli``: the ``furniplan`` command."""

import sys

from furniplan.cli import main

sys.exit(main())
