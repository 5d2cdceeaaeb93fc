// sandpile-gui: the Qt6 desktop app (docs/gui.md).
//   sandpile-gui [SCENE.json]
//   sandpile-gui --screenshot out.png --steps N [--viewport-only] [SCENE.json]
// The screenshot mode renders after N steps, writes the PNG and exits (0 ok,
// 2 bad input, 1 anything else); regression tests and scripts use it.
#include <QApplication>
#include <QCommandLineParser>
#include <QElapsedTimer>
#include <QSlider>
#include <QSurfaceFormat>
#include <algorithm>
#include <cstdio>
#include <functional>

#include <QComboBox>

#include "ui/avalanche_dock.h"
#include "ui/main_window.h"
#include "ui/replay_dock.h"
#include "ui/run_dock.h"
#include "ui/simulation.h"
#include "ui/spectra_dock.h"
#include "ui/surface_format.h"
#include "ui/viewport.h"

namespace {

bool waitFor(const std::function<bool()>& done, int ms) {
  QElapsedTimer t;
  t.start();
  while (!done()) {
    if (t.elapsed() > ms) return false;
    QApplication::processEvents(QEventLoop::AllEvents, 20);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  sp::ui::setDefaultSurfaceFormat();  // before the QApplication: VTK needs a core profile >= 3.2
  QApplication app(argc, argv);
  QApplication::setOrganizationName("Sandpile");
  QApplication::setApplicationName("sandpile-gui");
  QApplication::setApplicationVersion(SANDPILE_GUI_VERSION);

  QCommandLineParser parser;
  parser.setApplicationDescription("Sandpile: DEM sand-pile simulator, desktop app.");
  parser.addHelpOption();
  parser.addVersionOption();
  parser.addPositionalArgument("scene", "Scene JSON file (default: the built-in funnel scene).", "[SCENE.json]");
  QCommandLineOption shot("screenshot", "Render after --steps steps, write the PNG and exit.", "out.png");
  QCommandLineOption steps("steps", "Integration steps before the screenshot (default 0: the initial fill).", "N", "0");
  QCommandLineOption viewportOnly("viewport-only", "Screenshot of the 3D viewport only (default: the whole window).");
  QCommandLineOption size("size", "Window size in screenshot mode (default 1400x900).", "WxH", "1400x900");
  QCommandLineOption colour("colour-by", "Grain colours: layer, speed or region.", "mode", "layer");
  QCommandLineOption fps("measure-fps", "After the steps, render N frames of a turning camera and print the frame rate.", "N");
  QCommandLineOption replay("replay", "Open a run folder for replay at start.", "DIR");
  QCommandLineOption splatsOpt("splats", "Screenshot with the sphere splats used while dragging (large scenes).");
  QCommandLineOption spectraOpt("spectra", "Compute the Spectra panel before the screenshot.");
  QCommandLineOption frameOpt("frame", "With --replay: show frame K (-1: the last).", "K", "0");
  QCommandLineOption noRestore("no-restore", "Do not restore the saved dock layout.");
  QCommandLineOption avalanchesOpt("avalanches", "Compute the Avalanches panel (and show it) before the screenshot.");
  QCommandLineOption backendOpt("backend", "Backend of the scripted steps: cpu or gpu.", "cpu|gpu", "cpu");
  for (const auto& o : {shot, steps, viewportOnly, size, colour, fps, replay, splatsOpt, spectraOpt, frameOpt, noRestore,
                        avalanchesOpt, backendOpt})
    parser.addOption(o);
  parser.process(app);

  const bool screenshot = parser.isSet(shot);
  const bool measuring = parser.isSet(fps);
  const bool scripted = screenshot || measuring;
  bool ok = false;
  const long long nSteps = parser.value(steps).toLongLong(&ok);
  if (!ok || nSteps < 0) {
    std::fprintf(stderr, "sandpile-gui: --steps must be a whole number >= 0, got '%s'\n", qPrintable(parser.value(steps)));
    return 2;
  }
  const QStringList wh = parser.value(size).split('x');
  int w = 0, h = 0;
  if (wh.size() == 2) {
    w = wh[0].toInt();
    h = wh[1].toInt();
  }
  if (w < 200 || h < 200 || w > 8000 || h > 8000) {
    std::fprintf(stderr, "sandpile-gui: --size must be WxH with 200..8000 each, got '%s'\n", qPrintable(parser.value(size)));
    return 2;
  }
  const QString colourBy = parser.value(colour);
  if (colourBy != "layer" && colourBy != "speed" && colourBy != "region") {
    std::fprintf(stderr, "sandpile-gui: --colour-by must be layer, speed or region, got '%s'\n", qPrintable(colourBy));
    return 2;
  }

  const QString backendName = parser.value(backendOpt);
  if (backendName != "cpu" && backendName != "gpu") {
    std::fprintf(stderr, "sandpile-gui: --backend must be cpu or gpu, got '%s'\n", qPrintable(backendName));
    return 2;
  }

  sp::ui::MainWindowOptions options;
  options.restoreLayout = !scripted && !parser.isSet(noRestore);
  options.errorDialogs = !scripted;
  sp::ui::MainWindow window(options);
  if (!parser.positionalArguments().isEmpty()) {
    const QString err = window.openScene(parser.positionalArguments().first());
    if (!err.isEmpty() && scripted) return 2;
  }
  window.viewport()->setColourBy(colourBy == "speed"    ? sp::ui::ColourBy::Speed
                                 : colourBy == "region" ? sp::ui::ColourBy::Region
                                                        : sp::ui::ColourBy::Layer);
  if (scripted) window.resize(w, h);
  window.show();
  if (parser.isSet(replay)) {
    const QString err = window.openRunFolder(parser.value(replay));
    if (!err.isEmpty() && scripted) return 2;
    if (err.isEmpty()) {
      const int n = window.replayDock()->frameCount();
      const int k = parser.value(frameOpt).toInt();
      window.replayDock()->slider()->setValue(k < 0 ? n + k : std::min(k, n - 1));
    }
  }
  if (!scripted) return app.exec();

  // Scripted: wait for the viewport's GL context, step, render, write.
  if (!waitFor([&] { return !window.viewport()->glRenderer().isEmpty(); }, 20000)) {
    std::fprintf(stderr, "sandpile-gui: the viewport got no OpenGL context (is there a display? try xvfb-run)\n");
    return 1;
  }
  window.runDock()->backendChoice()->setCurrentIndex(backendName == "gpu" ? 1 : 0);
  if (nSteps > 0) {
    if (!window.runDock()->ensureReady()) return 2;
    QElapsedTimer stepTimer;
    stepTimer.start();
    window.simulation()->stepBlocking(nSteps);
    const auto& rs = window.simulation()->status();
    std::printf("sandpile-gui: %lld steps on %s in %.2f s (%.3g sphere-steps/s; %s%s%s)\n", nSteps, qPrintable(rs.backend),
                stepTimer.nsecsElapsed() * 1e-9, double(nSteps) * rs.spheres / std::max(1e-9, stepTimer.nsecsElapsed() * 1e-9),
                qPrintable(rs.device), rs.glContext.isEmpty() ? "" : "; ", qPrintable(rs.glContext));
  }
  if (parser.isSet(spectraOpt)) window.spectraDock()->compute();
  if (parser.isSet(avalanchesOpt)) {
    window.avalancheDock()->show();
    window.avalancheDock()->raise();
    window.avalancheDock()->compute();
  }
  window.viewport()->resetCamera();
  waitFor([] { return false; }, 300);  // let the docks and charts lay out and repaint
  const auto& st = window.simulation()->status();
  if (measuring) {
    const int frames = std::max(1, parser.value(fps).toInt());
    const double glyphs = window.viewport()->measureFrameRate(frames, false);
    const double splats = window.viewport()->measureFrameRate(frames, true);
    std::printf("sandpile-gui: viewport %dx%d px, %d spheres, %d frames: %.2f frames/s with sphere glyphs, %.2f frames/s "
                "with the splats used while dragging (%s)\n",
                window.viewport()->width(), window.viewport()->height(), window.viewport()->sphereCount(), frames, glyphs,
                splats, qPrintable(window.viewport()->glRenderer()));
  }
  if (screenshot) {
    if (parser.isSet(splatsOpt)) window.viewport()->setInteractiveMapper(true);
    const QImage image = parser.isSet(viewportOnly) ? window.viewportImage() : window.windowImage();
    const QString out = parser.value(shot);
    if (image.isNull() || !image.save(out)) {
      std::fprintf(stderr, "sandpile-gui: cannot write %s\n", qPrintable(out));
      return 1;
    }
    std::printf("sandpile-gui: wrote %s (%dx%d) after %lld steps, t = %.6g s, %d spheres\n", qPrintable(out), image.width(),
                image.height(), static_cast<long long>(st.steps), st.timeS, window.viewport()->sphereCount());
  }
  return 0;
}
