"""``python -m barcontact``: the same as the ``barcontact`` command."""

import sys

from .cli import main

sys.exit(main())
