"""Small helpers for tests that drive one FMU through fmpy's FMU2Slave."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE


def set_by_name(fmu: FMU2Slave, variables: dict, values: dict) -> None:
    """Set variables of ``fmu`` by name, one call each, with the setter of their type."""
    for name, value in values.items():
        v = variables[name]
        if v.type == "Real":
            fmu.setReal([v.valueReference], [float(value)])
        elif v.type == "Integer":
            fmu.setInteger([v.valueReference], [int(value)])
        else:
            fmu.setBoolean([v.valueReference], [bool(value)])


class Slave:
    """One instantiated FMU with name-based get/set (tests only; the master batches)."""

    def __init__(self, path: Path, instance: str = "inst", parameters: dict | None = None,
                 start_time: float = 0.0) -> None:
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=start_time)
        self.set(parameters or {})
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.time = start_time

    def set(self, values: dict) -> None:
        set_by_name(self.fmu, self.vars, values)

    def get(self, name: str):
        v = self.vars[name]
        if v.type == "Real":
            return self.fmu.getReal([v.valueReference])[0]
        if v.type == "Integer":
            return self.fmu.getInteger([v.valueReference])[0]
        return self.fmu.getBoolean([v.valueReference])[0]

    def step(self, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def ftfc_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``ftfc`` as a user does (``python -m ftfc.cli``), capturing its output."""
    return subprocess.run([sys.executable, "-m", "ftfc.cli", *args], capture_output=True, text=True, cwd=cwd)


class LoggedInstance:
    """An FMU instance whose log messages are kept (``messages``: (status, text)), to read
    what a failed call says; not initialized, so a test can provoke a failing initialization."""

    def __init__(self, path, parameters: dict) -> None:
        self.messages: list[tuple[int, str]] = []
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self._cb = fmi2CallbackFunctions()
        self._cb.logger = fmi2CallbackLoggerTYPE(
            lambda env, inst, status, cat, msg: self.messages.append((status, msg.decode())))
        self._cb.allocateMemory = defaultCallbacks.allocateMemory
        self._cb.freeMemory = defaultCallbacks.freeMemory
        # No fmpy addLoggerProxy here: its proxy keeps ONE process-wide logger pointer, which
        # would then point at this short-lived callback and crash the next FMU that logs.
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="bad")
        self.fmu.instantiate(callbacks=self._cb, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        set_by_name(self.fmu, {v.name: v for v in self.md.modelVariables}, parameters)

    def close(self) -> None:
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)
