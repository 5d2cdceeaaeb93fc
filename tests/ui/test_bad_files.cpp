// Bad files in the GUI: a malformed scene, a folder that is not a
// run, a run whose frame is truncated. Each shows a message naming the file
// and the problem; nothing changes and the window keeps working.
#include <gtest/gtest.h>

#include <QApplication>
#include <QDir>
#include <QFile>
#include <QLabel>
#include <QMessageBox>
#include <QPushButton>
#include <QSlider>
#include <QStatusBar>
#include <QTemporaryDir>
#include <QTest>
#include <QTimer>

#include "gui_test_util.h"
#include "ui/replay_dock.h"
#include "ui/run_dock.h"
#include "ui/scene_document.h"
#include "ui/simulation.h"

namespace sp::ui::test {
namespace {

QString write(const QTemporaryDir& tmp, const QString& name, const QByteArray& text) {
  const QString p = tmp.filePath(name);
  QFile f(p);
  f.open(QIODevice::WriteOnly);
  f.write(text);
  return p;
}

void truncateToHalf(const QString& path) {
  QFile f(path);
  ASSERT_TRUE(f.open(QIODevice::ReadWrite));
  ASSERT_TRUE(f.resize(f.size() / 2));
}

std::string status(MainWindow& w) { return w.statusBar()->currentMessage().toStdString(); }

// One step through the Run panel: the window still works.
void expectStepWorks(MainWindow& w) {
  auto* step = w.runDock()->findChild<QPushButton*>("step");
  ASSERT_TRUE(step);
  w.runDock()->resetRun();
  QTest::mouseClick(step, Qt::LeftButton);
  w.simulation()->sync();
  EXPECT_EQ(w.simulation()->status().steps, 1) << w.runDock()->message()->text().toStdString();
}

TEST(GuiBadFiles, MalformedScenesNameTheFileAndTheKeyAndChangeNothing) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  QTemporaryDir tmp;
  const std::string before = w->document()->scene().name;
  const QString overflow = write(tmp, "overflow.json", R"({"gravity_mps2": [0, 0, -1e999]})");
  const std::string err = w->openScene(overflow).toStdString();
  EXPECT_NE(err.find("gravity_mps2[2]"), std::string::npos) << err;
  EXPECT_NE(err.find("1.8e308"), std::string::npos) << err;
  EXPECT_NE(status(*w).find(overflow.toStdString()), std::string::npos) << status(*w);
  EXPECT_NE(status(*w).find("gravity_mps2[2]"), std::string::npos) << status(*w);

  const QString syntax = write(tmp, "syntax.json", "{\n  \"funnel\": {\"enabled\": tru}\n}\n");
  const std::string serr = w->openScene(syntax).toStdString();
  EXPECT_NE(serr.find("syntax.json:2:"), std::string::npos) << serr;
  const QString binary = write(tmp, "binary.json", QByteArray("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
  EXPECT_FALSE(w->openScene(binary).isEmpty());
  EXPECT_FALSE(w->openScene(tmp.filePath("missing.json")).isEmpty());
  EXPECT_EQ(w->document()->scene().name, before) << "a bad file must not change the scene";
  expectStepWorks(*w);
  EXPECT_EQ(w->openScene(smallScene()).toStdString(), "") << "a good scene still opens";
}

TEST(GuiBadFiles, AFolderThatIsNotARunSaysSo) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  QTemporaryDir tmp;
  const QString empty = tmp.filePath("empty");
  QDir().mkpath(empty);
  std::string err = w->openRunFolder(empty).toStdString();
  EXPECT_NE(err.find("is not a run folder"), std::string::npos) << err;
  EXPECT_NE(err.find(empty.toStdString()), std::string::npos) << err;
  EXPECT_NE(status(*w).find("is not a run folder"), std::string::npos) << status(*w);

  const QString garbage = tmp.filePath("garbage");
  QDir().mkpath(garbage);
  write(tmp, "garbage/sandpile.pvd", "this is not XML <<<");
  err = w->openRunFolder(garbage).toStdString();
  EXPECT_NE(err.find("garbage/sandpile.pvd"), std::string::npos) << err;
  EXPECT_NE(err.find("not a valid XML file"), std::string::npos) << err;

  const QString missing = tmp.filePath("missing-frame");
  QDir().mkpath(missing);
  write(tmp, "missing-frame/sandpile.pvd",
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\"><Collection>\n"
        "<DataSet timestep=\"0\" file=\"frames/frame_000000.vtu\"/>\n</Collection></VTKFile>\n");
  err = w->openRunFolder(missing).toStdString();
  EXPECT_NE(err.find("frame_000000.vtu, which does not exist"), std::string::npos) << err;
  EXPECT_FALSE(w->replayDock()->active());
  expectStepWorks(*w);
}

TEST(GuiBadFiles, ATruncatedFrameNamesTheFileAndTheOtherFramesStillShow) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  ASSERT_TRUE(w->runDock()->ensureReady());
  w->simulation()->stepBlocking(600);  // frames every 2 ms
  QTemporaryDir tmp;
  const QString dir = tmp.filePath("run");
  ASSERT_EQ(w->exportRun(dir).toStdString(), "");
  const QString second = dir + "/frames/frame_000001.vtu";
  ASSERT_TRUE(QFile::exists(second));
  truncateToHalf(second);
  ASSERT_EQ(w->openRunFolder(dir).toStdString(), "") << "frame 0 is whole: the run opens";
  const int spheres = w->viewport()->sphereCount();
  const int frames = w->replayDock()->frameCount();
  ASSERT_GT(spheres, 0);
  ASSERT_GE(frames, 3);
  w->replayDock()->slider()->setValue(1);
  EXPECT_NE(status(*w).find("frame_000001.vtu"), std::string::npos) << status(*w);
  EXPECT_NE(status(*w).find("truncated or corrupt"), std::string::npos) << status(*w);
  w->replayDock()->slider()->setValue(2);
  EXPECT_EQ(w->viewport()->sphereCount(), spheres) << "the next frame shows";
  EXPECT_NE(status(*w).find("Replay"), std::string::npos) << status(*w);

  // Frame 0 truncated: the folder does not open and the replay keeps what it had.
  truncateToHalf(dir + "/frames/frame_000000.vtu");
  const std::string err = w->openRunFolder(dir).toStdString();
  EXPECT_NE(err.find("frame_000000.vtu"), std::string::npos) << err;
  EXPECT_TRUE(w->replayDock()->active());
  EXPECT_EQ(w->replayDock()->frameCount(), frames);
}

TEST(GuiBadFiles, TheMessageBoxNamesTheFileAndTheProblem) {
  MainWindowOptions o;
  o.restoreLayout = false;
  o.errorDialogs = true;  // the real dialog, as a user sees it
  MainWindow w(o);
  w.resize(1400, 900);
  w.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&w, 10000));
  QTemporaryDir tmp;
  const QString bad = write(tmp, "s.json", R"({"gravity_mps2": [0, 0, -1e999]})");
  QString text;
  bool saved = false;
  QTimer::singleShot(300, [&] {
    auto* box = qobject_cast<QMessageBox*>(QApplication::activeModalWidget());
    if (!box) return;
    text = box->text();
    QDir().mkpath(outputDir());
    saved = box->grab().save(outputDir() + "/bad_scene_message.png");
    box->accept();
  });
  w.openScene(bad);  // returns when the box is closed
  EXPECT_TRUE(saved);
  EXPECT_TRUE(text.contains(bad)) << text.toStdString();
  EXPECT_TRUE(text.contains("gravity_mps2[2]")) << text.toStdString();
  EXPECT_TRUE(w.isVisible());
}

}  // namespace
}  // namespace sp::ui::test
