"""Platform onboarding: identify VDM coefficients (and wind) from a flight with GNSS.

Public API: :func:`identify`, :func:`load_identification_config`, :func:`load_flight`
(in :mod:`.flight`), :class:`FlightInputs`, :class:`IdentificationError`; CLI in :mod:`.cli`
(``add_parser`` / ``run``).  Regressors per platform kind: :mod:`.regressors`.
"""

from vdm_estimator.identify.api import Identification, identify, load_identification_config
from vdm_estimator.identify.preprocess import FlightInputs, IdentificationError

__all__ = [
    "FlightInputs",
    "Identification",
    "IdentificationError",
    "identify",
    "load_identification_config",
]
