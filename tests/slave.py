"""A small Co-Simulation driver for the tests: one FMU instance through fmpy's FMU2Slave,
variables by name, Real/Integer/Boolean chosen from the model description."""
from __future__ import annotations

import shutil
import tempfile

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class Slave:
    """Instantiated, initialised Co-Simulation instance of `fmu`.

    start: {name: value} set before initialisation (parameters, start values, inputs);
    method/step: the exporter's `solver.method` / `solver.step`; tolerance: relative
    tolerance passed to fmi2SetupExperiment (None: the FMU's default)."""

    def __init__(self, fmu, start=None, method=None, step=None, tolerance=None):
        self.description = read_model_description(fmu)
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.directory = extract(fmu, unzipdir=tempfile.mkdtemp(prefix="slave-"))
        self.fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=self.directory,
                             modelIdentifier=self.description.coSimulation.modelIdentifier,
                             instanceName="probe")
        self.fmu.instantiate()
        self.fmu.setupExperiment(tolerance=tolerance, startTime=0.0)
        start = dict(start or {})
        if method is not None:
            start["solver.method"] = method
        if step is not None:
            start["solver.step"] = step
        self.set(start)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.time = 0.0

    def start_value(self, name):
        v = self.variables[name]
        return {"Real": float, "Integer": int, "Enumeration": int}.get(
            v.type, lambda s: s in ("true", "1", True))(v.start)

    def set(self, values: dict) -> None:
        for name, value in values.items():
            v = self.variables[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                self.fmu.setInteger([v.valueReference], [int(value)])
            else:
                self.fmu.setBoolean([v.valueReference], [bool(value)])

    def get(self, *names):
        out = []
        for name in names:
            v = self.variables[name]
            if v.type == "Real":
                out.append(self.fmu.getReal([v.valueReference])[0])
            elif v.type in ("Integer", "Enumeration"):
                out.append(self.fmu.getInteger([v.valueReference])[0])
            else:
                out.append(self.fmu.getBoolean([v.valueReference])[0])
        return out[0] if len(out) == 1 else out

    def step(self, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def run(self, stop: float, h: float, outputs, inputs=None) -> dict:
        """Steps to `stop` at the communication step h; inputs(t) -> {name: value} is applied
        at the start of each step (held over it). Returns {name: array} of the outputs after
        each step, with 'time' (the initial point included)."""
        start = self.time
        n = int(round((stop - start) / h))
        record = {name: [self.get(name)] for name in outputs}
        times = [start]
        for k in range(n):
            if inputs is not None:
                self.set(inputs(self.time))
            # communication points start + k h, not a running sum (as libcosim and our master)
            self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
            self.time = start + (k + 1) * h
            times.append(self.time)
            for name in outputs:
                record[name].append(self.get(name))
        result = {name: np.array(values, dtype=float) for name, values in record.items()}
        result["time"] = np.array(times)
        return result

    def close(self) -> None:
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.directory, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
