"""Studies over the cases, shared by ``python -m psph`` users, the tests and the scripts
under ``run/``: verification against known answers (:mod:`.verification`), rank-count
comparisons (:mod:`.compare`), long-run bounds (:mod:`.boundedness`), the validity bar
of laser runs (:mod:`.validity`) and eigenvalue analyses (:mod:`.spectra`)."""
