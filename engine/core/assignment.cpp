// Kuhn-Munkres with row and column potentials (the shortest augmenting path form), see assignment.h.
#include "engine/core/assignment.h"

#include <cmath>
#include <limits>
#include <string>

#include "engine/core/error.h"

namespace rescan {

std::vector<std::size_t> minCostAssignment(const std::vector<double>& cost, std::size_t n) {
  if (cost.size() != n * n)
    throw InvalidArgument("minCostAssignment: " + std::to_string(cost.size()) + " costs for a " + std::to_string(n) +
                          " x " + std::to_string(n) + " matrix");
  for (const double c : cost)
    if (!std::isfinite(c)) throw InvalidArgument("minCostAssignment: a cost is not finite");
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // 1-based rows and columns; column 0 is the virtual start of each augmenting path.
  std::vector<double> u(n + 1, 0.0), v(n + 1, 0.0);
  std::vector<std::size_t> row_of(n + 1, 0), way(n + 1, 0);
  for (std::size_t r = 1; r <= n; ++r) {
    row_of[0] = r;
    std::size_t j0 = 0;
    std::vector<double> minv(n + 1, kInf);
    std::vector<char> used(n + 1, 0);
    do {
      used[j0] = 1;
      const std::size_t i0 = row_of[j0];
      double delta = kInf;
      std::size_t j1 = 0;
      for (std::size_t j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = cost[(i0 - 1) * n + (j - 1)] - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (std::size_t j = 0; j <= n; ++j) {
        if (used[j]) {
          u[row_of[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (row_of[j0] != 0);
    do {  // flip the augmenting path
      const std::size_t j1 = way[j0];
      row_of[j0] = row_of[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<std::size_t> col_of(n, 0);
  for (std::size_t j = 1; j <= n; ++j)
    if (row_of[j] != 0) col_of[row_of[j] - 1] = j - 1;
  return col_of;
}

}  // namespace rescan
