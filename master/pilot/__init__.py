"""The master-side pilot: what flies the aircraft in a scenario.

- ``program``: one program per pilot signal (p_ref, q_ref, beta_ref, thrust) and the
  :class:`Pilot` that evaluates them at every communication point;
- ``tables``: piecewise-linear time tables;
- ``segments``: the segment schedule (stick, doublet/3211 excitation, wings level, turns,
  hands off) and the closed-loop pilot's gains;
- ``parse``: reading both forms from a scenario file.
"""

from .parse import program_from_spec, segments_from_spec
from .program import ANGLE_SIGNALS, SIGNALS, Constant, HoldSignal, Pilot, Program, default_programs
from .segments import GAINS, PilotGains, SegmentSchedule
from .tables import Table

__all__ = ["ANGLE_SIGNALS", "GAINS", "SIGNALS", "Constant", "HoldSignal", "Pilot", "PilotGains", "Program",
           "SegmentSchedule", "Table", "default_programs", "program_from_spec", "segments_from_spec"]
