// The frame-based check of the avalanches (analysis/flank_check.h) on a
// synthetic frame sequence: a cone of grains whose flank is moved by known
// amounts at known frames (two slides and a drop of the slope), a steady
// trickle of grains down the surface between every pair of frames, stream
// grains that must be ignored, grains joining the pile, and every frame's
// grains in a different order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/flank_check.h"

using namespace sp::analysis;

namespace {

constexpr double kD = 400e-6, kR = 10e-3, kFrameDt = 0.02;
constexpr double kDeg = std::numbers::pi / 180;

struct Pile {
  std::vector<long long> id;
  std::vector<double> x, y, z;
  double angleDeg = 36;
  double h() const { return kR * std::tan(angleDeg * kDeg); }
  double depth(std::size_t i) const { return h() - std::tan(angleDeg * kDeg) * std::hypot(x[i], y[i]) - z[i]; }
  // moves grain i down the generatrix by s
  void slide(std::size_t i, double s) {
    const double r = std::hypot(x[i], y[i]), c = std::cos(angleDeg * kDeg), sn = std::sin(angleDeg * kDeg);
    x[i] += s * c * x[i] / r;
    y[i] += s * c * y[i] / r;
    z[i] -= s * sn;
  }
};

Pile makeCone(unsigned seed) {
  Pile p;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jit(-0.2 * kD, 0.2 * kD);
  const double t = std::tan(p.angleDeg * kDeg), h = p.h();
  long long id = 0;
  for (double z = 0.5 * kD; z < h; z += kD)
    for (double x = -kR; x <= kR; x += kD)
      for (double y = -kR; y <= kR; y += kD) {
        const double px = x + jit(rng), py = y + jit(rng), pz = z + jit(rng);
        if (pz > h - t * std::hypot(px, py) - 0.5 * kD || pz < 0.5 * kD) continue;
        p.id.push_back(id++);
        p.x.push_back(px);
        p.y.push_back(py);
        p.z.push_back(pz);
      }
  return p;
}

}  // namespace

TEST(FlankCheck, FindsTheFramesWhereTheFlankMovedAndMatchesTheEnergyEvents) {
  Pile pile = makeCone(5);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  const std::size_t nFrames = 12;
  std::vector<FrameGrains> frames;
  std::vector<std::size_t> slid(nFrames, 0);  // grains slid on purpose before frame k
  long long nextId = 1000000;
  for (std::size_t k = 0; k < nFrames; ++k) {
    if (k > 0) {
      // a trickle that grows with the pile: 20 + 12 k surface grains roll 1.5 grain sizes down
      std::vector<std::size_t> surface;
      for (std::size_t i = 0; i < pile.id.size(); ++i)
        if (pile.depth(i) < 1.5 * kD && std::hypot(pile.x[i], pile.y[i]) > 0.1 * kR) surface.push_back(i);
      std::shuffle(surface.begin(), surface.end(), rng);
      for (std::size_t j = 0; j < 20 + 12 * k; ++j) pile.slide(surface[j], 1.5 * kD);
      if (k == 5) {  // a small slide
        for (std::size_t i = 0; i < pile.id.size(); ++i) {
          const double r = std::hypot(pile.x[i], pile.y[i]);
          if (pile.depth(i) < 1.5 * kD && r > 0.45 * kR && r < 0.5 * kR) {
            pile.slide(i, 3 * kD);
            ++slid[k];
          }
        }
      }
      if (k == 2 || k == 10) {  // a slide: the surface layer of the upper flank goes 3 grain sizes down
        for (std::size_t i = 0; i < pile.id.size(); ++i) {
          const double r = std::hypot(pile.x[i], pile.y[i]);
          if (pile.depth(i) < 1.5 * kD && r > 0.3 * kR && r < 0.6 * kR) {
            pile.slide(i, 3 * kD);
            ++slid[k];
          }
        }
      }
      if (k == 7) {  // the slope drops from 36 to 32 degrees (the cone settles)
        const double f = std::tan(32 * kDeg) / std::tan(36 * kDeg);
        for (double& z : pile.z) z *= f;
        pile.angleDeg = 32;
      }
      // three grains join the pile at the apex (new ids: not compared)
      for (int j = 0; j < 3; ++j) {
        pile.id.push_back(nextId++);
        pile.x.push_back(0.2 * kD * g(rng));
        pile.y.push_back(0.2 * kD * g(rng));
        pile.z.push_back(pile.h() - 0.5 * kD);
      }
    }
    FrameGrains f;
    f.time = kFrameDt * static_cast<double>(k);
    std::vector<std::size_t> order(pile.id.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), rng);
    for (std::size_t i : order) {
      f.id.push_back(pile.id[i]);
      f.x.push_back(pile.x[i] + 0.03 * kD * g(rng));  // the grains' jiggle: far below a grain size
      f.y.push_back(pile.y[i] + 0.03 * kD * g(rng));
      f.z.push_back(pile.z[i] + 0.03 * kD * g(rng));
      f.region.push_back(2);
    }
    for (int j = 0; j < 30; ++j) {  // stream grains falling fast: not the pile
      f.id.push_back(2000000 + j);
      f.x.push_back(0.5 * kD * g(rng));
      f.y.push_back(0.5 * kD * g(rng));
      f.z.push_back(0.03 - 0.01 * u(rng) - 0.005 * static_cast<double>(k));
      f.region.push_back(1);
    }
    frames.push_back(std::move(f));
  }
  ASSERT_GT(slid[5], 40u);
  ASSERT_LT(slid[5], 100u);
  ASSERT_GT(slid[2], 300u);
  ASSERT_GT(slid[10], 100u);

  auto event = [](double t0, double t1) {
    Avalanche a;
    a.tStart = t0;
    a.tEnd = t1;
    a.release = 1e-6;
    return a;
  };
  const std::vector<Avalanche> energy = {
      event(0.025, 0.030),  // during the first slide (interval 0.02-0.04)
      event(0.085, 0.090),  // during the small slide (0.08-0.10)
      event(0.125, 0.135),  // during the slope drop (0.12-0.14)
      event(0.165, 0.168),  // a quiet interval (0.16-0.18): the frames show nothing
      event(0.500, 0.510),  // after the last frame: not checkable
  };
  const FlankCheck fc = checkFlank(frames, energy, 0.0, 1.0);
  ASSERT_EQ(fc.frames.size(), nFrames);
  ASSERT_EQ(fc.intervals.size(), nFrames - 1);
  for (const auto& iv : fc.intervals)
    std::printf("%.2f-%.2f compared %zu moved %zu slope change %.2f limit %.2f %s%s\n", iv.t0, iv.t1, iv.compared,
                iv.movedDown, iv.slopeChangeDeg, iv.slopeDropLimitDeg, iv.massEvent ? "grains " : "", iv.slopeDrop ? "slope" : "");
  for (std::size_t k = 0; k < nFrames; ++k) {
    ASSERT_TRUE(fc.frames[k].angleOk) << fc.frames[k].angleError;
  }
  EXPECT_NEAR(fc.frames[0].angleDeg, 36, 1.0);
  EXPECT_NEAR(fc.frames[1].angleDeg, 36, 1.0);
  // the cone's settling from 36 to 32 degrees (the slides before it have lowered it a little already)
  EXPECT_NEAR(fc.frames[7].angleDeg - fc.frames[6].angleDeg, -4, 1.0);
  EXPECT_EQ(fc.measuredIntervals, nFrames - 1);
  // the trickle has no scatter: the spread from consecutive differences does not see its rise
  EXPECT_LT(fc.movedSigma, 2.0);
  for (std::size_t j = 0; j + 1 < nFrames; ++j) {
    const FlankInterval& iv = fc.intervals[j];
    const std::size_t k = j + 1;  // the interval ends at frame k
    EXPECT_GE(iv.compared, pile.id.size() - 3 * (nFrames - k) - 3) << "interval " << j;  // every pile grain of both frames
    if (k == 2 || k == 5 || k == 10) {
      EXPECT_TRUE(iv.massEvent) << "interval " << j;
      EXPECT_GE(iv.movedDown, slid[k]) << "interval " << j;
      EXPECT_LE(iv.movedDown, slid[k] + 20 + 12 * k) << "interval " << j;
    } else if (k == 7) {
      EXPECT_TRUE(iv.slopeDrop) << "interval " << j;
      EXPECT_NEAR(iv.slopeChangeDeg, -4, 1) << "interval " << j;
    } else {
      EXPECT_FALSE(iv.event()) << "interval " << j;
      EXPECT_NEAR(static_cast<double>(iv.movedDown), 20.0 + 12.0 * static_cast<double>(k), 3) << "interval " << j;
      EXPECT_NEAR(iv.movedBaseline, 20.0 + 12.0 * static_cast<double>(k), 12 * 2 + 1) << "interval " << j;
      EXPECT_LT(std::abs(iv.slopeChangeDeg), iv.slopeDropLimitDeg) << "interval " << j;
    }
  }
  ASSERT_EQ(fc.flankEvents.size(), 4u);
  EXPECT_NEAR(fc.flankEvents[0].tStart, 0.02, 1e-12);
  EXPECT_NEAR(fc.flankEvents[1].tStart, 0.08, 1e-12);
  EXPECT_NEAR(fc.flankEvents[2].tStart, 0.12, 1e-12);
  EXPECT_NEAR(fc.flankEvents[3].tStart, 0.18, 1e-12);
  EXPECT_EQ(fc.flankEvents[0].energyEvents, std::vector<std::size_t>{0});
  EXPECT_EQ(fc.flankEvents[1].energyEvents, std::vector<std::size_t>{1});
  EXPECT_EQ(fc.flankEvents[2].energyEvents, std::vector<std::size_t>{2});
  EXPECT_TRUE(fc.flankEvents[3].energyEvents.empty());
  ASSERT_EQ(fc.energyEvents.size(), 5u);
  EXPECT_TRUE(fc.energyEvents[0].seen);
  EXPECT_TRUE(fc.energyEvents[1].seen);
  EXPECT_TRUE(fc.energyEvents[2].seen);
  EXPECT_FALSE(fc.energyEvents[3].seen);
  EXPECT_TRUE(fc.energyEvents[3].checkable);
  EXPECT_FALSE(fc.energyEvents[4].checkable);
  EXPECT_EQ(fc.checkable, 4u);
  EXPECT_EQ(fc.seen, 3u);
  EXPECT_EQ(fc.flankEventsInPour, 4u);
  EXPECT_EQ(fc.missed, 1u);
  EXPECT_NEAR(fc.chanceSeen, 4.0 / 11.0, 1e-12);
  // the whole sequence's median as the baseline (a window wider than the
  // sequence): the late trickle, grown with the pile, looks like slides
  FlankOptions wide;
  wide.baselineIntervals = 101;
  const FlankCheck w = checkFlank(frames, energy, 0.0, 1.0, wide);
  EXPECT_TRUE(w.intervals[10].massEvent);
  EXPECT_FALSE(fc.intervals[10].massEvent);
  // a pour that ends before the last slide: it is not a miss
  EXPECT_EQ(checkFlank(frames, energy, 0.0, 0.15).missed, 0u);
}

TEST(FlankCheck, TooFewFramesOrTooSmallAPileIsAClearError) {
  Pile pile = makeCone(2);
  FrameGrains f;
  for (std::size_t i = 0; i < pile.id.size(); ++i) {
    f.id.push_back(pile.id[i]);
    f.x.push_back(pile.x[i]);
    f.y.push_back(pile.y[i]);
    f.z.push_back(pile.z[i]);
  }
  EXPECT_THROW(checkFlank({f}, {}, 0, 1), AnalysisError);
  // three grains on the floor: no angle, no interval measured
  FrameGrains tiny;
  tiny.id = {1, 2, 3};
  tiny.x = {0, 1e-3, 2e-3};
  tiny.y = {0, 0, 0};
  tiny.z = {1e-4, 1e-4, 1e-4};
  std::vector<FrameGrains> frames;
  for (int k = 0; k < 5; ++k) {
    tiny.time = 0.02 * k;
    frames.push_back(tiny);
  }
  try {
    checkFlank(frames, {}, 0, 1);
    FAIL();
  } catch (const AnalysisError& e) {
    EXPECT_NE(std::string(e.what()).find("large enough"), std::string::npos) << e.what();
  }
  const FlankFrame ff = measureFlankFrame(tiny);
  EXPECT_FALSE(ff.angleOk);
  EXPECT_FALSE(ff.angleError.empty());
  FrameGrains bad = tiny;
  bad.z.pop_back();
  EXPECT_THROW(measureFlankFrame(bad), AnalysisError);
}

// A slide on one side of the cone: the grains above a flank 3 degrees
// flatter (about the same foot) in the 120 degrees around +y leave over the
// rim. The interval counts them with their direction, and the wedge
// measured with one geometry in both frames drops by the 3 degrees there and
// does not move at all on the far side (the same surface cells, the same
// grains), where two independent fits would differ by the axis's wander.
TEST(FlankCheck, AOneSidedSlideLowersItsWedgeAndNamesTheSideTheGrainsLeftFrom) {
  Pile before = makeCone(11);
  FrameGrains a;
  a.time = 1.0;
  a.id = before.id;
  a.x = before.x;
  a.y = before.y;
  a.z = before.z;
  FrameGrains b = a;
  b.time = 1.02;
  const double flatter = std::tan((before.angleDeg - 3) * kDeg), hFlat = kR * flatter;
  std::size_t cut = 0;
  for (std::size_t i = 0; i < b.x.size(); ++i) {
    const double off = std::remainder(std::atan2(b.y[i], b.x[i]) - std::numbers::pi / 2, 2 * std::numbers::pi);
    if (std::abs(off) > std::numbers::pi / 3 || b.z[i] <= hFlat - flatter * std::hypot(b.x[i], b.y[i]) - 0.5 * kD) continue;
    ++cut;
    if (cut % 2) {  // half fall below the plate beyond its rim, half are gone (removed)
      b.x[i] *= 1.3;
      b.y[i] *= 1.3;
      b.z[i] = -1e-3;
    } else {
      b.z[i] = -1;  // marked: erased below
    }
  }
  for (std::size_t i = b.x.size(); i-- > 0;)
    if (b.z[i] == -1) {
      b.id.erase(b.id.begin() + long(i));
      b.x.erase(b.x.begin() + long(i));
      b.y.erase(b.y.begin() + long(i));
      b.z.erase(b.z.begin() + long(i));
    }
  ASSERT_GT(cut, 50u);
  FlankOptions opt;
  opt.angle.minGrains = 100;
  const FlankFrame fa = measureFlankFrame(a, opt), fb = measureFlankFrame(b, opt);
  ASSERT_TRUE(fa.angleOk) << fa.angleError;
  ASSERT_TRUE(fb.angleOk) << fb.angleError;
  ASSERT_EQ(fa.wedgeAnglesDeg.size(), 16u);
  const FlankInterval iv = compareFlankFrames(a, fa, b, fb, opt);
  EXPECT_EQ(iv.lostGrains, cut);
  EXPECT_NEAR(std::atan2(iv.lostSin, iv.lostCos), std::numbers::pi / 2, 5 * kDeg);
  ASSERT_EQ(iv.wedgeChangeDeg.size(), 16u);
  const std::size_t towardsY = 12, awayFromY = 4;  // wedges centred at +90 and -90 deg
  EXPECT_NEAR(fa.wedgeAnglesDeg[towardsY], before.angleDeg, 1.5);
  EXPECT_NEAR(iv.wedgeChangeDeg[towardsY], -3, 1.0);
  EXPECT_NEAR(iv.wedgeChangeDeg[awayFromY], 0, 1e-9);
  EXPECT_NEAR(iv.wedgeChangeDeg[2], 0, 1e-9);  // -135 deg (-180..-90), and
  EXPECT_NEAR(iv.wedgeChangeDeg[6], 0, 1e-9);  // -45 deg (-90..0): the cut (+30..+150) touches neither
}
