#pragma once
// Shared helpers of the GUI tests: a main window on a small scene, shown
// under the test's Xvfb, with its viewport's GL context up.
#include <QApplication>
#include <QElapsedTimer>
#include <QString>
#include <QTest>
#include <memory>

#include "ui/main_window.h"
#include "ui/viewport.h"

namespace sp::ui::test {

inline QString sourcePath(const QString& rel) { return QString(SANDPILE_SOURCE_DIR) + "/" + rel; }
inline QString smallScene() { return sourcePath("tests/ui/scenes/small_funnel.json"); }
inline QString outputDir() { return QString(SANDPILE_TEST_OUTPUT_DIR); }

/// A window (no saved layout, no dialogs) with `scene` loaded (empty: the default scene), shown and GL-ready.
inline std::unique_ptr<MainWindow> makeWindow(const QString& scene = smallScene()) {
  MainWindowOptions o;
  o.restoreLayout = false;
  o.errorDialogs = false;
  auto w = std::make_unique<MainWindow>(o);
  if (!scene.isEmpty() && !w->openScene(scene).isEmpty()) return nullptr;
  w->resize(1400, 900);
  w->show();
  if (!QTest::qWaitForWindowExposed(w.get(), 10000)) return nullptr;
  QElapsedTimer t;
  t.start();
  while (w->viewport()->glRenderer().isEmpty() && t.elapsed() < 10000) QTest::qWait(20);
  if (w->viewport()->glRenderer().isEmpty()) return nullptr;
  return w;
}

}  // namespace sp::ui::test
