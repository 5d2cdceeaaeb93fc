#pragma once
// Reading a run folder's VTK files back (the GUI's replay, the tests of
// killed and mutated runs): sandpile.pvd and frames/*.vtu. Every way a file
// can be bad (missing, truncated, not XML, not ours, non-finite numbers) is an
// error message naming the file and the problem, never an exception.
#include <string>
#include <vector>

#include <vtkSmartPointer.h>

class vtkUnstructuredGrid;

namespace sp::io {

struct PvdFrame {
  double timeS = 0;
  std::string file;  // as listed: relative to the .pvd's folder
};

/// The DataSet entries of a ParaView collection, in file order. Returns false
/// and sets `error` ("PATH: problem") when the file cannot be read, is not a
/// VTKFile of type Collection, or an entry lacks a finite timestep or a file.
bool readPvd(const std::string& path, std::vector<PvdFrame>& frames, std::string& error);

/// A frame written by io/vtk_output (one .vtu). Returns null and sets `error`
/// ("PATH: problem") when VTK reports any error reading it (a truncated or
/// corrupt file) or when a point coordinate or a point-data value is not
/// finite. A frame without points (every grain left the domain) is valid.
vtkSmartPointer<vtkUnstructuredGrid> readVtuFrame(const std::string& path, std::string& error);

}  // namespace sp::io
