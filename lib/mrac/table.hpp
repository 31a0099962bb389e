// A row-major table of doubles with a fixed number of columns: one contiguous block for a whole clip
// (the per-step records of the IK and the filter; docs/performance.md "Memory per control step": a
// std::vector<VecX> costs a heap block and its header per row).
#pragma once

#include <algorithm>
#include <cassert>
#include <functional>
#include <vector>

#include "mrac/spatial.hpp"

namespace mrac {

struct Table {
  int cols = 0;
  std::vector<double> data;
  Table() = default;
  explicit Table(int c) : cols(c) {}
  int rows() const { return cols ? static_cast<int>(data.size() / cols) : 0; }
  double operator()(int r, int c) const { return data[static_cast<size_t>(r) * cols + c]; }
  template <typename V>
  void append(const V& row) {
    for (int c = 0; c < cols; ++c) data.push_back(row(c));
  }
  void append(double x) { data.push_back(x); }
  void reserve(int rows) { data.reserve(static_cast<size_t>(rows) * cols); }

  // Rows as vectors (views into the table: valid until it grows).
  int size() const { return rows(); }
  Eigen::Map<VecX> operator[](int r) { return Eigen::Map<VecX>(data.data() + static_cast<size_t>(r) * cols, cols); }
  Eigen::Map<const VecX> operator[](int r) const {
    return Eigen::Map<const VecX>(data.data() + static_cast<size_t>(r) * cols, cols);
  }
  Eigen::Map<VecX> back() { return (*this)[rows() - 1]; }
  Eigen::Map<const VecX> back() const { return (*this)[rows() - 1]; }
  /// Appends a row (it may be one of this table's: t.push_back(t.back())); the first row of a table
  /// without columns sets them.
  void push_back(const Eigen::Ref<const VecX>& row) {
    if (cols == 0 && data.empty()) cols = static_cast<int>(row.size());
    assert(row.size() == cols);
    const size_t n = data.size();
    const std::less_equal<const double*> le;
    const bool own = n > 0 && le(data.data(), row.data()) && !le(data.data() + n, row.data());
    const size_t at = own ? static_cast<size_t>(row.data() - data.data()) : 0;
    const double* from = row.data();
    data.resize(n + static_cast<size_t>(cols));  // may move the table, and an own row with it
    if (own) from = data.data() + at;
    std::copy(from, from + cols, data.begin() + static_cast<long>(n));
  }
  /// rows() becomes n (new rows zero).
  void resizeRows(int n) { data.resize(static_cast<size_t>(n) * cols); }
  /// Frees the storage (the columns stay).
  void release() { std::vector<double>().swap(data); }
};

}  // namespace mrac
