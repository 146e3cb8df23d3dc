"""``python -m services.ingest``."""

import sys

from services.ingest import NAME, build_parser
from services.ingest.service import run
from shared.service import standalone

sys.exit(standalone(NAME, build_parser, run))
