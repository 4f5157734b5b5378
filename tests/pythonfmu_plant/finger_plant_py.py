"""The finger plant of docs/plant.md written again as a PythonFMU slave ("another tool").

The physics is the C plant's (plant_src/FingerPlant/model.c), operation by
operation, so that in IEEE doubles the two agree to rounding: the same
RK4 substeps of h_int inside do_step, the same contact law, the same
profile arithmetic. The interface is deliberately different:

- torques ``torque_1``, ``torque_2`` [N.m];
- joint angles ``angle_1``, ``angle_2`` and rates ``rate_1``, ``rate_2`` in degrees
  (contract factor pi/180);
- tip ``tip_x``, ``tip_y``, ``tip_vx``, ``tip_vy`` [m, m/s];
- ``tip_force``: the force the wall exerts on the finger along x, i.e. -f_e
  (contract factor -1);
- ``wall_position``, ``wall_stiffness``: the true wall;
- parameters ``link_1``, ``link_2``, ``mass_1``, ... and the wall profiles
  ``wall_x_n``, ``wall_x_t[i]``, ``wall_x_v[i]``, ``wall_x_offset``, ... ``wall_k_*``.

PythonFMU declares no units, so the contract's unit check has nothing to compare.
"""

import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

ROWS = 16
DEG = 180.0 / math.pi
PI = 3.141592653589793

# our parameter -> (this plant's name, start value); docs/plant.md defaults
FINGER = {
    "l1": ("link_1", 0.045), "l2": ("link_2", 0.035), "m1": ("mass_1", 0.040),
    "m2": ("mass_2", 0.025), "lc1": ("com_1", 0.0225), "lc2": ("com_2", 0.0175),
    "I1": ("inertia_1", 6.75e-6), "I2": ("inertia_2", 2.552083333333334e-6),
    "g": ("gravity", 9.81), "b1": ("friction_1", 0.0), "b2": ("friction_2", 0.0),
    "Jm1": ("rotor_1", 0.0), "Jm2": ("rotor_2", 0.0), "d_e": ("wall_damping", 0.0),
    "h_int": ("rk4_step", 1e-4), "x0": ("tip_x0", 0.034), "y0": ("tip_y0", 0.025),
    "q1_0": ("angle_1_0", 1.4576867847271482), "q2_0": ("angle_2_0", -2.0559555409901957),
}
WALL = {"xe": ("wall_x", 0.0375, 0.004, 2.0 / 3.0, 0.0833), "ke": ("wall_k", 40000.0, 0.0, 1.0, 0.0)}


class Profile:
    """p(t) = table(t) + offset + amplitude sin(2 pi (t - phase)/period), as model.c."""

    def __init__(self, offset, amplitude, period, phase):
        self.n = 0
        self.t = [0.0] * ROWS
        self.v = [0.0] * ROWS
        self.offset, self.amplitude, self.period, self.phase = offset, amplitude, period, phase

    def __call__(self, t):
        v = 0.0
        n = self.n
        if n > 0:
            tt, vv = self.t, self.v
            if t <= tt[0]:
                v = vv[0]
            elif t >= tt[n - 1]:
                v = vv[n - 1]
            else:
                i = 1
                while t >= tt[i]:
                    i += 1
                v = vv[i - 1] + (vv[i] - vv[i - 1]) / (tt[i] - tt[i - 1]) * (t - tt[i - 1])
        v += self.offset
        if self.amplitude != 0.0:
            w = 2.0 * PI / self.period
            v += self.amplitude * math.sin(w * (t - self.phase))
        return v


class FingerPlantPy(Fmi2Slave):
    author = "fatcosim tests"
    description = "2-link finger against a moving wall, PythonFMU version of FingerPlant"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.torque_1 = 0.0
        self.torque_2 = 0.0
        self.register_variable(Real("torque_1", causality=Fmi2Causality.input,
                                    variability=Fmi2Variability.continuous))
        self.register_variable(Real("torque_2", causality=Fmi2Causality.input,
                                    variability=Fmi2Variability.continuous))
        self.s = [0.0, 0.0, 0.0, 0.0]  # q1, q2, dq1, dq2 [rad, rad/s]
        self.time = 0.0
        self.out = dict(x=0.0, y=0.0, vx=0.0, vy=0.0, f=0.0, xe=0.0, ke=0.0)
        outputs = [("angle_1", lambda: self.s[0] * DEG), ("angle_2", lambda: self.s[1] * DEG),
                   ("rate_1", lambda: self.s[2] * DEG), ("rate_2", lambda: self.s[3] * DEG),
                   ("tip_x", lambda: self.out["x"]), ("tip_y", lambda: self.out["y"]),
                   ("tip_vx", lambda: self.out["vx"]), ("tip_vy", lambda: self.out["vy"]),
                   ("tip_force", lambda: -self.out["f"]),
                   ("wall_position", lambda: self.out["xe"]),
                   ("wall_stiffness", lambda: self.out["ke"])]
        for name, getter in outputs:
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous, getter=getter),
                                   nested=False)
        self.p = {}
        for ours, (name, start) in FINGER.items():
            self.p[ours] = start
            self._parameter(Real, name, lambda k=ours: self.p[k],
                            lambda v, k=ours: self.p.__setitem__(k, float(v)))
        self.use_tip_start = True
        self._parameter(Boolean, "tip_start", lambda: self.use_tip_start,
                        lambda v: setattr(self, "use_tip_start", bool(v)))
        self.wall = {}
        for key, (base, offset, amplitude, period, phase) in WALL.items():
            prof = self.wall[key] = Profile(offset, amplitude, period, phase)
            self._parameter(Integer, f"{base}_n", lambda p=prof: p.n,
                            lambda v, p=prof: setattr(p, "n", int(v)))
            for i in range(ROWS):
                for col in ("t", "v"):
                    self._parameter(Real, f"{base}_{col}[{i + 1}]",
                                    lambda p=prof, c=col, i=i: getattr(p, c)[i],
                                    lambda v, p=prof, c=col, i=i: getattr(p, c).__setitem__(i, float(v)))
            for attr in ("offset", "amplitude", "period", "phase"):
                self._parameter(Real, f"{base}_{attr}", lambda p=prof, a=attr: getattr(p, a),
                                lambda v, p=prof, a=attr: setattr(p, a, float(v)))
        self._start()

    def _parameter(self, kind, name, getter, setter):
        self.register_variable(kind(name, causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed, getter=getter,
                                    setter=setter), nested=False)

    # -- model.c, transcribed -------------------------------------------------------------
    def _contact(self, t, x, vx):
        xe, ke = self.wall["xe"](t), self.wall["ke"](t)
        f = 0.0
        if x > xe:
            f = ke * (x - xe) + self.p["d_e"] * vx
            if f < 0.0:
                f = 0.0
        return f, xe, ke

    def _derivatives(self, t, s):
        p = self.p
        l1, l2, m1, m2, lc1, lc2 = p["l1"], p["l2"], p["m1"], p["m2"], p["lc1"], p["lc2"]
        dq1, dq2 = s[2], s[3]
        c1, s1, c2, s2 = math.cos(s[0]), math.sin(s[0]), math.cos(s[1]), math.sin(s[1])
        c12, s12 = math.cos(s[0] + s[1]), math.sin(s[0] + s[1])
        a = p["I1"] + p["I2"] + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2)
        b = m2 * l1 * lc2
        d = p["I2"] + m2 * lc2 * lc2
        M11, M12, M22 = a + 2.0 * b * c2 + p["Jm1"], d + b * c2, d + p["Jm2"]
        h = -b * s2
        C1, C2 = h * dq2 * dq1 + h * (dq1 + dq2) * dq2, -h * dq1 * dq1
        G2 = m2 * lc2 * p["g"] * c12
        G1 = (m1 * lc1 + m2 * l1) * p["g"] * c1 + G2
        Jx1, Jx2 = -l1 * s1 - l2 * s12, -l2 * s12
        x, vx = l1 * c1 + l2 * c12, Jx1 * dq1 + Jx2 * dq2
        f = self._contact(t, x, vx)[0]
        r1 = self.torque_1 - p["b1"] * dq1 - C1 - G1 - Jx1 * f
        r2 = self.torque_2 - p["b2"] * dq2 - C2 - G2 - Jx2 * f
        det = M11 * M22 - M12 * M12
        return (dq1, dq2, (M22 * r1 - M12 * r2) / det, (M11 * r2 - M12 * r1) / det)

    def _rk4(self, t, h, s):
        k1 = self._derivatives(t, s)
        k2 = self._derivatives(t + 0.5 * h, [s[i] + 0.5 * h * k1[i] for i in range(4)])
        k3 = self._derivatives(t + 0.5 * h, [s[i] + 0.5 * h * k2[i] for i in range(4)])
        k4 = self._derivatives(t + h, [s[i] + h * k3[i] for i in range(4)])
        return [s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(4)]

    def _outputs(self):
        p, s = self.p, self.s
        l1, l2 = p["l1"], p["l2"]
        dq1, dq2 = s[2], s[3]
        c1, s1 = math.cos(s[0]), math.sin(s[0])
        c12, s12 = math.cos(s[0] + s[1]), math.sin(s[0] + s[1])
        o = self.out
        o["x"] = l1 * c1 + l2 * c12
        o["y"] = l1 * s1 + l2 * s12
        o["vx"] = (-l1 * s1 - l2 * s12) * dq1 - l2 * s12 * dq2
        o["vy"] = (l1 * c1 + l2 * c12) * dq1 + l2 * c12 * dq2
        o["f"], o["xe"], o["ke"] = self._contact(self.time, o["x"], o["vx"])

    def _start(self):
        p = self.p
        q1, q2 = p["q1_0"], p["q2_0"]
        if self.use_tip_start:
            x0, y0, l1, l2 = p["x0"], p["y0"], p["l1"], p["l2"]
            c2 = (x0 * x0 + y0 * y0 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
            if not abs(c2) <= 1.0 + 1e-12:
                raise ValueError(f"initial tip ({x0}, {y0}) m is out of reach")
            c2 = min(1.0, max(-1.0, c2))
            q2 = -math.acos(c2)
            q1 = math.atan2(y0, x0) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
        self.s = [q1, q2, 0.0, 0.0]
        self._outputs()

    # -- FMI -------------------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.time = start_time

    def exit_initialization_mode(self):
        self._start()

    def do_step(self, current_time, step_size):
        h, hi, t0 = step_size, self.p["h_int"], self.time
        n = math.floor(h / hi + 1e-9)
        if h - n * hi > 1e-12 * h:
            n += 1
        s = list(self.s)
        for k in range(n - 1):
            s = self._rk4(t0 + k * hi, hi, s)
        s = self._rk4(t0 + (n - 1) * hi, h - (n - 1) * hi, s)
        if not all(math.isfinite(v) for v in s):
            return False
        self.s = s
        self.time = current_time + step_size
        self._outputs()
        return True
