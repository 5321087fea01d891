// General serial chains (robots/serial_arm.hpp) on the 7-joint Panda and the UR5e from their
// URDFs: FK + geometric Jacobian (target: at most 1 us for the Panda) and the numerical IK from a
// near start (target: at most 50 us), beside Orocos KDL (Debian's liborocos-kdl-dev) on the same
// chain when it is installed: its recursive FK and Jacobian solvers and its LMA IK. Each KDL
// benchmark also reports the heap allocations per iteration (`allocs`), and the accuracy
// benchmark the largest FK and Jacobian difference between the two codes over 1000 random joint
// vectors. Results: docs/arms.md.
//
// Run: build/bench/bench_arms --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>
#include <string>

#include "vservo/io/urdf_arm.hpp"
#include "vservo/robots/serial_arm.hpp"

#ifdef VSERVO_HAVE_KDL
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#endif

// Counts every operator new of the program (the allocation column).
namespace {
std::atomic<long> g_allocs{0};
}
void* operator new(std::size_t n) {
  ++g_allocs;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace vservo;

namespace {

const SerialArm& arm(const char* name) {
  static const SerialArm panda(loadUrdfArm(std::string(VSERVO_SOURCE_DIR) + "/scenarios/arms/panda.urdf", "base_link", "flange"));
  static const SerialArm ur5e(loadUrdfArm(std::string(VSERVO_SOURCE_DIR) + "/scenarios/arms/ur5e.urdf", "base_link", "flange"));
  return std::string(name) == "panda" ? panda : ur5e;
}

JointVector pandaQ() { return (JointVector(7) << 0.1, -0.3, 0.2, -1.8, 0.1, 1.6, 0.4).finished(); }
JointVector ur5eQ() { return (JointVector(6) << 0.3, -1.2, 1.4, -1.5, -1.4, 0.6).finished(); }

void BM_PandaFkJacobian(benchmark::State& state) {
  const SerialArm& a = arm("panda");
  JointVector q = pandaQ();
  ArmJacobian J;
  const long before = g_allocs;
  for (auto _ : state) {
    q(0) += 1e-9;  // a new configuration each time
    benchmark::DoNotOptimize(a.fk(q));
    a.jacobian(q, J);
    benchmark::DoNotOptimize(J.data());
  }
  state.counters["allocs"] = benchmark::Counter(static_cast<double>(g_allocs - before), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_PandaFkJacobian);

void ikNear(benchmark::State& state, const char* name, const JointVector& q0) {
  const SerialArm& a = arm(name);
  const Pose target = a.fk(q0);
  const JointVector ref = q0 + JointVector::Constant(a.dof(), 0.05);  // about 3 deg from the solution
  JointVector q;
  double r = 0.0;
  const long before = g_allocs;
  for (auto _ : state) {
    if (a.ikNearest(target, ref, q, IkLimits::Enforce, nullptr, &r) != IkStatus::Ok) state.SkipWithError("IK failed");
    benchmark::DoNotOptimize(q.data());
  }
  state.counters["residual"] = r;
  state.counters["allocs"] = benchmark::Counter(static_cast<double>(g_allocs - before), benchmark::Counter::kAvgIterations);
}
void BM_PandaIkNearStart(benchmark::State& state) { ikNear(state, "panda", pandaQ()); }
void BM_Ur5eIkNearStart(benchmark::State& state) { ikNear(state, "ur5e", ur5eQ()); }
BENCHMARK(BM_PandaIkNearStart);
BENCHMARK(BM_Ur5eIkNearStart);

void BM_PandaIkAllMultiStart(benchmark::State& state) {
  const SerialArm& a = arm("panda");
  const Pose target = a.fk(pandaQ());
  int count = 0;
  for (auto _ : state) {
    const IkSolutions all = a.ikAll(target, JointVector::Zero(7));
    count = all.count;
    benchmark::DoNotOptimize(all.count);
  }
  state.counters["solutions"] = count;
}
BENCHMARK(BM_PandaIkAllMultiStart);

#ifdef VSERVO_HAVE_KDL
KDL::Frame toKdl(const Pose& P) {
  const Matrix3d& R = P.linear();
  return KDL::Frame(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)),
                    KDL::Vector(P.translation().x(), P.translation().y(), P.translation().z()));
}

/// The same chain for KDL: a fixed segment to frame 0, then per joint a segment moving about its
/// axis at its frame's origin with f_tip = F_i.
KDL::Chain kdlChain(const SerialArm& a) {
  const SerialArmParameters& p = a.parameters();
  KDL::Chain c;
  c.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), toKdl(p.chain[0].origin)));
  for (std::size_t i = 0; i < p.chain.size(); ++i) {
    const ChainJoint& j = p.chain[i];
    const Pose F = i + 1 < p.chain.size() ? p.chain[i + 1].origin : p.tip;
    const KDL::Vector ax(j.axis.x(), j.axis.y(), j.axis.z());
    c.addSegment(KDL::Segment(KDL::Joint(j.name, KDL::Vector::Zero(), ax,
                                         j.type == JointType::Prismatic ? KDL::Joint::TransAxis : KDL::Joint::RotAxis),
                              toKdl(F)));
  }
  return c;
}

void BM_KdlPandaFkJacobian(benchmark::State& state) {
  const KDL::Chain c = kdlChain(arm("panda"));
  KDL::ChainFkSolverPos_recursive fk(c);
  KDL::ChainJntToJacSolver jac(c);
  KDL::JntArray q(7);
  for (int i = 0; i < 7; ++i) q(static_cast<unsigned>(i)) = pandaQ()(i);
  KDL::Frame F;
  KDL::Jacobian J(7);
  const long before = g_allocs;
  for (auto _ : state) {
    q(0) += 1e-9;
    fk.JntToCart(q, F);
    jac.JntToJac(q, J);
    benchmark::DoNotOptimize(J.data.data());
  }
  state.counters["allocs"] = benchmark::Counter(static_cast<double>(g_allocs - before), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_KdlPandaFkJacobian);

void BM_KdlPandaIkLmaNearStart(benchmark::State& state) {
  const SerialArm& a = arm("panda");
  const KDL::Chain c = kdlChain(a);
  KDL::ChainIkSolverPos_LMA ik(c, 1e-12, 500, 1e-15);
  const Pose target = a.fk(pandaQ());
  const KDL::Frame T = toKdl(target);
  KDL::JntArray ref(7), out(7);
  for (int i = 0; i < 7; ++i) ref(static_cast<unsigned>(i)) = pandaQ()(i) + 0.05;
  double residual = 0.0;
  const long before = g_allocs;
  for (auto _ : state) {
    if (ik.CartToJnt(ref, T, out) < 0) state.SkipWithError("KDL LMA failed");
    benchmark::DoNotOptimize(out.data.data());
  }
  JointVector q(7);
  for (int i = 0; i < 7; ++i) q(i) = out(static_cast<unsigned>(i));
  const Pose M = a.fk(q);
  residual = std::max((M.translation() - target.translation()).norm(),
                      (M.linear() - target.linear()).cwiseAbs().maxCoeff());
  state.counters["residual"] = residual;
  state.counters["allocs"] = benchmark::Counter(static_cast<double>(g_allocs - before), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_KdlPandaIkLmaNearStart);

/// Not a timing: the largest |FK| and |J| differences between vservo and KDL (counters).
void BM_KdlAgreementPanda(benchmark::State& state) {
  const SerialArm& a = arm("panda");
  const KDL::Chain c = kdlChain(a);
  KDL::ChainFkSolverPos_recursive fk(c);
  KDL::ChainJntToJacSolver jac(c);
  std::mt19937_64 rng(1);
  double dfk = 0.0, dj = 0.0;
  for (auto _ : state) {
    for (int k = 0; k < 1000; ++k) {
      JointVector q(7);
      KDL::JntArray kq(7);
      for (int i = 0; i < 7; ++i) {
        q(i) = std::uniform_real_distribution<double>(a.lowerLimits()(i), a.upperLimits()(i))(rng);
        kq(static_cast<unsigned>(i)) = q(i);
      }
      KDL::Frame F;
      KDL::Jacobian J(7);
      fk.JntToCart(kq, F);
      jac.JntToJac(kq, J);
      const Pose M = a.fk(q);
      ArmJacobian bJ;
      a.jacobian(q, bJ);
      for (int r = 0; r < 3; ++r) {
        dfk = std::max(dfk, std::abs(F.p(r) - M.translation()(r)));
        for (int s = 0; s < 3; ++s) dfk = std::max(dfk, std::abs(F.M(r, s) - M.linear()(r, s)));
      }
      for (int r = 0; r < 6; ++r)
        for (int s = 0; s < 7; ++s) dj = std::max(dj, std::abs(J(static_cast<unsigned>(r), static_cast<unsigned>(s)) - bJ(r, s)));
    }
  }
  state.counters["max_fk_diff"] = dfk;
  state.counters["max_jacobian_diff"] = dj;
}
BENCHMARK(BM_KdlAgreementPanda)->Iterations(1);
#endif

}  // namespace

BENCHMARK_MAIN();
