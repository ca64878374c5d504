"""Problem-file texts shared by the app-layer tests (imported by the test modules in tests/)."""

#: a small valid limit_cycle problem on the Fig. 2 sleigh
GOOD = """
name = "t"
kind = "limit_cycle"
description = "test"
[sleigh]
m = 1.0
b = 1.0
c = 0.5
I = 1.0
[forcing]
A = 1.0
Omega = 1.0
[limit_cycle]
periods = 20
"""
