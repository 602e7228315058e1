"""The paper's mathematics: the Appellian spatial unicycle, its path frame, linear model and gains.

This package imports neither MuJoCo nor Rerun: it is the reference half of the testbed.
All quantities are SI (kg, m, s, rad, N).
"""
