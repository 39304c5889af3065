#pragma once
// The row of each entry of a CSR list (rows 0..rows−1 from offsets[r] to
// offsets[r + 1]): how many rows after the first have begun by it. Flat loops
// over entries then need no loop per row, whose one or two turns would cost a
// mispredicted exit each.

#include <numeric>
#include <vector>

namespace segsweep {

inline void entry_rows(const int* offsets, int rows, std::vector<int>& row) {
  row.assign(std::size_t(rows > 0 ? offsets[rows] : 0) + 1, 0);
  for (int r = 1; r < rows; ++r) ++row[offsets[r]];
  std::partial_sum(row.begin(), row.end(), row.begin());
}

}  // namespace segsweep
