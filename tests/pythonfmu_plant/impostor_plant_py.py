"""A PythonFMU 'finger' with every contract name and the physics of a first-order lag: the
impostor of issue 23 (it ran to the end, "complete, stable yes", with max |e_f| in the hundreds).

The tip and the joints stay at the start posture; f_e follows the positive part of tau1 through a
lag of 20 ms (40 N per N.m in steady state). Nothing of it is a finger pressing on a wall: on 4.1
the force drops to 0 while f_d asks for 25 N (max |e_f| = 25 N, tests/test_verdicts.py).
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

T_LAG = 0.02   # s
GAIN = 40.0    # N per N.m
_START = {"q1": 1.4580, "q2": -2.0560, "x": 0.034, "y": 0.025}


class ImpostorPlantPy(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau1 = self.tau2 = 0.0
        self.q1, self.q2, self.x, self.y = _START["q1"], _START["q2"], _START["x"], _START["y"]
        self.dq1 = self.dq2 = self.vx = self.vy = 0.0
        self.f_e = 0.0
        for name in ("tau1", "tau2"):
            self.register_variable(Real(name, causality=Fmi2Causality.input,
                                        variability=Fmi2Variability.continuous))
        for name in ("q1", "q2", "dq1", "dq2", "x", "y", "vx", "vy", "f_e"):
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        a = step_size / (T_LAG + step_size)  # implicit Euler of the lag
        self.f_e += a * (GAIN * max(self.tau1, 0.0) - self.f_e)
        return True
