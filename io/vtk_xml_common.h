#pragma once
// What every VTK XML file of ours shares: the writer settings (appended raw
// binary, zlib, UInt64 headers), the atomic temp-then-rename write, and
// named data arrays. Internal to io/.
#include <vtkNew.h>
#include <vtkType.h>

#include <filesystem>
#include <string>

#include "io/atomic_file.h"

namespace sp::io::detail {

template <class Writer>
bool writeVtkXmlAtomically(Writer* writer, const std::string& path, std::string& error) {
  const std::string tmp = temporaryPathFor(path);
  writer->SetFileName(tmp.c_str());
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  writer->SetCompressorTypeToZLib();
  writer->SetHeaderTypeToUInt64();
  const int ok = writer->Write();
  if (!ok || writer->GetErrorCode() != 0) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    error = "cannot write " + path + " (VTK writer failed)";
    return false;
  }
  return commitTemporary(tmp, path, error);
}

template <class Array>
vtkNew<Array> namedArray(const char* name, int components, vtkIdType tuples) {
  vtkNew<Array> a;
  a->SetName(name);
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(tuples);
  return a;
}

}  // namespace sp::io::detail
