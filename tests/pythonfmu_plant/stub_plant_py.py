"""A PythonFMU 'plant' that meets almost none of the contract: for the one-error report.

It has tau1 as an output (wrong causality), q1 as an Integer (wrong type), f_e
declared but as a parameter, and nothing else of the contract.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class StubPlantPy(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau1 = 0.0
        self.q1 = 0
        self.f_e = 0.0
        self.gain = 1.0
        self.register_variable(Real("tau1", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous))
        self.register_variable(Integer("q1", causality=Fmi2Causality.output,
                                       variability=Fmi2Variability.discrete))
        self.register_variable(Real("f_e", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        self.register_variable(Real("gain", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))

    def do_step(self, current_time, step_size):
        return True
