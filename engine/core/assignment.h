#pragma once
// Minimum-cost assignment (Kuhn-Munkres with potentials, O(n^3)): the one-to-one matching of n rows to n
// columns of a square cost matrix whose summed cost is smallest. Used where identities are matched, e.g.
// lookalike objects to the places the scan shows them (engine/arrange/lookalikes.h).
#include <cstddef>
#include <vector>

namespace rescan {

// `cost`: n x n, row-major (cost[r * n + c]), every entry finite. Returns, per row, the column assigned to
// it. Deterministic: the same matrix always gives the same matching (ties broken by the algorithm's fixed
// scan order). Throws InvalidArgument when cost.size() != n * n or an entry is not finite.
std::vector<std::size_t> minCostAssignment(const std::vector<double>& cost, std::size_t n);

}  // namespace rescan
