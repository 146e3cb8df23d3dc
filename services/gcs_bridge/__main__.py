"""``python -m services.gcs_bridge``."""

import sys

from services.gcs_bridge import NAME, build_parser
from services.gcs_bridge.service import run
from shared.service import standalone

sys.exit(standalone(NAME, build_parser, run))
