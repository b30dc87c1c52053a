#pragma once
// Exact quantiles of columns too long to hold in memory: radix selection over the data read again
// pass by pass, in memory that does not depend on their length. The values are those of
// quantile(values, p) (type 7 on the finite values), bit for bit.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "util/function_ref.h"

namespace ftcmc::stats {

/// A block of values, each belonging to one of G groups (a campaign's variants, say).
using GroupedBlock = FunctionRef<void(const double* values, const std::uint32_t* groups, std::size_t n)>;
/// One pass over the data: hands every block, in order, to the visitor. It is called several times
/// and must give the same values each time.
using GroupedPass = FunctionRef<void(GroupedBlock)>;

/// For each group g < G, the type-7 quantiles of its finite values at `levels` (NaN if it has none):
/// result[g][i]. Exact; memory O(G x levels x 2^12); a few passes (two or three for most data, at
/// most eight).
std::vector<std::vector<double>> grouped_quantiles(GroupedPass pass, std::size_t groups, const std::vector<double>& levels);

}  // namespace ftcmc::stats
