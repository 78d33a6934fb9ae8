"""FMUs extracted once per file version and process (ftfc.fmu_folders), and nothing left
behind when the process ends."""

from __future__ import annotations

import multiprocessing
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
from ftfc import fmu_folders
from ftfc.cosim import CoSimulation
from ftfc.ssp import Component, System


def _system(fmu_dir: Path) -> System:
    return System("two", {"airframe": Component("airframe", fmu_dir / "Airframe.fmu"),
                          "actuators": Component("actuators", fmu_dir / "Actuators.fmu")}, [])


def _fly(system: System) -> np.ndarray:
    with CoSimulation(system) as sim:
        sim.initialize()
        results = sim.run(0.5)
    return np.asarray(results.data)


def test_flights_in_turn_share_the_extracted_folders_and_fly_alike(fmu_dir, monkeypatch):
    extracted = []
    real_extract = fmu_folders.extract
    monkeypatch.setattr(fmu_folders, "extract", lambda path, unzipdir: extracted.append(path)
                        or real_extract(path, unzipdir=unzipdir))
    fmu_folders.remove_folders()           # what earlier tests of this process extracted
    system = _system(fmu_dir)
    first, second = _fly(system), _fly(system)
    assert np.array_equal(first, second)
    assert sorted(Path(p).name for p in extracted) == ["Actuators.fmu", "Airframe.fmu"]   # once each


def test_a_changed_fmu_file_is_extracted_again(fmu_dir, tmp_path):
    copy = tmp_path / "Airframe.fmu"
    shutil.copy2(fmu_dir / "Airframe.fmu", copy)
    folder = fmu_folders.extracted_folder(copy)
    assert fmu_folders.extracted_folder(copy) == folder
    os.utime(copy, ns=(0, copy.stat().st_mtime_ns + 10**9))        # rebuilt: another version
    again = fmu_folders.extracted_folder(copy)
    assert again != folder and (Path(again) / "modelDescription.xml").is_file()


SCRIPT = """
import sys
from pathlib import Path
from ftfc import fmu_folders
folder = fmu_folders.extracted_folder(Path(sys.argv[1]))
print(Path(folder).parent)
"""


def test_a_process_leaves_no_folder_when_it_ends(fmu_dir):
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(fmu_dir / "Actuators.fmu")], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    root = Path(done.stdout.strip())
    assert root.name.startswith("ftfc-fmus-") and not root.exists()


def _extract_in_worker(path: str) -> str:
    return str(Path(fmu_folders.extracted_folder(Path(path))).parent)


def test_a_forked_worker_has_its_own_root_and_removes_it_at_its_end(fmu_dir):
    ours = Path(fmu_folders.extracted_folder(fmu_dir / "Actuators.fmu")).parent
    with multiprocessing.get_context("fork").Pool(1) as pool:
        theirs = Path(pool.apply(_extract_in_worker, (str(fmu_dir / "Actuators.fmu"),)))
        assert theirs != ours and theirs.is_dir()
        pool.close()
        pool.join()
    assert not theirs.exists() and ours.is_dir()
