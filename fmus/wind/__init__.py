"""Wind.fmu: mean wind, Dryden turbulence, discrete and seed-003 gusts, microburst shear."""
