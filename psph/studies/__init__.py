"""Studies over the cases, shared by ``python -m psph`` users, the tests and the scripts
under ``benchmarks/`` and ``studies/``: verification against known answers
(:mod:`.verification`, :mod:`.closed_forms`), rank-count comparisons (:mod:`.compare`),
long-run bounds (:mod:`.boundedness`), the validity bar of laser runs (:mod:`.validity`),
eigenvalue analyses (:mod:`.spectra`), the analysis behind the docs
(:mod:`.convergence`), the results' CSVs (:mod:`.results`), the seed's tables
(:mod:`.seed`), ``mpirun``'s environment (:mod:`.launch`) and the docs builder
(:mod:`.pages`)."""
