#include <gtest/gtest.h>

#include <string>

#include "analysis/energy_series.h"
#include "analysis/periods.h"
#include "analysis/stats.h"

using namespace sp::analysis;

namespace {
const std::string kHeader =
    "time,potential,kinetic,kinetic_pile_x,kinetic_pile_y,kinetic_pile_z,kinetic_stream_x,kinetic_stream_y,"
    "kinetic_stream_z,rotational_x,rotational_y,rotational_z,grains_funnel,grains_stream,grains_pile,max_overlap_ratio";
std::string row(double t, double pot, double kx = 1e-6) {
  return std::to_string(t) + "," + std::to_string(pot) + ",1e-5," + std::to_string(kx) +
         ",2e-6,3e-6,0,0,0,0,0,0,100,0,0,0.01\n";
}
}  // namespace

TEST(EnergySeries, ParsesByHeaderNameAndSumsThePile) {
  const std::string csv = kHeader + ",extra\n" + "0,2.0,1e-5,1e-6,2e-6,3e-6,0,0,0,0,0,0,100,0,0,0.01,7\n" +
                          "0.0001,1.5,1e-5,4e-6,2e-6,3e-6,0,0,0,0,0,0,100,0,0,0.01,7\n";
  const EnergySeries s = parseEnergyCsv(csv);
  EXPECT_EQ(s.size(), 2u);
  EXPECT_TRUE(s.has("extra"));
  EXPECT_NEAR(s.pileKinetic()[0], 6e-6, 1e-18);
  EXPECT_NEAR(s.pileKinetic()[1], 9e-6, 1e-18);
  EXPECT_DOUBLE_EQ(s.normalisedPotential()[1], 0.75);
  EXPECT_NEAR(s.sampleInterval(), 1e-4, 1e-15);
  EXPECT_THROW(s.column("nope"), std::out_of_range);
}

TEST(EnergySeries, ColumnsInAnotherOrder) {
  // swap the first two columns in header and data: still parsed by name
  std::string h = kHeader;
  h.replace(0, std::string("time,potential").size(), "potential,time");
  const std::string csv = h + "\n5.0,0,1,1,1,1,0,0,0,0,0,0,1,0,0,0\n4.0,1,1,1,1,1,0,0,0,0,0,0,1,0,0,0\n";
  const EnergySeries s = parseEnergyCsv(csv);
  EXPECT_DOUBLE_EQ(s.time()[1], 1.0);
  EXPECT_DOUBLE_EQ(s.column("potential")[1], 4.0);
}

TEST(EnergySeries, MalformedNumberNamesLineAndColumn) {
  std::string csv = kHeader + "\n" + row(0, 2) + row(1e-4, 2);
  csv += "0.0002,2.0,1e-5,abc,2e-6,3e-6,0,0,0,0,0,0,100,0,0,0.01\n";
  try {
    parseEnergyCsv(csv, "run/energy.csv");
    FAIL() << "accepted a malformed number";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 4u);
    EXPECT_EQ(e.column(), 4u);
    const std::string w = e.what();
    EXPECT_NE(w.find("run/energy.csv, line 4, column 4"), std::string::npos) << w;
    EXPECT_NE(w.find("kinetic_pile_x"), std::string::npos) << w;
  }
}

TEST(EnergySeries, OtherMalformations) {
  // missing column
  try {
    parseEnergyCsv("time,potential\n0,1\n");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'kinetic'"), std::string::npos) << e.what();
  }
  // ragged row
  try {
    parseEnergyCsv(kHeader + "\n" + row(0, 1) + "1,2,3\n");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3u);
    EXPECT_NE(std::string(e.what()).find("3 fields"), std::string::npos) << e.what();
  }
  // time going backwards
  try {
    parseEnergyCsv(kHeader + "\n" + row(0, 1) + row(1, 1) + row(0.5, 1));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 4u);
    EXPECT_EQ(e.column(), 1u);
  }
  EXPECT_THROW(parseEnergyCsv(""), InputError);
  EXPECT_THROW(parseEnergyCsv(kHeader + "\n" + row(0, 1) + "0.1,nan,1,1,1,1,0,0,0,0,0,0,1,0,0,0\n"), InputError);
  // a header with no rows parses (the analyses then say there are too few samples)
  EXPECT_EQ(parseEnergyCsv(kHeader + "\n").size(), 0u);
  // zero initial potential cannot be normalised
  EXPECT_THROW(parseEnergyCsv(kHeader + "\n" + row(0, 0) + row(1, 0)).normalisedPotential(), AnalysisError);
}

TEST(Periods, ContinuousFillStartsWithTheFirstGrainOnThePile) {
  // fill.mode "continuous": the funnel is empty at t = 0, fills to a steady
  // level while grains are inserted, then drains after the last insertion
  std::vector<double> t, funnel, stream, pile;
  for (int i = 0; i <= 1000; ++i) {
    t.push_back(i * 0.01);
    funnel.push_back(i < 50 ? 0 : i < 120 ? (i - 50) * 10 : i < 800 ? 700 : std::max(0, 700 - (i - 800) * 10));
    stream.push_back(i < 90 || i > 880 ? 0 : 40);
    pile.push_back(i < 110 ? 0 : 10.0 * (i - 110));
  }
  const PourInterval p = detectPour(t, funnel, stream, pile);
  EXPECT_NEAR(p.tStart, 1.11, 1e-9) << p.method;
  EXPECT_NEAR(p.tEnd, 8.81, 1e-9) << p.method;
  EXPECT_NE(p.method.find("continuous"), std::string::npos) << p.method;
  const PourInterval q = detectPour(t, funnel, stream);  // without the pile column: the first insertion
  EXPECT_NEAR(q.tStart, 0.51, 1e-9) << q.method;
  EXPECT_NEAR(q.tEnd, 8.81, 1e-9);
  // still inserting at the end of the series: the pour runs to its end
  std::vector<double> f2(funnel.begin(), funnel.begin() + 700), s2(stream.begin(), stream.begin() + 700),
      p2(pile.begin(), pile.begin() + 700), t2(t.begin(), t.begin() + 700);
  const PourInterval r = detectPour(t2, f2, s2, p2);
  EXPECT_NEAR(r.tStart, 1.11, 1e-9);
  EXPECT_NEAR(r.tEnd, t2.back(), 1e-12);
  // nothing ever inserted: the whole series
  const std::vector<double> zeros(t.size(), 0.0);
  EXPECT_EQ(detectPour(t, zeros, zeros, zeros).method, "whole series");
}

TEST(Periods, EqualPartsOfThePour) {
  std::vector<double> t, funnel, stream, pile;
  for (int i = 0; i <= 1000; ++i) {
    t.push_back(i * 0.01);
    funnel.push_back(i < 100 ? 500 : std::max(0, 500 - (i - 100)));
    stream.push_back(i < 100 || i > 700 ? 0 : 5);
    pile.push_back(i < 130 ? 0 : 500 - funnel.back() - stream.back());
  }
  const PourInterval withoutPile = detectPour(t, funnel, stream);
  EXPECT_NEAR(withoutPile.tStart, 1.0, 0.011);
  EXPECT_NEAR(withoutPile.tEnd, 7.01, 0.011);
  const PourInterval p = detectPour(t, funnel, stream, pile);  // starts with the first grain on the pile
  EXPECT_NEAR(p.tStart, 1.3, 1e-9);
  EXPECT_NEAR(p.tEnd, 7.01, 0.011);
  const auto periods = equalPeriods(t, 4, p.tStart, p.tEnd);
  ASSERT_EQ(periods.size(), 4u);
  EXPECT_EQ(periods[0].label, "I");
  EXPECT_EQ(periods[3].label, "IV");
  EXPECT_EQ(periods[0].end, periods[1].begin);
  EXPECT_NEAR(periods[3].tEnd, p.tEnd, 1e-12);
  std::size_t total = 0;
  for (const auto& q : periods) total += q.size();
  EXPECT_NEAR(static_cast<double>(total), (p.tEnd - p.tStart) / 0.01 + 1, 1.0);
  const auto given = periodsFromTimes(t, {0.0, 2.0, 9.0});
  ASSERT_EQ(given.size(), 2u);
  EXPECT_EQ(given[0].begin, 0u);
  EXPECT_EQ(given[0].end, 200u);
  EXPECT_THROW(periodsFromTimes(t, {1.0}), AnalysisError);
  EXPECT_THROW(periodsFromTimes(t, {2.0, 1.0}), AnalysisError);
  EXPECT_THROW(equalPeriods(t, 0, 0, 1), AnalysisError);
  EXPECT_EQ(romanNumeral(14), "XIV");
}

TEST(Stats, Basics) {
  EXPECT_DOUBLE_EQ(median({3, 1, 2}), 2);
  EXPECT_DOUBLE_EQ(median({4, 1, 2, 3}), 2.5);
  const std::vector<double> x = {1, 2, 3, 4, 100};
  EXPECT_DOUBLE_EQ(mad(x), 1);
  const std::vector<double> lx = {0, 1, 2, 3}, ly = {1, 3, 5, 7};
  const LineFit f = fitLine(lx, ly);
  EXPECT_NEAR(f.slope, 2, 1e-12);
  EXPECT_NEAR(f.intercept, 1, 1e-12);
  EXPECT_TRUE(isConstant(std::vector<double>{2, 2, 2}));
  EXPECT_FALSE(isConstant(std::vector<double>{2, 2, 2.1}));
}
