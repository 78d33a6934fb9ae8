"""Studies over many runs: the campaign of seed 000 and what it is made of.

- ``campaign``: ``ftfc campaign``, its stages and settings;
- ``jobs``: the kinds of job a worker runs (a scenario run, an offline re-identification, a
  Monte Carlo run) as small dataclasses;
- ``executor``: local processes or a Dask cluster;
- ``monitor_study``: the forgetting-factor x monitor comparison of seed 000 section 3;
- ``metrics``: the handling metrics of one run;
- ``report``: the HTML report (figures, tables, the generated reading).
"""
