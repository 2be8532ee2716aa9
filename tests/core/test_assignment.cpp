#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>

#include "engine/core/assignment.h"
#include "engine/core/error.h"

using namespace rescan;

namespace {

double total(const std::vector<double>& cost, std::size_t n, const std::vector<std::size_t>& col_of) {
  double s = 0.0;
  for (std::size_t r = 0; r < n; ++r) s += cost[r * n + col_of[r]];
  return s;
}

double bruteForceMin(const std::vector<double>& cost, std::size_t n) {
  std::vector<std::size_t> perm(n);
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  double best = std::numeric_limits<double>::infinity();
  do best = std::min(best, total(cost, n, perm));
  while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

}  // namespace

TEST(MinCostAssignment, MatchesBruteForceOnRandomMatrices) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-5.0, 20.0);
  for (std::size_t n = 1; n <= 7; ++n) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> cost(n * n);
      for (auto& c : cost) c = (trial % 3 == 0) ? std::round(uni(rng)) : uni(rng);  // integer ties too
      const auto col_of = minCostAssignment(cost, n);
      ASSERT_EQ(col_of.size(), n);
      EXPECT_EQ(std::set<std::size_t>(col_of.begin(), col_of.end()).size(), n) << "not a permutation";
      EXPECT_NEAR(total(cost, n, col_of), bruteForceMin(cost, n), 1e-9) << "n " << n << " trial " << trial;
    }
  }
}

TEST(MinCostAssignment, PrefersTheCheapDiagonalAndIsDeterministic) {
  // The identity costs 0, every other pairing 1: the matching is the identity, whatever n.
  const std::size_t n = 12;
  std::vector<double> cost(n * n, 1.0);
  for (std::size_t i = 0; i < n; ++i) cost[i * n + i] = 0.0;
  const auto a = minCostAssignment(cost, n);
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(a[i], i);
  EXPECT_EQ(minCostAssignment(cost, n), a);
  // Large offsets (as the pipeline uses to maximise the number of matched pairs first) do not upset it.
  std::vector<double> big = cost;
  for (auto& c : big) c -= 1000.0;
  EXPECT_EQ(minCostAssignment(big, n), a);
}

TEST(MinCostAssignment, EmptyAndBadInput) {
  EXPECT_TRUE(minCostAssignment({}, 0).empty());
  EXPECT_THROW(minCostAssignment({1.0, 2.0, 3.0}, 2), InvalidArgument);
  EXPECT_THROW(minCostAssignment({1.0, std::nan(""), 3.0, 4.0}, 2), InvalidArgument);
}
