// Ferrari–Canny ε: Qhull (full 6-D hull) vs pickplan's expanding-polytope search, in one run.
// Floors (issue 3): fast ε ≥ 20× faster than Qhull at 4 contacts, ≥ 50× at 10+; force-closure
// test ≤ 10 µs for 4 contacts.
//   ./build/release/bench/bench_quality
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>

#include "pickplan/core/rng.hpp"
#include "pickplan/quality/epsilon.hpp"

namespace {

using namespace pickplan;
using namespace pickplan::quality;

constexpr int kSets = 64;
std::map<std::pair<std::string, int>, double> g_ns;  // (method, contacts) -> ns per call

// Contacts on a 5 cm sphere, normals inward with noise, μ in [0.2, 1.0], point contacts.
const std::vector<std::vector<Contact>>& sets(int n) {
  static std::map<int, std::vector<std::vector<Contact>>> cache;
  auto& v = cache[n];
  if (v.empty()) {
    Rng rng(1000 + n);
    for (int s = 0; s < kSets; ++s) {
      std::vector<Contact> c;
      for (int i = 0; i < n; ++i) {
        Vec3 p(rng.normal(), rng.normal(), rng.normal());
        p.normalize();
        Contact x;
        x.point = 0.05 * p;
        x.normal = (-p + 0.2 * Vec3(rng.normal(), rng.normal(), rng.normal())).normalized();
        x.friction = rng.uniform(0.2, 1.0);
        c.push_back(x);
      }
      v.push_back(c);
    }
  }
  return v;
}

QualitySettings settings() {
  QualitySettings s;
  s.wrench.torque_radius = 0.05;
  s.wrench.cone_edges = 8;
  return s;
}

void BM_EpsilonFast(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const auto& S = sets(n);
  const auto s = settings();
  QualityWorkspace ws;
  std::size_t i = 0, fc = 0, calls = 0;
  for (auto _ : st) {
    const auto r = evaluate_epsilon(S[i++ % kSets], s, ws);
    fc += r.force_closure;
    ++calls;
    benchmark::DoNotOptimize(r.epsilon);
  }
  st.counters["contacts"] = n;
  st.counters["fc_ratio"] = static_cast<double>(fc) / static_cast<double>(calls);
}

void BM_EpsilonQhull(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const auto& S = sets(n);
  const auto s = settings();
  std::size_t i = 0;
  for (auto _ : st) {
    const auto r = evaluate_epsilon_qhull(S[i++ % kSets], s);
    benchmark::DoNotOptimize(r.epsilon);
  }
}

void BM_ForceClosure(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const auto& S = sets(n);
  const auto s = settings();
  QualityWorkspace ws;
  std::size_t i = 0;
  for (auto _ : st) benchmark::DoNotOptimize(is_force_closure(S[i++ % kSets], s, ws));
}

// The contact counts the issue asks for, shared by the three benchmarks and the table.
void contact_counts(benchmark::internal::Benchmark* b) {
  for (int n : {2, 3, 4, 6, 10, 16}) b->Arg(n);
}

BENCHMARK(BM_EpsilonFast)->Apply(contact_counts)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EpsilonQhull)->Apply(contact_counts)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ForceClosure)->Apply(contact_counts)->Unit(benchmark::kMicrosecond);

// Collects the per-call times and prints the ratio table after the normal output.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      const std::string name = r.benchmark_name();
      const auto slash = name.find('/');
      const std::string fn = name.substr(0, slash);
      const int n = std::stoi(name.substr(slash + 1));
      const std::string method = fn == "BM_EpsilonFast"    ? "fast"
                                 : fn == "BM_EpsilonQhull" ? "qhull"
                                                           : "fc";
      g_ns[{method, n}] = r.GetAdjustedRealTime() * 1e3;  // reported in µs -> ns
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  std::printf("\nFerrari-Canny epsilon (L1, 8 cone edges), %d random contact sets per size\n",
              kSets);
  std::printf("%9s %14s %14s %9s %16s\n", "contacts", "qhull (us)", "fast (us)", "ratio",
              "FC test (us)");
  for (int n : {2, 3, 4, 6, 10, 16}) {
    const double q = g_ns[{"qhull", n}], f = g_ns[{"fast", n}], c = g_ns[{"fc", n}];
    if (q == 0 || f == 0) continue;
    std::printf("%9d %14.2f %14.2f %8.1fx %16.3f\n", n, q / 1e3, f / 1e3, q / f, c / 1e3);
  }
  benchmark::Shutdown();
  return 0;
}
