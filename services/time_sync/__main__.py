"""``python -m services.time_sync``."""

import sys

from services.time_sync import NAME, build_parser
from services.time_sync.service import run
from shared.service import standalone

sys.exit(standalone(NAME, build_parser, run))
