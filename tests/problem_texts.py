"""Problem-file texts shared by the app-layer tests (imported by the test modules in tests/)."""


def sleigh_tables(*, omega: str = "1.0", slip: bool = False, amplitude: bool = True) -> str:
    """The ``[sleigh]`` and ``[forcing]`` tables of the Fig. 2 sleigh (m = b = I = 1, c = 0.5,
    A = 1 unless not ``amplitude``: a kind that chooses the torque, the given Omega), with
    Fig. 3's periodic slip (A_y = B_y = 0.03) if ``slip``."""
    text = f"""
[sleigh]
m = 1.0
b = 1.0
c = 0.5
I = 1.0
[forcing]
{"A = 1.0" if amplitude else ""}
Omega = {omega}
"""
    return text + ("[slip]\nA_y = 0.03\nB_y = 0.03\n" if slip else "")


#: a small valid limit_cycle problem on the Fig. 2 sleigh
GOOD = f"""
name = "t"
kind = "limit_cycle"
description = "test"
{sleigh_tables()}
[limit_cycle]
periods = 20
"""
