"""``python -m services.recorder``."""

import sys

from services.recorder import NAME, build_parser
from services.recorder.service import run
from shared.service import standalone

sys.exit(standalone(NAME, build_parser, run))
