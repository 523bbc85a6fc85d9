// kfac_bench --accuracy [--checkpoint FILE]: the low-rank A side (kLowRankFactoredDamping)
// against the exact factored damping it approximates (kCholeskyFactoredDamping) on the paper
// net's fc layer (A 3137 x 3137, G 512 x 512), for several ranks and power iterations: refresh
// and apply thread CPU seconds, relative error ||P~ g - P g|| / ||P g|| and cosine(P~ g, P g).
// Factors: (1) synthetic, ReLU features of a 512-dim latent with a power-law spectrum over 4,000
// samples (full rank after the ReLU); (2) with --checkpoint, the live fc factors of a
// `xacktr train` run (checkpoint.xckpt; the K-FAC state is found by its layer-shape record).
// Gradients: i.i.d. Gaussian, and Fisher-distributed ones L_G Z L_A^T (Z i.i.d.; covariance
// A (x) G, the K-FAC model of a gradient), which weight A's leading directions as real ones do.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "bench_timing.h"
#include "xacktr/core/binary_io.h"
#include "xacktr/core/file_io.h"
#include "xacktr/core/rng.h"
#include "xacktr/kfac/factors.h"
#include "xacktr/kfac/preconditioner.h"

using namespace xacktr::kfac;
using xacktr::bench::thread_cpu_seconds;

namespace {

Eigen::MatrixXf gaussian(xacktr::Rng& rng, Eigen::Index rows, Eigen::Index cols) {
  Eigen::MatrixXf m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.normal());
  return m;
}

// A of ReLU(z M + b) with a 512-dim latent z whose scales decay as i^-0.7, plus the bias input.
Eigen::MatrixXf synthetic_a(xacktr::Rng& rng, Eigen::Index in_with_bias, Eigen::Index samples) {
  const Eigen::Index latent = 512;
  Eigen::MatrixXf z = gaussian(rng, samples, latent);
  for (Eigen::Index j = 0; j < latent; ++j) z.col(j) *= std::pow(static_cast<float>(j + 1), -0.7F);
  const Eigen::MatrixXf mix = gaussian(rng, latent, in_with_bias - 1);
  RowMatrixXf rows(samples, in_with_bias);
  rows.leftCols(in_with_bias - 1) = ((z * mix).array() + 0.3F).matrix();
  rows.leftCols(in_with_bias - 1) = rows.leftCols(in_with_bias - 1).cwiseMax(0.0F);
  rows.col(in_with_bias - 1).setOnes();
  Eigen::MatrixXf a;
  batch_covariance(rows, 1.0F / static_cast<float>(samples), a);
  return a;
}

Eigen::MatrixXf synthetic_g(xacktr::Rng& rng, Eigen::Index out, Eigen::Index samples) {
  Eigen::MatrixXf z = gaussian(rng, samples, out);
  const Eigen::MatrixXf mix = gaussian(rng, out, out);
  for (Eigen::Index j = 0; j < out; ++j) z.col(j) *= 0.01F * std::pow(static_cast<float>(j + 1), -0.5F);
  const RowMatrixXf rows = z * mix;
  Eigen::MatrixXf g;
  batch_covariance(rows, 1.0F / static_cast<float>(samples), g);
  return g;
}

// ||x - y|| / ||y|| and the cosine of x and y (as flat vectors), in double.
double rel(const Eigen::MatrixXf& x, const Eigen::MatrixXf& y) {
  return static_cast<double>((x - y).norm()) / static_cast<double>(y.norm());
}

double cosine(const Eigen::MatrixXf& x, const Eigen::MatrixXf& y) {
  return x.cast<double>().cwiseProduct(y.cast<double>()).sum() / (x.cast<double>().norm() * y.cast<double>().norm());
}

// The K-FAC state inside a TRUN checkpoint starts with u32 version, u32 layer count 6 and the
// conv1 shape record {u8 1, i32 257, i32 32, i32 400}; the fc layer is the fourth.
bool live_fc_factors(const std::string& path, Eigen::MatrixXf& a, Eigen::MatrixXf& g) {
  const std::vector<std::uint8_t> bytes = xacktr::read_file(path);
  std::vector<std::uint8_t> key;
  xacktr::ByteWriter kw(key);
  kw.put(std::uint32_t{6});
  kw.put(std::uint8_t{1});
  kw.put(std::int32_t{257});
  kw.put(std::int32_t{32});
  kw.put(std::int32_t{400});
  const auto it = std::search(bytes.begin(), bytes.end(), key.begin(), key.end());
  if (it == bytes.end() || it - bytes.begin() < 4) return false;
  const auto at = static_cast<std::size_t>(it - bytes.begin()) - 4;
  xacktr::ByteReader r(std::span<const std::uint8_t>(bytes).subspan(at), path);
  const auto version = r.get<std::uint32_t>();
  const auto count = r.get<std::uint32_t>();
  std::vector<LayerShape> shapes;
  for (std::uint32_t i = 0; i < count; ++i) {
    LayerShape s;
    s.kind = static_cast<LayerKind>(r.get<std::uint8_t>());
    s.in_with_bias = r.get<std::int32_t>();
    s.out = r.get<std::int32_t>();
    s.spatial_locations = r.get<std::int32_t>();
    shapes.push_back(s);
  }
  const auto updates = r.get<std::int64_t>();
  (void)r.get<std::int64_t>();
  std::printf("checkpoint %s: kfac state version %u, %lld updates\n", path.c_str(), version,
              static_cast<long long>(updates));
  for (std::uint32_t i = 0; i < count; ++i) {
    KroneckerFactors f(shapes[i]);
    f.load(r, version);
    std::vector<float> velocity(static_cast<std::size_t>(shapes[i].out) *
                                static_cast<std::size_t>(shapes[i].in_with_bias));
    r.get_array(std::span(velocity), "velocity");
    if (i == 3) {
      std::printf("fc factors from %lld statistics batches\n", static_cast<long long>(f.batches()));
      a = f.a();
      g = f.g();
      return true;
    }
  }
  return false;
}

void spectrum_summary(const char* name, const Eigen::MatrixXf& m, float shift) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m.cast<double>(), Eigen::EigenvaluesOnly);
  const Eigen::VectorXd e = eig.eigenvalues().reverse().cwiseMax(0.0);
  const double total = e.sum();
  std::printf("%s (%ld wide): trace %.4g, damping shift %.4g; eigenvalue", name, static_cast<long>(e.size()), total,
              static_cast<double>(shift));
  for (const Eigen::Index k : {1, 16, 32, 64, 128, 256, 512, 1024}) {
    if (k <= e.size()) std::printf(" %ld: %.4g", static_cast<long>(k), e(k - 1));
  }
  std::printf("; trace share of the top");
  for (const Eigen::Index k : {32, 64, 128, 256, 512}) {
    if (k < e.size()) std::printf(" %ld: %.4f", static_cast<long>(k), e.head(k).sum() / total);
  }
  std::printf("; eigenvalues above the shift: %ld, above 1%% of it: %ld\n",
              static_cast<long>((e.array() > static_cast<double>(shift)).count()),
              static_cast<long>((e.array() > 0.01 * static_cast<double>(shift)).count()));
}

// The exact factored damping: Cholesky A side, dense G-side inverse.
LowRankOptions dense_g() {
  LowRankOptions o;
  o.g_tolerance = 0.0F;
  return o;
}

// Warm start on live factors: `a_previous` from a checkpoint some updates before `a`. The
// previous refresh is a cold one on a_previous (rank 256, default options); then the current
// factors are refreshed cold (Gaussian sketch, 1 power iteration: 3 products) and warm (from the
// previous basis, 2 products), and chained warm (4 more warm refreshes, each from the last).
void compare_warm(const Eigen::MatrixXf& a_previous, const Eigen::MatrixXf& a, const Eigen::MatrixXf& g,
                  float damping) {
  xacktr::Rng rng(13);
  std::string failure;
  LayerPreconditioner exact, previous, cold, warm;
  LowRankOptions options = dense_g();  // A side alone; defaults: rank 256, oversampling 32, 1 power iteration
  if (!exact.compute(InverseMethod::kCholeskyFactoredDamping, a, g, damping, &failure, dense_g()) ||
      !previous.compute(InverseMethod::kLowRankFactoredDamping, a_previous, g, damping, &failure, options)) {
    std::printf("warm start: failed: %s\n", failure.c_str());
    return;
  }
  double t0 = thread_cpu_seconds();
  const bool cold_ok = cold.compute(InverseMethod::kLowRankFactoredDamping, a, g, damping, &failure, options);
  const double cold_s = thread_cpu_seconds() - t0;
  t0 = thread_cpu_seconds();
  const bool warm_ok =
      warm.compute(InverseMethod::kLowRankFactoredDamping, a, g, damping, &failure, options, &previous.basis);
  const double warm_s = thread_cpu_seconds() - t0;
  if (!cold_ok || !warm_ok) {
    std::printf("warm start: failed: %s\n", failure.c_str());
    return;
  }
  LayerPreconditioner chained = warm;
  for (int i = 0; i < 4; ++i) {
    LayerPreconditioner next;
    if (!next.compute(InverseMethod::kLowRankFactoredDamping, a, g, damping, &failure, options, &chained.basis)) return;
    chained = next;
  }
  const Eigen::Index out = g.rows(), in = a.rows();
  Eigen::MatrixXf ja = a, jg = g;
  ja.diagonal().array() += 1e-6F * a.diagonal().mean();
  jg.diagonal().array() += 1e-6F * g.diagonal().mean();
  const Eigen::MatrixXf la = Eigen::LLT<Eigen::MatrixXf>(ja).matrixL();
  const Eigen::MatrixXf lg = Eigen::LLT<Eigen::MatrixXf>(jg).matrixL();
  const Eigen::MatrixXf iid = gaussian(rng, out, in);
  const Eigen::MatrixXf fisher = lg * gaussian(rng, out, in) * la.transpose();
  const double drift = static_cast<double>((a - a_previous).norm() / a.norm());
  std::printf("\nwarm start (live, previous checkpoint): ||A - A_prev|| / ||A|| = %.4f\n", drift);
  std::printf("%-26s | %9s | %-17s | %-17s\n", "refresh (rank 256)", "refresh s", "iid: rel.err cos",
              "fisher: rel.err cos");
  Eigen::MatrixXf p_iid, p_fisher, work;
  exact.apply(iid, p_iid, work);
  exact.apply(fisher, p_fisher, work);
  auto row = [&](const char* what, const LayerPreconditioner& p, double seconds) {
    Eigen::MatrixXf q_iid, q_fisher;
    p.apply(iid, q_iid, work);
    p.apply(fisher, q_fisher, work);
    std::printf("%-26s | %9.3f | %8.4f %8.5f | %8.4f %8.5f\n", what, seconds, rel(q_iid, p_iid), cosine(q_iid, p_iid),
                rel(q_fisher, p_fisher), cosine(q_fisher, p_fisher));
  };
  row("cold, 1 power iteration", cold, cold_s);
  row("warm from previous basis", warm, warm_s);
  row("warm, 5 chained", chained, warm_s);
}

void compare(const char* name, const Eigen::MatrixXf& a, const Eigen::MatrixXf& g, float damping, bool spectrum) {
  xacktr::Rng rng(11);
  LayerPreconditioner exact;
  std::string failure;
  double t0 = thread_cpu_seconds();
  if (!exact.compute(InverseMethod::kCholeskyFactoredDamping, a, g, damping, &failure, dense_g())) {
    std::printf("%s: exact factored damping failed: %s\n", name, failure.c_str());
    return;
  }
  const double exact_refresh = thread_cpu_seconds() - t0;
  if (spectrum) {
    spectrum_summary("A", a, exact.pi * std::sqrt(damping));
    spectrum_summary("G", g, std::sqrt(damping) / exact.pi);
  }
  // Gradients: i.i.d. and Fisher-distributed (A, G undamped square roots via a jittered LLT).
  const Eigen::Index out = g.rows(), in = a.rows();
  const Eigen::MatrixXf iid = gaussian(rng, out, in);
  Eigen::MatrixXf ja = a, jg = g;
  ja.diagonal().array() += 1e-6F * a.diagonal().mean();
  jg.diagonal().array() += 1e-6F * g.diagonal().mean();
  const Eigen::MatrixXf la = Eigen::LLT<Eigen::MatrixXf>(ja).matrixL();
  const Eigen::MatrixXf lg = Eigen::LLT<Eigen::MatrixXf>(jg).matrixL();
  const Eigen::MatrixXf fisher = lg * gaussian(rng, out, in) * la.transpose();
  Eigen::MatrixXf p_iid, p_fisher, work;
  t0 = thread_cpu_seconds();
  exact.apply(iid, p_iid, work);
  const double exact_apply = thread_cpu_seconds() - t0;
  exact.apply(fisher, p_fisher, work);
  std::printf("\n%s: exact factored damping (Cholesky): refresh %.3f s, apply %.4f s (thread CPU, 1 thread)\n", name,
              exact_refresh, exact_apply);
  std::printf("%-5s %-5s | %9s %9s | %-17s | %-17s\n", "rank", "iters", "refresh s", "apply s", "iid: rel.err cos",
              "fisher: rel.err cos");
  // Refresh and apply thread CPU and errors of one approximation; false if its refresh failed.
  struct Measured {
    double refresh = 0.0, apply = 0.0;
    Eigen::Index g_kept = 0;
  };
  auto measure = [&](const LowRankOptions& options, Measured& m, std::string& text) {
    LayerPreconditioner approx;
    double start = thread_cpu_seconds();
    if (!approx.compute(InverseMethod::kLowRankFactoredDamping, a, g, damping, &failure, options)) {
      text = "failed: " + failure;
      return false;
    }
    m.refresh = thread_cpu_seconds() - start;
    Eigen::MatrixXf q_iid, q_fisher;
    start = thread_cpu_seconds();
    approx.apply(iid, q_iid, work);
    m.apply = thread_cpu_seconds() - start;
    approx.apply(fisher, q_fisher, work);
    m.g_kept = approx.g_v.cols() == 0 ? out : approx.g_v.cols();
    char line[160];
    std::snprintf(line, sizeof line, "%9.3f %9.4f | %8.4f %8.5f | %8.4f %8.5f", m.refresh, m.apply, rel(q_iid, p_iid),
                  cosine(q_iid, p_iid), rel(q_fisher, p_fisher), cosine(q_fisher, p_fisher));
    text = line;
    return true;
  };
  for (const int rank : {64, 128, 256, 512}) {
    for (const int iters : {1, 2}) {
      LowRankOptions options = dense_g();  // the A side alone
      options.rank = rank;
      options.power_iterations = iters;
      Measured m;
      std::string text;
      (void)measure(options, m, text);
      std::printf("%-5d %-5d | %s\n", rank, iters, text.c_str());
    }
  }
  // The G side's truncation at the default A side (rank 256, 1 power iteration).
  std::printf("%-9s %-6s | %9s %9s | %-17s | %-17s\n", "g_tol", "G kept", "refresh s", "apply s", "iid: rel.err cos",
              "fisher: rel.err cos");
  for (const float tolerance : {0.0F, 0.01F, 0.02F, 0.05F, 0.1F}) {
    LowRankOptions options;
    options.g_tolerance = tolerance;
    Measured m;
    std::string text;
    const bool ok = measure(options, m, text);
    std::printf("%-9.3g %-6ld | %s\n", static_cast<double>(tolerance), static_cast<long>(ok ? m.g_kept : 0),
                text.c_str());
  }
}

}  // namespace

int run_accuracy(const std::string& checkpoint, const std::string& previous, float damping, bool spectrum) {
  std::printf(
      "kfac_bench --accuracy: fc layer, low-rank A side vs exact factored damping, damping %g, Eigen %d.%d.%d, "
      "SIMD %s\n",
      static_cast<double>(damping), EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION,
      Eigen::SimdInstructionSetsInUse());
  xacktr::Rng rng(5);
  const Eigen::MatrixXf a = synthetic_a(rng, 3137, 4000);
  const Eigen::MatrixXf g = synthetic_g(rng, 512, 4000);
  compare("synthetic (ReLU, 4000 samples)", a, g, damping, spectrum);
  if (!checkpoint.empty()) {
    Eigen::MatrixXf la, lg;
    if (!live_fc_factors(checkpoint, la, lg)) {
      std::fprintf(stderr, "kfac_bench: %s: no K-FAC state of the paper net found\n", checkpoint.c_str());
      return 1;
    }
    compare("live (checkpoint)", la, lg, damping, spectrum);
    if (!previous.empty()) {
      Eigen::MatrixXf pa, pg;
      if (!live_fc_factors(previous, pa, pg)) {
        std::fprintf(stderr, "kfac_bench: %s: no K-FAC state of the paper net found\n", previous.c_str());
        return 1;
      }
      compare_warm(pa, la, lg, damping);
    }
  }
  return 0;
}
