"""Output: collective HDF5 snapshots (one file per output time) and the XDMF time series
that ties them together for ParaView. Together with :mod:`psph.parallel` this is the only
place that touches MPI-aware libraries."""
