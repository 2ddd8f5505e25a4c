#include "core/parallel.hpp"

#include <numeric>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace lipmotion {
namespace {

TEST(ParallelFor, VisitsEveryIndexOnce) {
  std::vector<int> hits(1000, 0);
  parallel_for(
      hits.size(), [&](std::size_t i) { hits[i] += 1; }, 2);
  EXPECT_EQ(std::accumulate(hits.begin(), hits.end(), 0), 1000);
  EXPECT_EQ(*std::min_element(hits.begin(), hits.end()), 1);
}

TEST(ParallelFor, RethrowsTheFirstError) {
  EXPECT_THROW(parallel_for(
                   100,
                   [](std::size_t i) {
                     if (i == 37) throw std::runtime_error("x");
                   },
                   2),
               std::runtime_error);
}

TEST(ParallelFor, HandlesNoWork) {
  parallel_for(
      0, [](std::size_t) { FAIL(); }, 2);
}

}  // namespace
}  // namespace lipmotion
