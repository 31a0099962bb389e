#include "mrac/formats/page_record.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>

#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/robot_snapshots.hpp"
#include "mrac/formats/robot_viewer.hpp"

namespace mrac::formats {

namespace {

// The page's tables of a record (Table* or, of a const one, const Table*), in the order of kPageDatasets.
template <typename Record>
auto pageTables(Record& r) {
  using T = std::conditional_t<std::is_const_v<Record>, const Table*, Table*>;
  return std::vector<T>{
      &r.time,           &r.q,     &r.reference_q,   &r.zmp_reference,       &r.zmp_output,  &r.torso_desired,
      &r.torso_modified, &r.delta, &r.preview,       &r.foot_zmp[0],         &r.foot_zmp[1], &r.foot_force[0],
      &r.foot_force[1],  &r.mode,  &r.support_count, &r.support_shrunk_count};
}
struct Dataset {
  const char* name;
  bool optional;  // absent in some outputs (reference/q without the reference motion; older files)
};
const Dataset kPageDatasets[] = {{"time", false},
                                 {"q", false},
                                 {"reference/q", true},
                                 {"zmp/reference", false},
                                 {"zmp/output", false},
                                 {"torso/desired", false},
                                 {"torso/modified", false},
                                 {"torso/delta", false},
                                 {"torso/preview", true},
                                 {"feet/right/zmp", false},
                                 {"feet/left/zmp", false},
                                 {"feet/right/force", false},
                                 {"feet/left/force", false},
                                 {"status/mode", false},
                                 {"support/polygon_count", false},
                                 {"support/shrunk_count", false}};

// What the page plots of a row, as numbers: its series (html_report.cpp: the ZMPs, the torso positions,
// δ, the preview, the foot ZMPs and forces, and the support's extents that the bands draw).
constexpr int kSeries = 4 + 4 + 5 + 2 + 8 + 8;

double at(const Table& t, int row, int col) { return row < t.rows() && col < t.cols ? t(row, col) : 0.0; }

// The extent along `axis` of a row's polygon, as Band::at (html_report.cpp) computes it: NaN when none.
void extent(const RunTable& poly, const Table& count, int row, int axis, double& lo, double& hi) {
  lo = INFINITY, hi = -INFINITY;
  if (row < poly.rows() && row < count.rows()) {
    const int k = std::clamp(static_cast<int>(count(row, 0)), 0, poly.cols / 2);
    for (int v = 0; v < k; ++v) {
      const double c = poly(row, 2 * v + axis);
      lo = std::min(lo, c), hi = std::max(hi, c);
    }
  }
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = hi = NAN;
}

void seriesOf(const ClipResult& b, int i, double* s) {
  int k = 0;
  for (int a = 0; a < 2; ++a) {
    s[k++] = at(b.zmp_reference, i, a), s[k++] = at(b.zmp_output, i, a);
    s[k++] = at(b.torso_desired, i, a), s[k++] = at(b.torso_modified, i, a);
    s[k++] = at(b.preview, i, a);
  }
  for (int c = 0; c < 5; ++c) s[k++] = at(b.delta, i, c);
  for (int f = 0; f < 2; ++f)
    for (int c : {0, 1}) s[k++] = at(b.foot_zmp[f], i, c);
  for (int f = 0; f < 2; ++f)
    for (int c : {0, 2}) s[k++] = at(b.foot_force[f], i, c);
  for (const auto& [poly, count] :
       {std::pair{&b.support, &b.support_count}, {&b.support_shrunk, &b.support_shrunk_count}})
    for (int axis = 0; axis < 2; ++axis) {
      extent(*poly, *count, i, axis, s[k], s[k + 1]);
      k += 2;
    }
}

bool differ(double a, double b) { return std::memcmp(&a, &b, sizeof a) != 0; }

// The selection (page_record.hpp) over the rows of a record given in order, in blocks.
class RowSelector {
 public:
  explicit RowSelector(int steps)
      : steps_(steps), bucket_(std::max(1, (steps + kPageBuckets - 1) / kPageBuckets)), keep_(steps, false) {
    std::fill(std::begin(min_at_), std::end(min_at_), -1);
    std::fill(std::begin(max_at_), std::end(max_at_), -1);
  }
  void add(const ClipResult& b, int rows, int first) {
    double s[kSeries];
    for (int i = 0; i < rows; ++i) {
      const int k = first + i;
      seriesOf(b, i, s);
      const double changes[3] = {at(b.mode, i, 0), at(b.support_count, i, 0), at(b.support_shrunk_count, i, 0)};
      if (k % bucket_ == 0) {  // a bucket begins: the last one's extremes
        close();
        keep(k);
      }
      if (k + 1 == steps_ || (k + 1) % bucket_ == 0) keep(k);  // its last step
      for (int c = 0; c < kSeries; ++c) {
        const bool finite = std::isfinite(s[c]);
        if (k > 0 && finite != finite_[c]) keep(k - 1), keep(k);  // a gap begins or ends
        finite_[c] = finite;
        if (!finite) continue;
        if (min_at_[c] < 0 || s[c] < min_[c]) min_[c] = s[c], min_at_[c] = k;
        if (max_at_[c] < 0 || s[c] > max_[c]) max_[c] = s[c], max_at_[c] = k;
      }
      for (int c = 0; c < 3; ++c) {
        if (k > 0 && differ(changes[c], last_[c])) keep(k - 1), keep(k);
        last_[c] = changes[c];
      }
    }
  }
  std::vector<bool> finish() {
    close();
    return std::move(keep_);
  }

 private:
  void keep(int k) { keep_[static_cast<size_t>(k)] = true; }
  void close() {
    for (int c = 0; c < kSeries; ++c) {
      if (min_at_[c] >= 0) keep(min_at_[c]);
      if (max_at_[c] >= 0) keep(max_at_[c]);
      min_at_[c] = max_at_[c] = -1;
    }
  }
  int steps_, bucket_;
  std::vector<bool> keep_;
  double min_[kSeries] = {}, max_[kSeries] = {}, last_[3] = {};
  int min_at_[kSeries] = {}, max_at_[kSeries] = {};
  bool finite_[kSeries] = {};
};

// The rows of `src` (rows [0, n), the output's steps first ...) whose step is kept, appended to p.
void gather(PageRecord& p, const ClipResult& src, int n, int first, const std::vector<bool>& keep) {
  std::vector<Table*> to = pageTables(p.rows);
  const std::vector<const Table*> from = pageTables(src);
  for (int i = 0; i < n; ++i) {
    const int k = first + i;
    if (!keep[static_cast<size_t>(k)]) continue;
    p.step.push_back(k);
    for (size_t t = 0; t < to.size(); ++t)
      if (from[t]->rows() >= n && from[t]->cols > 0) to[t]->append((*from[t])[i]);
    p.rows.support.append(src.support[i]);
    p.rows.support_shrunk.append(src.support_shrunk[i]);
  }
}

void start(PageRecord& p, const ClipResult& like, int steps) {
  p.steps = steps;
  p.rows.rate = like.rate, p.rows.lead_in = like.lead_in, p.rows.clip_end = like.clip_end;
  p.rows.joint_names = like.joint_names;
}

// The viewer's and the snapshots' steps, to the selection; the snapshots' times resolved on `whole`
// (its time column: every step).
void keepFrames(PageRecord& p, const ClipResult& whole, const std::vector<double>& snapshot_times,
                std::vector<bool>& keep) {
  for (int k : viewerSteps(p.steps, whole.rate)) keep[static_cast<size_t>(k)] = true;
  for (double t : snapshot_times) {
    const int k = nearestRecordedStep(whole, t);
    keep[static_cast<size_t>(k)] = true;
    p.snapshot_times.push_back(whole.time(k, 0));
  }
}

}  // namespace

PageRecord pageRecord(const ClipResult& r, const std::vector<double>& snapshot_times) {
  PageRecord p;
  const int n = r.steps();
  start(p, r, n);
  {
    std::vector<Table*> to = pageTables(p.rows);
    const std::vector<const Table*> from = pageTables(r);
    for (size_t t = 0; t < to.size(); ++t) to[t]->cols = from[t]->cols;
  }
  std::vector<bool> keep(static_cast<size_t>(n), true);
  if (n > kPageAllSteps) {
    RowSelector sel(n);
    sel.add(r, n, 0);
    keep = sel.finish();
    keepFrames(p, r, snapshot_times.empty() ? defaultSnapshotTimes(r) : snapshot_times, keep);
  } else {
    p.snapshot_times = snapshot_times;
  }
  gather(p, r, n, 0, keep);
  return p;
}

PageRecord pageRecordFromOutput(const std::string& h5, const ClipResult& scalars, int nq) {
  const ClipOutputBlocks file(h5);
  const int n = file.steps();
  PageRecord p;
  start(p, scalars, n);
  ClipResult block;  // rows of the page's tables (and the polygons) read from the file
  std::vector<Table*> tables = pageTables(block);
  std::vector<bool> present;
  std::vector<Table*> to = pageTables(p.rows);
  for (size_t t = 0; t < tables.size(); ++t) {
    const std::string name = kPageDatasets[t].name;
    present.push_back(!kPageDatasets[t].optional || file.has(name));
    if (name == "q" || name == "reference/q") tables[t]->cols = nq;
    to[t]->cols = tables[t]->cols;
  }
  constexpr int kBlock = 1024;
  auto read = [&](int first, int rows, bool series_only) {
    for (size_t t = 0; t < tables.size(); ++t) {
      const std::string name = kPageDatasets[t].name;
      if (!present[t] || (series_only && (name == "q" || name == "reference/q"))) {
        tables[t]->data.clear();
        continue;
      }
      file.read(name, tables[t]->cols, first, rows, *tables[t]);
    }
    Table dense;
    for (const auto& [name, poly] :
         {std::pair{"support/polygon", &block.support}, {"support/shrunk", &block.support_shrunk}}) {
      dense.cols = poly->cols;
      file.read(name, poly->cols, first, rows, dense);
      *poly = RunTable(dense);
    }
  };
  std::vector<bool> keep(static_cast<size_t>(n), true);
  if (n > kPageAllSteps) {
    RowSelector sel(n);
    SnapshotSpan span;
    for (int first = 0; first < n; first += kBlock) {
      const int rows = std::min(kBlock, n - first);
      read(first, rows, true);
      sel.add(block, rows, first);
      for (int i = 0; i < rows; ++i)
        span.add(block.time(i, 0), true, block.delta(i, 3), block.delta(i, 4), true, block.mode(i, 0));
    }
    keep = sel.finish();
    ClipResult times;  // the time column whole (8 B a step) for the snapshots' nearest steps
    file.read("time", 1, 0, n, times.time);
    times.rate = scalars.rate, times.lead_in = scalars.lead_in;
    keepFrames(p, times, span.times(times), keep);
  }
  for (int first = 0; first < n; first += kBlock) {
    const int rows = std::min(kBlock, n - first);
    if (std::none_of(keep.begin() + first, keep.begin() + first + rows, [](bool b) { return b; })) continue;
    read(first, rows, false);
    gather(p, block, rows, first, keep);
  }
  return p;
}

}  // namespace mrac::formats
