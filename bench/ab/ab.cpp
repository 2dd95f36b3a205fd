// A/B comparison of two wetdem source trees in one process (scripts/ab builds it).
//
// On a machine whose speed drifts by tens of percent within seconds (a shared VM), figures from
// two processes run one after the other compare the machine's moments, not the builds. Here
// both builds run in one process, in alternating blocks (the order flipped every block), and
// what is reported is the median over the blocks of each block's time ratio b / a. Runs of the
// same tree on both sides gave 0.97-1.03 (mostly within 1 %) on the 2-vCPU VM of
// docs/performance.md, where separate runs scatter by 10-40 %. Blocks, not single calls: a call
// right after the other side's runs on caches the other side filled.
//
//   ab kernel            BM_ContactKernel's three compositions, one thread (120 blocks of 15
//                        calls each, the best call per block), then wet_friction on the
//                        wedge cloud of `ab rebuild`
//   ab step [threads]    BM_Step/wet_friction's scene (blocks of 20 steps; threads 1 or 2)
//   ab step 1 2          one thread (side a) against two (side b) of the same tree
//   ab rebuild [threads [threads_b]]
//                        NeighborList::rebuild of the bed with wet_friction's history (60
//                        blocks of 5 calls, the best call per block), then that of a 30 deg
//                        wedge of 4,014 spheres (the quick split-bottom demo's size)
//   ab step_shuffled [threads [threads_b]]
//                        the same scene with storage in a random order (never sorted)
//   ab step_dry [threads [threads_b]]
//                        BM_Step/dry's scene: the bed and its floor, frictionless, no liquid
//                        (where a second thread gains least: the kernel is fastest)

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

double kernel_a(int which, int calls);
double kernel_b(int which, int calls);
double rebuild_a(int calls, int threads);
double rebuild_b(int calls, int threads);
double rebuild_wedge_a(int calls, int threads);
double rebuild_wedge_b(int calls, int threads);
double step_a(int threads, int steps, int scene);
double step_b(int threads, int steps, int scene);

namespace {

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

template <class A, class B> void compare(const char* name, int blocks, double per, A a, B b) {
  a(), b(); // set-up and warm-up outside the timing
  std::vector<double> ta, tb, ratio;
  for (int k = 0; k < blocks; ++k) {
    double x, y;
    if (k % 2 == 0) {
      x = a();
      y = b();
    } else {
      y = b();
      x = a();
    }
    ta.push_back(x / per);
    tb.push_back(y / per);
    ratio.push_back(y / x);
  }
  std::printf("%-22s a %8.1f us  b %8.1f us  (medians)  b/a %.3f (median of %d block ratios)\n",
              name, median(ta) * 1e6, median(tb) * 1e6, median(ratio), blocks);
}

} // namespace

int main(int argc, char** argv) {
  const char* mode = argc > 1 ? argv[1] : "kernel";
  if (std::strcmp(mode, "kernel") == 0) {
    const char* names[4] = {"kernel dry", "kernel dry_friction", "kernel wet_friction",
                            "kernel wedge wet"};
    for (int w = 0; w < 4; ++w)
      compare(
          names[w], 120, 1.0, [w] { return kernel_a(w, 15); }, [w] { return kernel_b(w, 15); });
    return 0;
  }
  const int ta = argc > 2 ? std::atoi(argv[2]) : 1, tb = argc > 3 ? std::atoi(argv[3]) : ta;
  if (ta < 1 || ta > 2 || tb < 1 || tb > 2) {
    std::fprintf(stderr, "ab: threads must be 1 or 2 (got %d, %d)\n", ta, tb);
    return 2;
  }
  char name[64];
  if (std::strcmp(mode, "rebuild") == 0) {
    std::snprintf(name, sizeof name, "rebuild, threads %d / %d", ta, tb);
    compare(
        name, 60, 1.0, [&] { return rebuild_a(5, ta); }, [&] { return rebuild_b(5, tb); });
    std::snprintf(name, sizeof name, "rebuild wedge, %d / %d", ta, tb);
    compare(
        name, 60, 1.0, [&] { return rebuild_wedge_a(5, ta); },
        [&] { return rebuild_wedge_b(5, tb); });
    return 0;
  }
  const char* scenes[3] = {"step", "step_shuffled", "step_dry"};
  for (int scene = 0; scene < 3; ++scene)
    if (std::strcmp(mode, scenes[scene]) == 0) {
      std::snprintf(name, sizeof name, "%s, threads %d / %d", mode, ta, tb);
      constexpr int steps = 20;
      compare(
          name, 100, steps, [&] { return step_a(ta, steps, scene); },
          [&] { return step_b(tb, steps, scene); });
      return 0;
    }
  std::fprintf(stderr, "usage: ab kernel | ab rebuild | step | step_shuffled | step_dry [threads_a "
                       "[threads_b]]\n");
  return 2;
}
