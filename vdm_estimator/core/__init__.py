"""Platform-independent estimator core: buffers, timers, EKF, resource manager, state reduction.

Time is integer GPS nanoseconds (``t_ns``), see ``docs/conventions.md``; nothing here assumes a
state size: sizes come from the platform model (:mod:`vdm_estimator.core.model`).
"""
