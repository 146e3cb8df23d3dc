"""Evaluation of navigation solutions against a reference: outage metrics, the wind floor,
tables, JSON and plots (``vdmnav evaluate``)."""
