import matplotlib
import pytest

matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def _close_figures():
    """Tests make many figures through result.plot(); release them after each test."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(scope="session")
def fig3():
    """The Fig. 3 maneuver: m=b=1, c=0.5, I=1, Omega=1, slip 0.03/0.03, v=0.2, 0 -> 90 deg
    (turn at t = 60): the set-up of the MPC and real-time MPC tests."""
    import math

    from swimopt.controllers.heading import HeadingSchedule
    from swimopt.periodic.tracking import amplitude_for_speed
    from swimopt.sleigh import SleighParams, Slip

    t_turn = 60.0
    params = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
    slip = Slip(A_y=0.03, B_y=0.03)
    lc = amplitude_for_speed(params, 0.2, slip=slip, Omega=1.0)
    schedule = HeadingSchedule.from_degrees([(0.0, 0.0), (t_turn, 90.0)])
    return {
        "params": params,
        "slip": slip,
        "lc": lc,
        "A": lc.torque.A,
        "schedule": schedule,
        "T": 2 * math.pi,
        "t_turn": t_turn,
    }
