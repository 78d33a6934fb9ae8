"""Write tests/data/still_air_golden.json: the airframe model's states and outputs over a
manoeuvre, from the model before wind inputs existed (commit 65016a2).

Run from the repository root at that commit (or with that fmus/airframe/model.py):
    python tests/data/make_still_air_golden.py
tests/test_wind.py replays the same manoeuvre with every wind input zero and asserts the
floats are bit-identical (floats stored as hex strings, exact).
"""

from __future__ import annotations

import json
from pathlib import Path

from ftfc_fmus.airframe.model import AirframeModel
from ftfc_fmus.airframe.trim import trim

STEPS = 600
DT = 0.01
KEEP_EVERY = 20
"""Steps whose states and outputs are stored (every 20th, to keep the file small)."""


def manoeuvre(k: int, de_trim: float) -> tuple[float, float, float]:
    """Elevator, aileron and rudder [rad] of step k: doublets on all three axes."""
    t = k * DT
    de = de_trim + (0.02 if 0.5 <= t < 1.5 else -0.02 if 1.5 <= t < 2.5 else 0.0)
    da = 0.03 if 2.0 <= t < 3.0 else 0.0
    dr = -0.02 if 3.5 <= t < 4.5 else 0.0
    return de, da, dr


def run() -> dict[str, list[list[str]]]:
    """States and outputs after every KEEP_EVERY-th step (hex floats)."""
    model = AirframeModel()
    t = trim(model, 2000.0, 90.0)
    x = t.state(0.3)
    states, outputs = [], []
    for k in range(STEPS):
        de, da, dr = manoeuvre(k, t.de)
        x = model.step(x, de, da, dr, t.thrust, DT, 2)
        if k % KEEP_EVERY == KEEP_EVERY - 1:
            states.append([v.hex() for v in x])
            outputs.append([float(v).hex() for v in model.output_values(x, de, da, dr, t.thrust)])
    return {"states": states, "outputs": outputs}


if __name__ == "__main__":
    out = Path(__file__).with_name("still_air_golden.json")
    out.write_text(json.dumps(run()))
    print(f"wrote {out}")
