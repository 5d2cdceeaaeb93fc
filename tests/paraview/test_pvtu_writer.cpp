// io/pvtu_writer without ParaView: per-grain frames rebuild every sphere from
// orientation + child_offsets, partitioned frames are spatial blocks of whole
// grains that VTK's .pvtu reader puts back together, and --force cleans them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "io/pvtu_writer.h"
#include "io/run_writer.h"

namespace fs = std::filesystem;
using namespace sp;
using namespace sp::io;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("sandpile_pvtu_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

Vec3d rotate(const Vec4d& q, const Vec3d& v) {
  // v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
  const Vec3d u{q.x, q.y, q.z};
  const auto cross = [](const Vec3d& a, const Vec3d& b) {
    return Vec3d{a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
  };
  const Vec3d t = 2.0 * cross(u, v);
  return v + q.w * t + cross(u, t);
}

/// `grains` tetrahedral clumps (4 spheres) at random positions and
/// orientations, every third a single sphere.
Snapshot makeSnapshot(int grains, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Snapshot s;
  s.timeS = 0.125;
  s.step = 12500;
  const double k = 1 / std::sqrt(3.0), a = 150e-6;
  const Vec3d tet[4] = {{k, k, k}, {k, -k, -k}, {-k, k, -k}, {-k, -k, k}};
  for (int g = 0; g < grains; ++g) {
    s.grainId.push_back(100 + g);
    s.grainLayer.push_back(g % 3);
    s.grainRegion.push_back(g % 2);
    const Vec3d c{0.02 * u(rng), 0.005 * u(rng), 0.01 + 0.004 * u(rng)};  // longest along x
    s.grainPositionM.push_back(c);
    s.grainVelocityMps.push_back({u(rng), u(rng), u(rng)});
    s.grainAngularVelocityRadps.push_back({10 * u(rng), 10 * u(rng), 10 * u(rng)});
    Vec4d q{u(rng), u(rng), u(rng), u(rng)};
    const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
    q = {q.x / n, q.y / n, q.z / n, q.w / n};
    s.grainOrientation.push_back(q);
    const int children = g % 3 == 2 ? 1 : 4;
    for (int i = 0; i < children; ++i) {
      const Vec3d body = children == 1 ? Vec3d{0, 0, 0} : tet[i] * (a * (1 + 0.05 * u(rng)));
      s.spherePositionM.push_back(c + rotate(q, body));
      s.sphereVelocityMps.push_back(s.grainVelocityMps.back());
      s.sphereRadiusM.push_back(125e-6);
      s.sphereGrain.push_back(g);
      s.sphereForceN.push_back({0, 0, -1e-6 * i});
    }
  }
  return s;
}

const std::vector<std::array<double, 3>> kColors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};

}  // namespace

TEST(PerGrainFrame, RebuildsEverySphere) {
  const Snapshot s = makeSnapshot(30, 1);
  const fs::path d = scratch("grain");
  fs::create_directories(d);
  const std::string path = (d / "f.vtu").string();
  std::string error;
  FrameOptions opt;
  opt.perGrain = true;
  opt.force = true;
  ASSERT_TRUE(writeGrainVtu(path, s, kColors, opt, error)) << error;
  vtkNew<vtkXMLUnstructuredGridReader> r;
  r->SetFileName(path.c_str());
  r->Update();
  vtkUnstructuredGrid* g = r->GetOutput();
  ASSERT_EQ(g->GetNumberOfPoints(), 30);
  vtkPointData* pd = g->GetPointData();
  for (const char* name : {"grain_id", "layer", "color", "region", "radius", "velocity", "angular_velocity",
                           "orientation", "child_count", "child_offsets", "force"})
    ASSERT_NE(pd->GetArray(name), nullptr) << name;
  EXPECT_EQ(pd->GetArray("child_offsets")->GetNumberOfComponents(), 12);
  const double scale = g->GetFieldData()->GetArray("CHILD_OFFSET_SCALE")->GetTuple1(0);
  EXPECT_EQ(g->GetFieldData()->GetArray("SPHERES")->GetTuple1(0), double(s.spherePositionM.size()));
  size_t sphere = 0;
  for (vtkIdType i = 0; i < 30; ++i) {
    EXPECT_EQ(pd->GetArray("grain_id")->GetTuple1(i), 100 + i);
    const int children = int(pd->GetArray("child_count")->GetTuple1(i));
    EXPECT_EQ(children, i % 3 == 2 ? 1 : 4);
    double c[3], q[4];
    g->GetPoint(i, c);
    pd->GetArray("orientation")->GetTuple(i, q);
    for (int k = 0; k < children; ++k, ++sphere) {
      const Vec3d body{pd->GetArray("child_offsets")->GetComponent(i, 3 * k) * scale,
                       pd->GetArray("child_offsets")->GetComponent(i, 3 * k + 1) * scale,
                       pd->GetArray("child_offsets")->GetComponent(i, 3 * k + 2) * scale};
      const Vec3d p = Vec3d{c[0], c[1], c[2]} + rotate({q[0], q[1], q[2], q[3]}, body);
      EXPECT_LT(length(p - s.spherePositionM[sphere]), 1e-8) << "grain " << i << " child " << k;
    }
    EXPECT_NEAR(pd->GetArray("force")->GetComponent(i, 2), children == 4 ? -6e-6 : 0.0, 1e-12);
  }
  EXPECT_EQ(sphere, s.spherePositionM.size());
  fs::remove_all(d);
}

TEST(Partitions, SpatialBlocksOfWholeGrains) {
  const Snapshot s = makeSnapshot(60, 2);
  const std::vector<int> piece = partitionGrains(s, 4);
  std::vector<size_t> spheres(4, 0);
  std::vector<double> lo(4, 1e9), hi(4, -1e9);
  for (size_t i = 0; i < s.sphereGrain.size(); ++i) ++spheres[size_t(piece[size_t(s.sphereGrain[i])])];
  for (size_t g = 0; g < piece.size(); ++g) {
    lo[size_t(piece[g])] = std::min(lo[size_t(piece[g])], s.grainPositionM[g].x);
    hi[size_t(piece[g])] = std::max(hi[size_t(piece[g])], s.grainPositionM[g].x);
  }
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(double(spheres[size_t(k)]), s.sphereGrain.size() / 4.0, 4.0) << "piece " << k;
    if (k > 0) {
      EXPECT_LE(hi[size_t(k - 1)], lo[size_t(k)]) << "pieces overlap along x";
    }
  }
  const Snapshot p1 = selectPiece(s, piece, 1);
  EXPECT_EQ(p1.spherePositionM.size(), spheres[1]);
  for (int g : p1.sphereGrain) EXPECT_LT(size_t(g), p1.grainId.size());
}

TEST(Partitions, RunFolderWritesPvtuSeries) {
  const fs::path d = scratch("run");
  std::string error;
  auto run = RunFolder::create(d.string(), false, error);
  ASSERT_TRUE(run) << error;
  const Snapshot s = makeSnapshot(40, 3);
  for (bool perGrain : {false, true}) {
    FrameOptions opt;
    opt.partitions = 3;
    opt.perGrain = perGrain;
    const std::string path = run->writeFrame(s, kColors, opt);
    EXPECT_EQ(fs::path(path).extension(), ".pvtu");
    vtkNew<vtkXMLPUnstructuredGridReader> r;
    r->SetFileName(path.c_str());
    r->Update();
    EXPECT_EQ(r->GetNumberOfPieces(), 3);
    EXPECT_EQ(r->GetOutput()->GetNumberOfPoints(),
              vtkIdType(perGrain ? s.grainId.size() : s.spherePositionM.size()));
    for (const char* name : {"grain_id", "layer", "color", "radius", "velocity"})
      EXPECT_NE(r->GetOutput()->GetPointData()->GetArray(name), nullptr) << name;
  }
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(fs::exists(d / "frames" / ("frame_000001_" + std::to_string(k) + ".vtu")));
  FrameOptions bad;
  bad.partitions = 0;
  EXPECT_THROW(run->writeFrame(s, kColors, bad), std::runtime_error);
  // --force removes the .pvtu files and their pieces.
  auto again = RunFolder::create(d.string(), true, error);
  ASSERT_TRUE(again) << error;
  EXPECT_TRUE(fs::is_empty(d / "frames"));
  fs::remove_all(d);
}
