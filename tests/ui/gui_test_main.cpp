// main() of the GUI tests: GoogleTest with a QApplication (made after the
// default GL format is set: VTK needs a core profile >= 3.2). Listing tests
// needs no display, so no QApplication is made for it.
#include <gtest/gtest.h>

#include <QApplication>
#include <QStandardPaths>
#include <QSurfaceFormat>
#include <cstring>
#include <memory>

#include "ui/surface_format.h"

int main(int argc, char** argv) {
  bool listing = false;  // before InitGoogleTest, which removes the gtest flags from argv
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], "--gtest_list_tests", 18) == 0) listing = true;
  ::testing::InitGoogleTest(&argc, argv);
  if (listing) return RUN_ALL_TESTS();
  sp::ui::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  QApplication::setOrganizationName("SandpileTests");
  QApplication::setApplicationName("sandpile-gui-tests");
  QStandardPaths::setTestModeEnabled(true);  // QSettings go to a test location
  return RUN_ALL_TESTS();
}
