#pragma once
// Screenshot comparison in the spirit of VTK's vtkImageDifference: a pixel
// differs when no pixel of the baseline within `shift` pixels matches it to
// within `threshold` (per channel, 0..255); the images match when the
// fraction of differing pixels is at most `maxFraction`.
#include <QImage>
#include <QString>

namespace sp::ui {

struct ImageComparison {
  bool sameSize = false;
  long differing = 0;
  long pixels = 0;
  double fraction = 1.0;
  int maxDelta = 0;
  QImage diff;  // differing pixels red, others the baseline dimmed
  bool matches(double maxFraction) const { return sameSize && fraction <= maxFraction; }
  QString summary() const;
};

ImageComparison compareImages(const QImage& image, const QImage& baseline, int threshold = 24, int shift = 1);

}  // namespace sp::ui
