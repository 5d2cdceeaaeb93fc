#include "solver/flow_monitor.h"

#include <algorithm>
#include <cstdio>

namespace sp {

double grainSizeM(const GrainShape& shape) {
  const double radius = 0.5 * shape.sphereDiameterM;
  if (shape.kind == GrainShapeKind::Sphere) return 2 * radius;
  return 2 * (shape.childDistanceRatio * shape.sphereDiameterM * (1 + shape.childDistanceSpread) + radius);
}

FlowMonitor::FlowMonitor(const Scene& scene, double windowS) : windowS_(windowS) {
  active_ = scene.funnel.enabled && !scene.hasExplicitGrains && scene.fill.mode == FillMode::Gate;
  gateOpenS_ = std::max(0.0, scene.fill.gateOpenTimeS);
  outletRadiusM_ = scene.funnel.outletRadiusM;
  grainSizeM_ = grainSizeM(scene.shape);
}

std::optional<FlowEvent> FlowMonitor::observe(const EnergySample& s) {
  if (!active_ || reported_) return std::nullopt;
  const int inFunnel = s.grainsPerRegion[kRegionFunnel];
  if (s.timeS < gateOpenS_) {
    lastInFunnel_ = inFunnel;
    return std::nullopt;
  }
  if (!opened_) {
    opened_ = true;
    lastLeftS_ = gateOpenS_;
  } else if (inFunnel < lastInFunnel_) {
    lastLeftS_ = s.timeS;
  }
  lastInFunnel_ = inFunnel;
  if (inFunnel == 0 || s.timeS - lastLeftS_ < windowS_) return std::nullopt;
  reported_ = true;
  FlowEvent e;
  e.kind = "outlet_jammed";
  e.timeS = s.timeS;
  e.sinceS = lastLeftS_;
  e.grainsInFunnel = inFunnel;
  e.outletRadiusM = outletRadiusM_;
  e.outletRadiusInGrainSizes = grainSizeM_ > 0 ? outletRadiusM_ / grainSizeM_ : 0.0;
  char buf[256];
  std::snprintf(buf, sizeof buf, "outlet jammed: %d grain%s in the funnel, none has left it since t = %.4g s (outlet radius %.3g m is %.2g grain sizes)",
                inFunnel, inFunnel == 1 ? "" : "s", e.sinceS, e.outletRadiusM, e.outletRadiusInGrainSizes);
  e.message = buf;
  return e;
}

}  // namespace sp
