#include "xacktr/kfac/kfac_optimizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <utility>

#include "pending.h"
#include "two_way.h"
#include "xacktr/core/error.h"
#include "xacktr/core/log.h"
#include "xacktr/kfac/refresh_worker.h"

namespace xacktr::kfac {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Greedy split of items into two groups of about equal total cost: largest first into the
// lighter group (ties by index). Items with a negative cost get group -1. Depends on the costs only.
std::vector<int> two_groups(const std::vector<double>& cost) {
  std::vector<std::size_t> order(cost.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return cost[x] > cost[y]; });
  std::vector<int> group(cost.size(), -1);
  double load[2] = {0.0, 0.0};
  for (const std::size_t i : order) {
    if (cost[i] < 0.0) continue;
    const int g = load[1] < load[0] ? 1 : 0;
    group[i] = g;
    load[g] += cost[i];
  }
  return group;
}

}  // namespace

KfacOptimizer::KfacOptimizer(std::vector<LayerShape> layers, KfacConfig config)
    : layers_(std::move(layers)), config_(config) {
  config_.validate();
  if (layers_.empty()) throw_invalid_argument("kfac: at least one layer is required");
  for (const auto& shape : layers_) {
    validate_layer_shape(shape);
    methods_.push_back(select_inverse_method(shape, config_));
    names_.push_back(shape.name);
    factors_.emplace_back(shape);
    velocity_.push_back(Eigen::MatrixXf::Zero(shape.out, shape.in_with_bias));
    update_scratch_.emplace_back(shape.out, shape.in_with_bias);
  }
  // Two statistics groups of about equal cost (per example: used A rows x in^2 + rows x out^2,
  // each times 1 + 128 / width: a rank update of a narrow factor does less per multiply-add,
  // e.g. conv1's 257-wide A costs 1.7x the fc's 3137-wide one per term, `kfac_bench --layers`):
  // the costliest layer's A update is cut at a column into two parts, one per group (see
  // KroneckerFactors::begin_fold), the other layers go largest first into the lighter group, and
  // the cut then evens the two out (part 1, columns [c, n), costs ((n - c) / n)^2 of the A
  // update). Depends on the shapes and config only.
  std::vector<double> cost(layers_.size()), a_cost(layers_.size());
  auto syrk_cost = [](double rows, double width) { return rows * width * width * (1.0 + 128.0 / width); };
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    const LayerShape& s = layers_[i];
    const double stride = statistics_location_stride(s, config_);
    a_cost[i] = syrk_cost(s.spatial_locations / stride, s.in_with_bias);
    cost[i] = a_cost[i] + syrk_cost(s.spatial_locations, s.out);
  }
  const auto costliest = static_cast<std::size_t>(std::max_element(cost.begin(), cost.end()) - cost.begin());
  {
    std::vector<double> others = cost;
    others[costliest] = -1.0;
    stats_group_ = two_groups(others);
    double load[2] = {0.0, 0.0};
    for (std::size_t i = 0; i < layers_.size(); ++i) {
      if (stats_group_[i] >= 0) load[stats_group_[i]] += cost[i];
    }
    // Part 0 (G and A's columns [0, c)) costs cost - a f, part 1 a f: load0 + cost - a f = load1 + a f.
    const double a = a_cost[costliest];
    const double f = std::clamp((load[0] + cost[costliest] - load[1]) / (2.0 * a), 0.0, 1.0);
    const Eigen::Index n = layers_[costliest].in_with_bias;
    stats_split_column_ = std::clamp<Eigen::Index>(std::llround(static_cast<double>(n) * (1.0 - std::sqrt(f))), 0, n);
    stats_split_layer_ = costliest;
  }
  // Apply groups of the exact-damping layers (cost out * in * (out + in) per layer), the same
  // greedy split; factored layers (-1) split themselves.
  std::vector<double> apply_cost(layers_.size(), -1.0);
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    const LayerShape& s = layers_[i];
    if (methods_[i] != InverseMethod::kEigenExactDamping) continue;
    apply_cost[i] = static_cast<double>(s.out) * s.in_with_bias * (static_cast<double>(s.out) + s.in_with_bias);
  }
  apply_group_ = two_groups(apply_cost);
  apply_scratch_.resize(layers_.size());
  if (config_.background_refresh && config_.refresh_lag_updates > 0)
    worker_ = std::make_unique<RefreshWorker>(config_.refresh_thread_nice);
}

KfacOptimizer::~KfacOptimizer() = default;

std::size_t KfacOptimizer::checked(int layer) const {
  if (layer < 0 || static_cast<std::size_t>(layer) >= layers_.size()) {
    throw_invalid_argument("kfac: layer index " + std::to_string(layer) + " out of range (" +
                           std::to_string(layers_.size()) + " layers)");
  }
  return static_cast<std::size_t>(layer);
}

void KfacOptimizer::check_statistics(std::size_t i, const Eigen::Ref<const RowMatrixXf>& a_rows,
                                     const Eigen::Ref<const RowMatrixXf>& g_rows, int batch_size) const {
  const LayerShape& shape = layers_[i];
  const std::string where = "kfac layer '" + shape.name + "': ";
  if (batch_size < 1) throw_invalid_argument(where + "batch_size must be >= 1");
  const Eigen::Index rows = static_cast<Eigen::Index>(batch_size) * shape.spatial_locations;
  if (a_rows.rows() != rows || a_rows.cols() != shape.in_with_bias) {
    throw_invalid_argument(where + "A-side rows are " + std::to_string(a_rows.rows()) + "x" +
                           std::to_string(a_rows.cols()) + ", expected " + std::to_string(rows) + "x" +
                           std::to_string(shape.in_with_bias));
  }
  if (g_rows.rows() != rows || g_rows.cols() != shape.out) {
    throw_invalid_argument(where + "G-side rows are " + std::to_string(g_rows.rows()) + "x" +
                           std::to_string(g_rows.cols()) + ", expected " + std::to_string(rows) + "x" +
                           std::to_string(shape.out));
  }
  const auto bias = a_rows.col(shape.in_with_bias - 1);
  for (Eigen::Index r = 0; r < rows; ++r) {
    if (std::isfinite(bias(r)) && bias(r) != 1.0F) {
      throw_invalid_argument(where + "A-side row " + std::to_string(r) + " has bias column " + std::to_string(bias(r)) +
                             ", expected 1");
    }
  }
}

KroneckerFactors::FoldSettings KfacOptimizer::fold_settings(std::size_t i) const {
  return {.decay = config_.stats_decay,
          .plain_average_batches = std::max(1, config_.cold_iterations),
          .a_row_stride = statistics_location_stride(layers_[i], config_),
          .a_split = i == stats_split_layer_ ? stats_split_column_ : -1};
}

bool KfacOptimizer::fold_statistics(std::size_t i, const Eigen::Ref<const RowMatrixXf>& a_rows,
                                    const Eigen::Ref<const RowMatrixXf>& g_rows, int batch_size,
                                    Eigen::MatrixXf& scratch, std::string* reason) {
  return factors_[i].accumulate(a_rows, g_rows, batch_size, fold_settings(i), scratch, reason);
}

bool KfacOptimizer::accumulate_statistics(int layer, const Eigen::Ref<const RowMatrixXf>& a_rows,
                                          const Eigen::Ref<const RowMatrixXf>& g_rows, int batch_size) {
  const std::size_t i = checked(layer);
  check_statistics(i, a_rows, g_rows, batch_size);
  std::string reason;
  if (!fold_statistics(i, a_rows, g_rows, batch_size, stats_scratch_[0], &reason)) {
    log_warn("kfac layer '" + layers_[i].name + "': statistics batch skipped: " + reason);
    return false;
  }
  return true;
}

int KfacOptimizer::accumulate_all_statistics(std::span<const ConstMatrixView> a_rows,
                                             std::span<const ConstMatrixView> g_rows, int batch_size) {
  if (a_rows.size() != layers_.size() || g_rows.size() != layers_.size()) {
    throw_invalid_argument("kfac statistics: expected " + std::to_string(layers_.size()) + " layers, got " +
                           std::to_string(a_rows.size()) + " and " + std::to_string(g_rows.size()));
  }
  for (std::size_t i = 0; i < layers_.size(); ++i) check_statistics(i, a_rows[i], g_rows[i], batch_size);
  std::vector<std::string> reasons(layers_.size());
  std::vector<std::uint8_t> ok(layers_.size(), 0);
  // The split layer's checks and bookkeeping first, on this thread; then each group folds its
  // layers and its part of the split layer (disjoint memory). Each group has its scratch.
  const std::size_t split = stats_split_layer_;
  KroneckerFactors::FoldPlan plan;
  const KroneckerFactors::FoldStart start = factors_[split].begin_fold(
      a_rows[split], g_rows[split], batch_size, fold_settings(split), stats_scratch_[0], &reasons[split], &plan);
  ok[split] = start != KroneckerFactors::FoldStart::kRejected ? 1 : 0;
  auto group = [&](int which) {
    for (std::size_t i = 0; i < layers_.size(); ++i) {
      if (stats_group_[i] != which) continue;
      ok[i] = fold_statistics(i, a_rows[i], g_rows[i], batch_size, stats_scratch_[static_cast<std::size_t>(which)],
                              &reasons[i])
                  ? 1
                  : 0;
    }
    if (start == KroneckerFactors::FoldStart::kInPlace) factors_[split].fold_part(plan, which);
  };
  detail::run_two_way(
      config_.compute_threads >= 2, [&] { group(0); }, [&] { group(1); });
  int accepted = 0;
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    if (ok[i] != 0) {
      ++accepted;
    } else {
      log_warn("kfac layer '" + layers_[i].name + "': statistics batch skipped: " + reasons[i]);
    }
  }
  return accepted;
}

bool KfacOptimizer::is_request_point(std::int64_t u) const {
  // The first preconditioner is computed inline at update `cold` from all statistics gathered so
  // far ("initial refresh" in process_schedule); scheduled ones take over from cold + interval.
  const std::int64_t first = static_cast<std::int64_t>(config_.cold_iterations) + config_.refresh_interval_updates -
                             config_.refresh_lag_updates;
  return u >= first && (u - first) % config_.refresh_interval_updates == 0;
}

PreconditionerSet KfacOptimizer::compute_from_current() const {
  // The same computation as a scheduled job, inline.
  auto job = make_job(update_count_);
  job->run();
  PreconditionerSet result = std::move(job->result);
  spare_job_ = std::move(job);
  return result;
}

std::unique_ptr<RefreshJob> KfacOptimizer::make_job(std::int64_t consume_at) const {
  // Plain copies of the stored lower triangles into the previous job's buffers (same shapes:
  // no allocation, no page faults); the job mirrors them on its own thread.
  std::unique_ptr<RefreshJob> job = spare_job_ ? std::move(spare_job_) : std::make_unique<RefreshJob>();
  job->a.resize(factors_.size());
  job->g.resize(factors_.size());
  for (std::size_t i = 0; i < factors_.size(); ++i) factors_[i].copy_lower(job->a[i], job->g[i]);
  job->warm_bases.clear();
  job->result = PreconditionerSet{};
  job->methods = methods_;
  job->names = names_;
  job->damping = config_.damping;
  job->low_rank = config_.low_rank_options();
  // Warm start from the preconditioner installed now: fixed by the schedule (installs happen
  // before requests in process_schedule), never by thread timing.
  if (active_ && job->low_rank.warm_start) {
    for (const auto& layer : active_->layers) job->warm_bases.push_back(layer.basis);
  }
  job->consume_at_update = consume_at;
  return job;
}

bool KfacOptimizer::install(PreconditionerSet set, const char* what) {
  if (!set.ok) {
    log_warn(std::string("kfac: ") + what + " rejected (" + set.failure + "); keeping the previous preconditioner");
    return false;
  }
  active_ = std::make_unique<PreconditionerSet>(std::move(set));
  return true;
}

void KfacOptimizer::settle_pending() const {
  if (pending_ && pending_->in_flight) {
    auto job = worker_->take();
    pending_->result = std::make_unique<PreconditionerSet>(std::move(job->result));
    pending_->in_flight = false;
    spare_job_ = std::move(job);
  }
}

void KfacOptimizer::process_schedule(UpdateReport& report) {
  const std::int64_t u = update_count_;
  const auto start = std::chrono::steady_clock::now();
  bool timed = false;
  if (pending_ && pending_->consume_at == u) {
    settle_pending();
    timed = true;
    report.refreshed = install(std::move(*pending_->result), "scheduled refresh");
    pending_.reset();
  }
  if (is_request_point(u)) {
    if (config_.refresh_lag_updates == 0) {
      timed = true;
      report.refreshed = install(compute_from_current(), "refresh") || report.refreshed;
    } else {
      auto job = make_job(u + config_.refresh_lag_updates);
      auto next = std::make_unique<Pending>();
      next->consume_at = job->consume_at_update;
      if (worker_) {
        worker_->submit(std::move(job));
        next->in_flight = true;
      } else {
        timed = true;
        job->run();
        next->result = std::make_unique<PreconditionerSet>(std::move(job->result));
        spare_job_ = std::move(job);
      }
      pending_ = std::move(next);
    }
  }
  if (u >= config_.cold_iterations && !active_) {
    timed = true;
    report.refreshed = install(compute_from_current(), "initial refresh") || report.refreshed;
  }
  if (timed) report.refresh_wait_seconds = seconds_since(start);
}

bool KfacOptimizer::refresh_now() { return install(compute_from_current(), "refresh_now"); }

bool KfacOptimizer::precondition(int layer, const Eigen::Ref<const RowMatrixXf>& gradient, RowMatrixXf& out) const {
  const std::size_t i = checked(layer);
  if (gradient.rows() != layers_[i].out || gradient.cols() != layers_[i].in_with_bias) {
    throw_invalid_argument("kfac precondition: layer '" + layers_[i].name + "' gradient has the wrong shape");
  }
  if (!active_) return false;
  const Eigen::MatrixXf grad = gradient;
  Eigen::MatrixXf result;
  Eigen::MatrixXf work;
  active_->layers[i].apply(grad, result, work);
  out = result;
  return true;
}

}  // namespace xacktr::kfac
