#include "plot/render_png.h"

#include <QtCore/QBuffer>
#include <QtCore/QSaveFile>
#include <QtGui/QImage>
#include <QtGui/QPainter>
#include <QtWidgets/QApplication>
#include <QtWidgets/QGraphicsLayout>
#include <QtWidgets/QGraphicsScene>
#include <memory>
#include <stdexcept>

#include "plot/chart_builder.h"

namespace sp::plot {

namespace {
void ensureApplication() {
  if (QCoreApplication::instance()) {
    if (!qobject_cast<QApplication*>(QCoreApplication::instance()))
      throw std::runtime_error("plot: this process has a QCoreApplication; Qt Charts needs a QApplication");
    return;
  }
  if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
  static int argc = 1;
  static char name[] = "sandpile-plot";
  static char* argv[] = {name, nullptr};
  // Deliberately never destroyed: Qt objects must not outlive it at exit.
  static QApplication* app = new QApplication(argc, argv);
  (void)app;
}
}  // namespace

std::vector<unsigned char> renderPlotPng(const PlotSpec& spec) {
  ensureApplication();
  if (spec.width < 100 || spec.height < 100) throw std::runtime_error("plot: image size below 100 x 100 pixels");
  QGraphicsScene scene;
  QChart* chart = buildChart(spec);  // the scene owns it
  scene.addItem(chart);
  chart->setGeometry(0, 0, spec.width, spec.height);
  if (chart->layout()) chart->layout()->activate();
  QCoreApplication::processEvents();
  addAnnotations(chart, spec);
  QImage img(spec.width, spec.height, QImage::Format_ARGB32);
  img.fill(Qt::white);
  {
    QPainter p(&img);
    p.setRenderHint(QPainter::Antialiasing);
    p.setRenderHint(QPainter::TextAntialiasing);
    scene.render(&p, QRectF(0, 0, spec.width, spec.height), QRectF(0, 0, spec.width, spec.height));
  }
  QByteArray bytes;
  QBuffer buf(&bytes);
  buf.open(QIODevice::WriteOnly);
  if (!img.save(&buf, "PNG")) throw std::runtime_error("plot: PNG encoding failed for '" + spec.title + "'");
  return std::vector<unsigned char>(bytes.begin(), bytes.end());
}

void renderLinePlot(const PlotSpec& spec, const std::string& path) {
  const auto png = renderPlotPng(spec);
  QSaveFile f(QString::fromStdString(path));
  if (!f.open(QIODevice::WriteOnly)) throw std::runtime_error("plot: cannot open '" + path + "' for writing");
  f.write(reinterpret_cast<const char*>(png.data()), static_cast<qint64>(png.size()));
  if (!f.commit()) throw std::runtime_error("plot: cannot write '" + path + "'");
}

}  // namespace sp::plot
