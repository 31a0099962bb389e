// A row-major table of doubles with a fixed number of columns: one contiguous block for a whole clip
// (the per-step records of the IK and the filter; docs/performance.md "Memory per control step": a
// std::vector<VecX> costs a heap block and its header per row).
#pragma once

#include <algorithm>
#include <cassert>
#include <cstring>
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

/// A table whose rows come in runs of equal rows (the support polygons: the same for every step the
/// feet stay where they are): each run's row stored once, with the row it begins at (issue 18: 512 B
/// per control step for the two polygons of the filter's record otherwise). Reads as a Table does;
/// rows are compared bit for bit when appended (NaN padding included).
struct RunTable {
  int cols = 0;
  Table values;  // one row per run
  std::vector<int> begins;  // the first row of each run, increasing (begins[0] = 0)
  int count = 0;  // rows

  RunTable() = default;
  explicit RunTable(int c) : cols(c), values(c) {}
  /// The runs of a dense table.
  explicit RunTable(const Table& dense) : RunTable(dense.cols) {
    for (int r = 0; r < dense.rows(); ++r) append(dense[r]);
  }
  int rows() const { return count; }
  int runs() const { return static_cast<int>(begins.size()); }
  /// The run holding row r (0 <= r < rows()).
  int runOf(int r) const {
    return static_cast<int>(std::upper_bound(begins.begin(), begins.end(), r) - begins.begin()) - 1;
  }
  double operator()(int r, int c) const { return values(runOf(r), c); }
  Eigen::Map<const VecX> operator[](int r) const { return values[runOf(r)]; }
  template <typename V>
  void append(const V& row) {
    assert(row.size() == cols);
    bool same = !begins.empty();
    if (same) {
      const double* last = values.data.data() + values.data.size() - static_cast<size_t>(cols);
      for (int c = 0; c < cols && same; ++c) {
        const double a = last[c], b = row(c);
        same = std::memcmp(&a, &b, sizeof a) == 0;
      }
    }
    if (!same) {
      for (int c = 0; c < cols; ++c) values.append(static_cast<double>(row(c)));
      begins.push_back(count);
    }
    ++count;
  }
  /// Rows [first, first + n) written densely to out (n × cols doubles, row-major).
  void copyRows(int first, int n, double* out) const {
    if (n <= 0) return;
    int run = runOf(first);
    for (int r = first; r < first + n; ++r, out += cols) {
      while (run + 1 < runs() && begins[static_cast<size_t>(run + 1)] <= r) ++run;
      std::copy_n(values.data.data() + static_cast<size_t>(run) * cols, cols, out);
    }
  }
  /// The whole table, densely.
  Table dense() const {
    Table t(cols);
    t.resizeRows(count);
    copyRows(0, count, t.data.data());
    return t;
  }
  /// rows() becomes n <= rows() (the runs past it dropped).
  void truncate(int n) {
    if (n >= count) return;
    const int keep = n > 0 ? runOf(n - 1) + 1 : 0;
    begins.resize(static_cast<size_t>(keep));
    values.resizeRows(keep);
    count = n;
  }
};

}  // namespace mrac
