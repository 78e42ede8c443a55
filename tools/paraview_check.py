"""Open a run's XDMF series with ParaView itself, step through every time, check the
particle counts against the run's diagnostics, and render the last step to a PNG.

    xvfb-run -a pvbatch tools/paraview_check.py OUT_DIR [PNG]

OUT_DIR is a run's output directory (``fields.xdmf`` and ``diagnostics.csv``). Prints
one line per time and exits non-zero if a count differs or a time is missing.
"""

import csv
import os
import sys
from pathlib import Path

from paraview import servermanager
from paraview.simple import (ColorBy, GetActiveViewOrCreate, Render, SaveScreenshot, Show,
                             XDMFReader)

out = Path(sys.argv[1])
png = sys.argv[2] if len(sys.argv) > 2 else str(out / "paraview_last.png")
with open(out / "diagnostics.csv") as f:
    live_at = {round(float(r["time"]), 12): int(r["n_interior"]) + int(r["n_wall"])
               + int(r["n_surface"]) for r in csv.DictReader(f)}
reader = XDMFReader(FileNames=[str(out / "fields.xdmf")])
reader.UpdatePipelineInformation()
times = list(reader.TimestepValues) if reader.TimestepValues else [0.0]
failures = 0
for t in times:
    reader.UpdatePipeline(t)
    data = servermanager.Fetch(reader)
    n = data.GetNumberOfPoints()
    expected = live_at.get(round(t, 12))
    if t == 0.0 and expected is None:
        expected = n  # t = 0 is before the first diagnostics row
    ok = expected == n
    failures += not ok
    print(f"t = {t:.6e} s: {n} particles (diagnostics: {expected}) {'ok' if ok else 'MISMATCH'}")
view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [800, 600]
view.ViewTime = times[-1]
display = Show(reader, view)
ColorBy(display, ("POINTS", "temperature"))
display.RescaleTransferFunctionToDataRange(True)
view.CameraPosition = [-3e-4, -4e-4, 3e-4]
view.CameraFocalPoint = [5e-5, 1e-4, 7.5e-5]
view.CameraViewUp = [0, 0, 1]
view.ResetCamera()
Render(view)
SaveScreenshot(png, view)
print(f"{len(times)} times, {failures} mismatches; rendered {png}", flush=True)
sys.stdout.flush()
# leave without ParaView's OpenGL teardown, which raises an X error under xvfb
os._exit(1 if failures or len(times) < 2 else 0)
