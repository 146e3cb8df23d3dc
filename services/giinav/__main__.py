"""``python -m services.giinav``."""

import sys

from services.giinav import NAME, build_parser
from services.giinav.service import run
from shared.service import standalone

sys.exit(standalone(NAME, build_parser, run))
