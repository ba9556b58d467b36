"""Campaigns: many runs of missions and identifications, reproducible per run (issue #11).

The contract between the engine and the run kinds is :mod:`ufss.campaign.kinds`.
"""
