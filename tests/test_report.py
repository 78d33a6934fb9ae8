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


# ---------------------------------------------------------------- the Failure detection section

DATA = __import__("pathlib").Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="module")
def detection_campaign(fmu_dir, tmp_path_factory):
    """The campaign's detection stage on its own (no other stage run): one 35 s nominal
    flight and one 35 s aileron hardover flight, on two local processes."""
    from ftfc.study.campaign import Campaign, CampaignSettings, DetectionSettings, identifier_parameters
    from ftfc.study.executor import LocalExecutor

    out = tmp_path_factory.mktemp("campaign-detection")
    settings = CampaignSettings(failure_scenario=DATA / "short_failure.toml",
                                nominal_scenario=DATA / "short_nominal.toml", fmu_dir=fmu_dir,
                                detection=DetectionSettings(flights=1, per_case=1, duration=35.0,
                                                            cases=("hardover-aileron",)))
    with LocalExecutor(2) as ex:
        campaign = Campaign(out, settings, ex, log=lambda m: None)
        campaign.identifier = identifier_parameters(2, 0.995)      # as if the monitor study selected it
        campaign.detection_study()
    return out, campaign.state


def _row(cells: list[str]) -> str:
    return "<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"


def _expected_alarm_row(records: list[dict]) -> list[str]:
    """The still-air false-alarm row recomputed by hand from the stored records."""
    from ftfc_fmus.common.contract import CHANNELS

    hours = sum(r["failure_time"] if r["failure_time"] is not None else r["duration"] for r in records) / 3600.0
    counts = {c: sum(1 for r in records for t in r["resets"][c]
                     if r["failure_time"] is None or t <= r["failure_time"]) for c in CHANNELS}
    seeds = sorted(r["seed"] for r in records)
    return (["still", f"{hours:.3f}", str(len(records)), ", ".join(str(s) for s in seeds), str(sum(counts.values()))]
            + [f"{counts[c] / hours:.1f}" for c in CHANNELS] + [f"{sum(counts.values()) / hours:.1f}"])


def test_campaign_detection_stage_writes_a_section_whose_numbers_come_from_the_records(detection_campaign):
    out, state = detection_campaign
    folder = out / "detection"
    assert state.detection == str(folder) and not state.failed
    for name in ("records.json", "summary.json", "tradeoff.json", "tradeoff.png"):
        assert (folder / name).is_file(), name
    records = json.loads((folder / "records.json").read_text())
    assert sorted(r["case"] or "" for r in records) == ["", "hardover-aileron"]
    # flown with the selected monitor and forgetting factor, the identifier's defaults otherwise
    # (not the failure scenario's calibration times)
    flown = json.loads((folder / "summary.json").read_text())["identifier"]
    assert flown == {"monitor": 2, **{f"lambda_{c}": 0.995 for c in "XYZLMN"}}
    page = write_report(out, state).read_text()
    assert "<h2>Failure detection</h2>" in page and "monitor = 2" in page
    assert _row(_expected_alarm_row(records)) in page
    hard = next(r for r in records if r["case"] == "hardover-aileron")
    delay = min(t for ts in hard["resets"].values() for t in ts if t > hard["failure_time"]) - hard["failure_time"]
    assert f"<td>hardover-aileron</td><td>1</td><td>1</td><td>100%</td><td>{delay:.2f}</td>" in page
    assert "src='fig_detection_tradeoff.png'" in page and (out / "fig_detection_tradeoff.png").stat().st_size > 10_000
    rows = json.loads((folder / "tradeoff.json").read_text())
    for r in rows:   # the trade-off table shows the stored points
        assert f"<td>{r['false_alarms_per_hour_target']:g}</td><td>{r['false_alarms_per_hour']:.1f}</td>" in page

    # recomputed from records.json, not copied from summary.json: an extra X reset before
    # the failure of the hardover flight shows up in the table
    stored = json.loads((folder / "summary.json").read_text())["false_alarms"]["still"]["counts"]
    hard["resets"]["X"] = sorted(hard["resets"]["X"] + [10.0])
    (folder / "records.json").write_text(json.dumps(records))
    page = write_report(out, state).read_text()
    row = _expected_alarm_row(records)
    assert int(row[4]) == sum(stored.values()) + 1 and _row(row) in page


def test_ftfc_report_adds_an_existing_detection_folder(detection_campaign, tmp_path, capsys):
    from ftfc.cli import main

    out, _ = detection_campaign
    campaign = tmp_path / "campaign"
    campaign.mkdir()
    (campaign / "campaign.json").write_text(json.dumps(_state().to_json()))
    assert main(["report", str(campaign), "--detection", str(out / "detection")]) == 0
    page = (campaign / "index.html").read_text()
    assert "<h2>Failure detection</h2>" in page and (campaign / "fig_detection_tradeoff.png").is_file()
    assert json.loads((campaign / "campaign.json").read_text())["detection"] == str(out / "detection")
    assert main(["report", str(campaign)]) == 0       # recorded: the section stays
    assert "<h2>Failure detection</h2>" in (campaign / "index.html").read_text()
    capsys.readouterr()


@pytest.mark.parametrize("make, message", ids=["no-folder", "missing-files", "bad-json", "bad-record"], argvalues=[
    (lambda d: None, "no such folder"),
    (lambda d: d.mkdir() or (d / "records.json").write_text("[]"), "missing summary.json, tradeoff.json"),
    (lambda d: d.mkdir() or [(d / n).write_text("{") for n in ("records.json", "summary.json", "tradeoff.json")],
     "records.json: not a readable JSON file"),
    (lambda d: d.mkdir() or [(d / n).write_text(t) for n, t in
                             (("records.json", '[{"seed": 1}]'), ("summary.json", "{}"), ("tradeoff.json", "[]"))],
     "record 0 has no 'name'"),
])
def test_a_bad_detection_folder_is_a_one_line_error_naming_it(tmp_path, capsys, make, message):
    from ftfc.cli import main

    campaign = tmp_path / "campaign"
    campaign.mkdir()
    (campaign / "campaign.json").write_text(json.dumps(_state().to_json()))
    bad = tmp_path / "det"
    make(bad)
    assert main(["report", str(campaign), "--detection", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0] and message in err[0], err
    assert not (campaign / "index.html").exists()


def test_campaign_checks_the_detection_options_before_running(tmp_path, capsys):
    from ftfc.cli import main

    missing = tmp_path / "nope"
    assert main(["campaign", "--out", str(tmp_path / "c"), "--detection-dir", str(missing)]) == 2
    assert str(missing) in capsys.readouterr().err
    assert not (tmp_path / "c").exists()
    assert main(["campaign", "--out", str(tmp_path / "c"), "--detection-per-case", "1"]) == 2
    assert "--detection-flights" in capsys.readouterr().err
    assert main(["campaign", "--out", str(tmp_path / "c"), "--detection-flights", "0",
                 "--detection-per-case", "0"]) == 2
    assert "at least one flight" in capsys.readouterr().err
    assert main(["report", str(tmp_path)]) == 2
    assert "campaign.json: no such file" in capsys.readouterr().err
