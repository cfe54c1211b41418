# The STEP form of each OCC model (then gzip -9 -n each .stp). Run from the repository root:
#   ~/.venv-anchor/bin/python data/models/occ/to_step.py bottle bracket carbody holeplate knob
import sys, time
from OCP.IGESControl import IGESControl_Reader
from OCP.STEPControl import STEPControl_Writer, STEPControl_AsIs
from OCP.IFSelect import IFSelect_RetDone
for name in sys.argv[1:]:
    src = f"data/models/occ/{name}.igs"
    r = IGESControl_Reader()
    assert r.ReadFile(src) == IFSelect_RetDone
    r.TransferRoots()
    shape = r.OneShape()
    w = STEPControl_Writer()
    w.Transfer(shape, STEPControl_AsIs)
    assert w.Write(f"data/models/occ/{name}.stp") == IFSelect_RetDone
    print(name, "ok")
