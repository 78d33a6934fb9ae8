"""Nominal tracking through the master (controller issue): a 10 deg/s roll-rate doublet and a
5 deg/s pitch-rate doublet, errors against the scenario's reference model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ftfc.run import run_scenario
from ftfc.study.metrics import tracking_errors

DEG = math.pi / 180.0


@pytest.mark.parametrize("controller", ["PI", "ANDI", "INDI"])
def test_doublets_are_tracked_without_oscillation(controller, fmu_dir, root):
    run = run_scenario(root / "scenarios" / "doublets.toml", controller=controller, fmu_dir=fmu_dir,
                       build=False, plots=False)
    t = run.results.time
    e = tracking_errors(run.results, run.scenario.reference_tau)
    window = (t >= 16.0) & (t < 28.0)
    rms_p = float(np.sqrt(np.mean(e["p"][window] ** 2)))
    rms_q = float(np.sqrt(np.mean(e["q"][window] ** 2)))
    if controller in ("ANDI", "INDI"):
        assert rms_p < 1.0 * DEG and rms_q < 1.0 * DEG, (rms_p / DEG, rms_q / DEG)
    # tracked: the rates follow the commanded doublets
    p = run.results["airframe.p"]
    assert p[(t >= 16.2) & (t < 17.0)].max() > 5.0 * DEG and p[(t >= 17.2) & (t < 18.0)].min() < -5.0 * DEG
    # no oscillation: 1-3 s after each doublet the error has died out
    settled = max(np.abs(e["p"][(t >= 19.0) & (t < 21.0)]).max(), np.abs(e["q"][(t >= 24.0) & (t < 28.0)]).max())
    assert settled < 0.5 * DEG, settled / DEG
