"""Opens a segsweep snapshots.xdmf with ParaView's own XDMF 3 reader, as a user
would (File > Open), and checks every time step. Run with pvbatch:

    pvbatch --force-offscreen-rendering check_snapshots_paraview.py snapshots.xdmf FRAMES PARTICLES

Prints "paraview read N frames" and exits 0 when all agrees.
"""
import sys

from paraview import servermanager
from paraview.simple import OpenDataFile, Xdmf3ReaderS, Xdmf3ReaderT


def fail(message):
    print("check_snapshots_paraview: " + message)
    sys.exit(1)


index, frames, particles = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
default = OpenDataFile(index)  # what File > Open picks
if default is None:
    fail("ParaView found no reader for " + index)
readers = [default, Xdmf3ReaderT(FileName=[index]), Xdmf3ReaderS(FileName=[index])]
for reader in readers:
    name = reader.GetXMLName()
    times = list(reader.TimestepValues) if reader.TimestepValues else []
    if len(times) != frames:
        fail(f"{name}: {len(times)} time steps {times}, expected {frames}")
    previous_z = None
    for t in times:
        reader.UpdatePipeline(t)
        data = servermanager.Fetch(reader)
        if data.IsA("vtkCompositeDataSet"):  # a collection may come as blocks
            it = data.NewIterator()
            it.InitTraversal()
            data = it.GetCurrentDataObject()
        if data.GetNumberOfPoints() != particles:
            fail(f"{name}, t = {t}: {data.GetNumberOfPoints()} points, expected {particles}")
        if data.GetNumberOfCells() != particles:
            fail(f"{name}, t = {t}: {data.GetNumberOfCells()} cells, expected one vertex per particle")
        pd = data.GetPointData()
        for array_name, components in (("radius", 1), ("velocity", 3), ("height", 1), ("intruder", 1), ("id", 1)):
            array = pd.GetArray(array_name)
            if array is None:
                fail(f"{name}, t = {t}: point array {array_name} missing")
            if array.GetNumberOfComponents() != components or array.GetNumberOfTuples() != particles:
                fail(f"{name}, t = {t}: {array_name} has {array.GetNumberOfTuples()} x "
                     f"{array.GetNumberOfComponents()} values")
        intruders = sum(pd.GetArray("intruder").GetValue(i) for i in range(particles))
        if intruders < 1:
            fail(f"{name}, t = {t}: no intruder flagged")
        z = [data.GetPoint(i)[2] for i in range(particles)]
        if previous_z is not None and z == previous_z:
            fail(f"{name}, t = {t}: the same positions as the previous step (geometry not read per frame)")
        previous_z = z
    print(f"{name}: {frames} time steps {times}")
print(f"paraview read {frames} frames of {particles} particles with {len(readers)} readers")
