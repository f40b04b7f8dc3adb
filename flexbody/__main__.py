"""``python -m flexbody`` = the ``flexbody`` command."""

import sys

from .cli import main

sys.exit(main())
