"""The campaign report on its own: what it draws and writes comes from the campaign state,
the failure included (the post-failure derivatives follow the scenario's offset and share)."""

from __future__ import annotations

import json

import pytest
from ftfc.study.campaign import CampaignState
from ftfc.study.monitor_study import expected_cl_da
from ftfc.study.report import write_report
from ftfc.study.report.figures import DERIV_PLOT
from ftfc_fmus.common.aircraft import citation

FAILURE = {"failure_mode": 1, "failure_surface": 1, "failure_offset": -0.1, "failure_share": 0.3,
           "failure_time": 5.0}


def _state(**kw) -> CampaignState:
    return CampaignState(scenarios={"failure": "f.toml", "nominal": "n.toml"}, failure_time=5.0, reference_tau=0.5,
                         failure=FAILURE, controllers=("PI", "ANDI", "INDI"), **kw)


def test_the_expected_derivatives_follow_the_scenarios_failure(tmp_path, monkeypatch):
    """Before the fix the derivative figure and the report text used 0.28 and 0.5 whatever
    the scenario said; with offset -0.1 and share 0.3 both must say 0.3 Cl_da and
    Cl_0 + Cl_da (-0.1)."""
    import ftfc.study.report.figures as figures

    drawn = {}

    def record(out, data, tf, truth, expected):
        drawn.update(expected)
        return None

    monkeypatch.setattr(figures, "derivatives_figure", record)
    aero = citation().aero
    page = write_report(tmp_path, _state()).read_text()
    assert drawn["Cl_da"] == pytest.approx(0.3 * aero["Cl_da"], rel=1e-12)
    assert drawn["Cl_0"] == pytest.approx(aero["Cl_0"] + aero["Cl_da"] * -0.1, rel=1e-12, abs=1e-15)
    assert {"Cl_da", "Cn_da", "CY_da", "Cl_0", "Cn_0", "CY_0"} <= set(drawn) and set(drawn) & set(DERIV_PLOT)
    assert f"{0.3 * aero['Cl_da']:.4f}" in page and f"{0.5 * aero['Cl_da']:.4f}" not in page
    assert expected_cl_da(FAILURE) == pytest.approx(0.3 * aero["Cl_da"], rel=1e-12)


def test_an_empty_campaign_still_writes_a_page_and_metrics(tmp_path):
    page = write_report(tmp_path, _state()).read_text()
    assert "Handling qualities" in page and "Monitor study" in page
    assert json.loads((tmp_path / "metrics.json").read_text()) == {}
