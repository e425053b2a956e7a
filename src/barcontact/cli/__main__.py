"""``python -m barcontact``: the same as the ``barcontact`` command."""

import sys

from . import main

sys.exit(main())
