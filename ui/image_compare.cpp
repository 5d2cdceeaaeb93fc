#include "ui/image_compare.h"

#include <algorithm>
#include <cstdlib>

namespace sp::ui {

QString ImageComparison::summary() const {
  if (!sameSize) return "the sizes differ";
  return QString("%1 of %2 pixels differ (%3 %), largest channel difference %4")
      .arg(differing)
      .arg(pixels)
      .arg(100.0 * fraction, 0, 'f', 3)
      .arg(maxDelta);
}

ImageComparison compareImages(const QImage& image, const QImage& baseline, int threshold, int shift) {
  ImageComparison r;
  if (image.size() != baseline.size() || image.isNull()) return r;
  r.sameSize = true;
  const QImage a = image.convertToFormat(QImage::Format_RGB32);
  const QImage b = baseline.convertToFormat(QImage::Format_RGB32);
  const int w = a.width(), h = a.height();
  r.pixels = long(w) * h;
  r.diff = QImage(w, h, QImage::Format_RGB32);
  for (int y = 0; y < h; ++y) {
    const auto* row = reinterpret_cast<const QRgb*>(a.constScanLine(y));
    auto* out = reinterpret_cast<QRgb*>(r.diff.scanLine(y));
    for (int x = 0; x < w; ++x) {
      const QRgb p = row[x];
      int best = 256;
      for (int dy = -shift; dy <= shift && best > threshold; ++dy) {
        const int yy = y + dy;
        if (yy < 0 || yy >= h) continue;
        const auto* brow = reinterpret_cast<const QRgb*>(b.constScanLine(yy));
        for (int dx = -shift; dx <= shift; ++dx) {
          const int xx = x + dx;
          if (xx < 0 || xx >= w) continue;
          const QRgb q = brow[xx];
          const int d = std::max({std::abs(qRed(p) - qRed(q)), std::abs(qGreen(p) - qGreen(q)), std::abs(qBlue(p) - qBlue(q))});
          best = std::min(best, d);
          if (best <= threshold) break;
        }
      }
      r.maxDelta = std::max(r.maxDelta, std::min(best, 255));
      if (best > threshold) {
        ++r.differing;
        out[x] = qRgb(255, 0, 0);
      } else {
        const QRgb q = reinterpret_cast<const QRgb*>(b.constScanLine(y))[x];
        const int g = (qRed(q) + qGreen(q) + qBlue(q)) / 12 + 150;
        out[x] = qRgb(g, g, g);
      }
    }
  }
  r.fraction = r.pixels > 0 ? double(r.differing) / double(r.pixels) : 1.0;
  return r;
}

}  // namespace sp::ui
