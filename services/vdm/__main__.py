"""``python -m services.vdm``."""

import sys

from services.vdm import NAME, build_parser
from services.vdm.service import run
from shared.service import standalone

sys.exit(standalone(NAME, build_parser, run))
