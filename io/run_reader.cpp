#include "io/run_reader.h"

#include <cmath>
#include <filesystem>
#include <string>

#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLDataParser.h>
#include <vtkXMLUnstructuredGridReader.h>

namespace sp::io {

namespace {

// Collects the first error a VTK object reports (instead of VTK printing it).
class ErrorCollector : public vtkCommand {
 public:
  static ErrorCollector* New() { return new ErrorCollector; }
  void Execute(vtkObject*, unsigned long, void* callData) override {
    if (!message.empty()) return;
    message = callData ? static_cast<const char*>(callData) : "unknown VTK error";
    // VTK's text starts with "ERROR: In /path/file.cxx, line N\nvtkClass (0x...): "; keep what follows.
    const auto colon = message.find("): ");
    if (colon != std::string::npos) message = message.substr(colon + 3);
    while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  }
  std::string message;
};

bool regularFile(const std::string& path, std::string& error) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    error = path + ": does not exist";
    return false;
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    error = path + ": is not a regular file";
    return false;
  }
  return true;
}

// "" if every value is finite, else the array's name.
std::string nonFinite(vtkDataArray* a) {
  if (!a) return {};
  const vtkIdType n = a->GetNumberOfTuples();
  const int c = a->GetNumberOfComponents();
  for (vtkIdType i = 0; i < n; ++i)
    for (int k = 0; k < c; ++k)
      if (!std::isfinite(a->GetComponent(i, k))) return a->GetName() ? a->GetName() : "(unnamed)";
  return {};
}

}  // namespace

bool readPvd(const std::string& path, std::vector<PvdFrame>& frames, std::string& error) {
  frames.clear();
  if (!regularFile(path, error)) return false;
  auto parser = vtkSmartPointer<vtkXMLDataParser>::New();
  auto errors = vtkSmartPointer<ErrorCollector>::New();
  parser->AddObserver(vtkCommand::ErrorEvent, errors);
  parser->SetFileName(path.c_str());
  if (!parser->Parse() || !errors->message.empty()) {
    error = path + ": not a valid XML file (" + (errors->message.empty() ? "parse error" : errors->message) + ")";
    return false;
  }
  vtkXMLDataElement* root = parser->GetRootElement();
  const char* type = root ? root->GetAttribute("type") : nullptr;
  if (!root || std::string(root->GetName() ? root->GetName() : "") != "VTKFile" || !type || std::string(type) != "Collection") {
    error = path + ": not a ParaView collection (<VTKFile type=\"Collection\">)";
    return false;
  }
  vtkXMLDataElement* collection = root->FindNestedElementWithName("Collection");
  if (!collection) {
    error = path + ": has no <Collection> element";
    return false;
  }
  for (int i = 0; i < collection->GetNumberOfNestedElements(); ++i) {
    vtkXMLDataElement* e = collection->GetNestedElement(i);
    if (std::string(e->GetName() ? e->GetName() : "") != "DataSet") continue;
    const char* t = e->GetAttribute("timestep");
    const char* f = e->GetAttribute("file");
    PvdFrame frame;
    bool ok = t != nullptr && f != nullptr && *f != '\0';
    if (ok) {
      try {
        size_t used = 0;
        frame.timeS = std::stod(t, &used);
        ok = used == std::string(t).size() && std::isfinite(frame.timeS);
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok) {
      error = path + ": DataSet " + std::to_string(frames.size() + 1) + " lacks a finite timestep or a file";
      frames.clear();
      return false;
    }
    frame.file = f;
    frames.push_back(frame);
  }
  return true;
}

vtkSmartPointer<vtkUnstructuredGrid> readVtuFrame(const std::string& path, std::string& error) {
  if (!regularFile(path, error)) return nullptr;
  auto reader = vtkSmartPointer<vtkXMLUnstructuredGridReader>::New();
  auto errors = vtkSmartPointer<ErrorCollector>::New();
  reader->AddObserver(vtkCommand::ErrorEvent, errors);
  if (!reader->CanReadFile(path.c_str())) {
    error = path + ": not a VTK XML unstructured grid (.vtu)";
    return nullptr;
  }
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  if (!errors->message.empty() || reader->GetErrorCode() != 0 || !grid) {
    error = path + ": unreadable, truncated or corrupt (" + (errors->message.empty() ? "VTK read error" : errors->message) + ")";
    return nullptr;
  }
  // No points is a valid frame: every grain has left the domain.
  if (grid->GetPoints() && !nonFinite(grid->GetPoints()->GetData()).empty()) {
    error = path + ": a point coordinate is not finite";
    return nullptr;
  }
  vtkPointData* pd = grid->GetPointData();
  for (int i = 0; i < pd->GetNumberOfArrays(); ++i) {
    const std::string bad = nonFinite(pd->GetArray(i));
    if (!bad.empty()) {
      error = path + ": the point array '" + bad + "' holds a value that is not finite";
      return nullptr;
    }
  }
  return grid;
}

}  // namespace sp::io
