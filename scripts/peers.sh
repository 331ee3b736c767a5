#!/usr/bin/env bash
# Times fcm's generated code next to Pinocchio 4.1 (C++, header-only, -O3 -march=native) and
# the SymPy-generated C, in one process, round-robin on the same 64 states: the harness of
# ../shared/peers (bench_pin.cpp), with fcm's functions (the `peers` crate, a staticlib of
# extern "C" entry points) registered for the cannon, the PUMA 560, the Panda, and the UR5 and the
# Panda read from their URDFs (tests/fixtures/urdf; Pinocchio reads the same files with its own
# parser, the Panda's fingers locked by buildReducedModel). Before
# timing, the harness checks fcm's M, C, G and tau against Pinocchio's at all 64 states, that
# fcm's regressor times its standard parameters is Pinocchio's rnea torque, and fcm's
# derivatives of tau, forward dynamics, M^-1 and derivatives of forward dynamics against
# computeRNEADerivatives, aba, computeMinverse and computeABADerivatives.
#
#   PY=/path/to/venv/bin/python scripts/peers.sh [BATCHES [CALLS]]   # default 30 100000
#
# PY: a python whose environment has `pin==4.1.0 libpinocchio==4.1.0 cmeel-eigen==3.4.1
# numpy sympy==1.14.0` (python3 -m venv V && V/bin/pip install ... the same).
# PEERS: the harness to copy (default ../shared/peers, read-only; the copy goes to
# target/peers). Compiling the harness takes about 3 minutes; a run of 30 batches about 5.
# FCM_RUSTFLAGS: the flags fcm's functions are compiled with (default `-C target-cpu=native`,
# as the harness compiles Pinocchio with -march=native; `FCM_RUSTFLAGS= scripts/peers.sh`
# times fcm built for baseline x86-64). Rust never fuses a * b + c into one instruction, so
# both builds compute the same bits; the native one may use AVX encodings and registers.
# It replaces any RUSTFLAGS of the environment for that build; the first build into its
# target folder (target/peers/cargo-<flags>) takes a few minutes more.
# Prints a markdown table (also written to target/peers/fcm_vs_peers.md); the raw timings
# are in target/peers/bench.json and bench.log.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PEERS="${PEERS:-$ROOT/../shared/peers}"
PY="${PY:-python3}"
WORK="$ROOT/target/peers"
BATCHES="${1:-30}"
CALLS="${2:-100000}"

step() { printf '==> peers: %s\n' "$*" >&2; }
[[ -f "$PEERS/bench_pin.cpp" ]] || { echo "peers.sh: no harness at $PEERS" >&2; exit 2; }
PREFIX=$("$PY" -c "import cmeel, os; print(os.path.join(os.path.dirname(os.path.dirname(cmeel.__file__)), 'cmeel.prefix'))") ||
    { echo "peers.sh: $PY has no cmeel (pip install pin==4.1.0 libpinocchio==4.1.0 cmeel-eigen==3.4.1 numpy sympy==1.14.0)" >&2; exit 2; }

FCM_RUSTFLAGS="${FCM_RUSTFLAGS--C target-cpu=native}"
# a target folder of its own: other flags would rebuild the workspace's release build
CARGO_TARGET="$WORK/cargo-$(printf '%s' "$FCM_RUSTFLAGS" | tr -c 'A-Za-z0-9=_-' '_')"
step "cargo build --release -p fcm-peers (RUSTFLAGS='$FCM_RUSTFLAGS')"
(cd "$ROOT" && RUSTFLAGS="$FCM_RUSTFLAGS" cargo build --release -q -p fcm-peers --target-dir "$CARGO_TARGET")
LIB="$CARGO_TARGET/release/libfcm_peers.a"

rm -rf "$WORK/harness" && mkdir -p "$WORK/harness" && cp -r "$PEERS"/. "$WORK/harness/"
chmod -R u+w "$WORK/harness"
cd "$WORK/harness"

step "registering fcm's functions in bench_pin.cpp"
"$PY" - <<'EOF'
import re
src = open("bench_pin.cpp").read()
decl = '''
// ---- fcm (added by fcm's scripts/peers.sh) ----
#include "pinocchio/algorithm/regressor.hpp"
#include "pinocchio/algorithm/rnea-derivatives.hpp"
#include "pinocchio/algorithm/aba-derivatives.hpp"
extern "C" {
#define FCM_DECL(m) int fcm_##m##_dof(); \\
  void fcm_##m##_mcg(const double *, const double *, double *, double *, double *); \\
  void fcm_##m##_m(const double *, double *); \\
  void fcm_##m##_c(const double *, const double *, double *); \\
  void fcm_##m##_g(const double *, double *); \\
  void fcm_##m##_id(const double *, const double *, const double *, double *); \\
  void fcm_##m##_reg(const double *, const double *, const double *, double *); \\
  void fcm_##m##_params(double *); \\
  void fcm_##m##_did(const double *, const double *, const double *, double *, double *, double *); \\
  void fcm_##m##_fd(const double *, const double *, const double *, double *); \\
  void fcm_##m##_minv(const double *, double *); \\
  void fcm_##m##_dfd(const double *, const double *, const double *, double *, double *, double *, double *);
FCM_DECL(cannon) FCM_DECL(puma560) FCM_DECL(panda) FCM_DECL(ur5) FCM_DECL(panda_urdf)
}
struct FcmFns {
  const char *model;
  int (*dof)();
  void (*mcg)(const double *, const double *, double *, double *, double *);
  void (*m)(const double *, double *);
  void (*c)(const double *, const double *, double *);
  void (*g)(const double *, double *);
  void (*id)(const double *, const double *, const double *, double *);
  void (*reg)(const double *, const double *, const double *, double *);
  void (*params)(double *);
  void (*did)(const double *, const double *, const double *, double *, double *, double *);
  void (*fd)(const double *, const double *, const double *, double *);
  void (*minv)(const double *, double *);
  void (*dfd)(const double *, const double *, const double *, double *, double *, double *, double *);
};
#define FCM_FNS(name, m) {name, fcm_##m##_dof, fcm_##m##_mcg, fcm_##m##_m, fcm_##m##_c, fcm_##m##_g, fcm_##m##_id, \\
                          fcm_##m##_reg, fcm_##m##_params, fcm_##m##_did, fcm_##m##_fd, fcm_##m##_minv, \\
                          fcm_##m##_dfd}
static const FcmFns FCM_MODELS[] = {FCM_FNS("fcm", cannon), FCM_FNS("puma", puma560), FCM_FNS("panda", panda),
                                    FCM_FNS("ur5", ur5), FCM_FNS("panda_urdf", panda_urdf)};
'''
anchor = "using namespace pinocchio;"
assert anchor in src
src = src.replace(anchor, decl + anchor, 1)

# URDF models on Pinocchio's side: read by Pinocchio's own URDF parser (Python, the same
# 4.1.0), the Panda's fingers locked by buildReducedModel at the neutral configuration as
# fcm's --tip does, dumped joint by joint (type, parent, placement, inertia) to
# urdf_models.txt and rebuilt here with the header-only library (linking the prebuilt
# parser into this -march=native build breaks Eigen's alignment ABI)
ctor = "  Ctx(const char *nm, const DH &p, uint64_t seed)"
assert ctor in src
src = src.replace(ctor, '''  Ctx(const char *nm, Model m, uint64_t seed)
      : name(nm), model(std::move(m)), data(model), S(make_states(model.nv, seed)), n(model.nv) {}
''' + ctor, 1)
urdf = '''
#include <fstream>
// A model dumped by scripts/peers.sh from Pinocchio's URDF parser: per joint, a line
// "name type parent ax ay az  R(9, row-major) p(3)  mass  lever(3)  I(6: xx xy yy xz yz zz)".
static Model from_dump(const char *robot) {
  std::ifstream in(std::string(getenv("FCM_URDF_DUMP")));
  Model model;
  model.name = robot;
  std::string r, name, type;
  int count;
  while (in >> r >> count) {
    for (int k = 0; k < count; ++k) {
      int parent;
      double ax[3], R[9], p[3], m, c[3], I[6];
      in >> name >> type >> parent;
      for (double &x : ax) in >> x;
      for (double &x : R) in >> x;
      for (double &x : p) in >> x;
      in >> m;
      for (double &x : c) in >> x;
      for (double &x : I) in >> x;
      if (r != robot) continue;
      Eigen::Matrix3d rot;
      rot << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
      SE3 placement(rot, Eigen::Vector3d(p[0], p[1], p[2]));
      Eigen::Matrix3d inertia;
      inertia << I[0], I[1], I[3], I[1], I[2], I[4], I[3], I[4], I[5];
      JointIndex id;
      if (type == "JointModelRX") id = model.addJoint(parent, JointModelRX(), placement, name);
      else if (type == "JointModelRY") id = model.addJoint(parent, JointModelRY(), placement, name);
      else if (type == "JointModelRZ") id = model.addJoint(parent, JointModelRZ(), placement, name);
      else id = model.addJoint(parent, JointModelRevoluteUnaligned(Eigen::Vector3d(ax[0], ax[1], ax[2])), placement, name);
      model.appendBodyToJoint(id, Inertia(m, Eigen::Vector3d(c[0], c[1], c[2]), inertia), SE3::Identity());
    }
  }
  if (model.njoints <= 1) { fprintf(stderr, "no model %s in the dump\\n", robot); std::exit(1); }
  model.gravity.linear(Eigen::Vector3d(0, 0, -9.81));
  model.gravity.angular().setZero();
  return model;
}
'''
anchor = "int main(int argc, char **argv) {"
src = src.replace(anchor, urdf + anchor, 1)
anchor = '  ctx.emplace_back(new Ctx("panda", panda_params(), 3));'
assert anchor in src
src = src.replace(anchor, anchor + '''
  ctx.emplace_back(new Ctx("ur5", from_dump("ur5"), 4));
  ctx.emplace_back(new Ctx("panda_urdf", from_dump("panda_urdf"), 5));''', 1)

register = '''
  // ---- fcm (added by fcm's scripts/peers.sh): check against Pinocchio, then register ----
  for (const FcmFns &f : FCM_MODELS) {
    if (name != f.model) continue;
    if (f.dof() != n) { fprintf(stderr, "fcm %s: %d joints, Pinocchio %d\\n", f.model, f.dof(), n); std::exit(1); }
    std::vector<double> M(n * n), C(n * n), G(n), T(n), M1(n * n), C1(n * n), G1(n);
    double err[5] = {0, 0, 0, 0, 0}, scale[5] = {0, 0, 0, 0, 0};
    auto upd = [](double &e, double &s, double got, double want) {
      e = std::max(e, std::abs(got - want)); s = std::max(s, std::abs(want));
    };
    for (int k = 0; k < NS; ++k) {
      crba(model, data, S.q[k]);
      data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
      computeCoriolisMatrix(model, data, S.q[k], S.v[k]);
      computeGeneralizedGravity(model, data, S.q[k]);
      rnea(model, data, S.q[k], S.v[k], S.a[k]);
      f.mcg(S.q[k].data(), S.v[k].data(), M.data(), C.data(), G.data());
      f.id(S.q[k].data(), S.v[k].data(), S.a[k].data(), T.data());
      f.m(S.q[k].data(), M1.data());
      f.c(S.q[k].data(), S.v[k].data(), C1.data());
      f.g(S.q[k].data(), G1.data());
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          upd(err[0], scale[0], M[i * n + j], data.M(i, j));
          upd(err[1], scale[1], C[i * n + j], data.C(i, j));
          upd(err[4], scale[4], M1[i * n + j] + C1[i * n + j], data.M(i, j) + data.C(i, j));
        }
        upd(err[2], scale[2], G[i], data.g[i]);
        upd(err[3], scale[3], T[i], data.tau[i]);
        upd(err[4], scale[4], G1[i], data.g[i]);
      }
    }
    fprintf(stderr, "check %-6s fcm vs Pinocchio, max|diff|/max|Pinocchio| over %d states: M %.2e C %.2e G %.2e tau %.2e separate %.2e\\n",
            f.model, NS, err[0] / scale[0], err[1] / scale[1], err[2] / scale[2], err[3] / scale[3], err[4] / scale[4]);
    for (int t = 0; t < 5; ++t)
      if (!(err[t] <= 1e-12 * scale[t])) { fprintf(stderr, "fcm %s disagrees with Pinocchio\\n", f.model); std::exit(1); }
    // the regressors: fcm's Y pi (link-frame parameters, Khalil's order, 13 per link) and
    // Pinocchio's jointTorqueRegressor times its dynamic parameters (joint frames, 10 per
    // joint) are both Pinocchio's rnea torque
    {
      const int P = 13 * n;
      std::vector<double> Y(n * P), pi(P);
      Eigen::VectorXd pin_pi(10 * n);
      for (int j = 1; j <= n; ++j) pin_pi.segment<10>(10 * (j - 1)) = model.inertias[j].toDynamicParameters();
      f.params(pi.data());
      // Pinocchio's rnea has no friction: leave out the FV, FC columns (the Panda's URDF
      // gives its joints a damping)
      for (int j = 0; j < n; ++j) pi[13 * j + 11] = pi[13 * j + 12] = 0.0;
      double e_fcm = 0, e_pin = 0, s_tau = 0;
      for (int k = 0; k < NS; ++k) {
        rnea(model, data, S.q[k], S.v[k], S.a[k]);
        computeJointTorqueRegressor(model, data, S.q[k], S.v[k], S.a[k]);
        Eigen::VectorXd pin_tau = data.jointTorqueRegressor * pin_pi;
        f.reg(S.q[k].data(), S.v[k].data(), S.a[k].data(), Y.data());
        for (int i = 0; i < n; ++i) {
          double t = 0;
          for (int c = 0; c < P; ++c) t += Y[i * P + c] * pi[c];
          e_fcm = std::max(e_fcm, std::abs(t - data.tau[i]));
          e_pin = std::max(e_pin, std::abs(pin_tau[i] - data.tau[i]));
          s_tau = std::max(s_tau, std::abs(data.tau[i]));
        }
      }
      fprintf(stderr, "check %-6s regressors: |Y pi - rnea|/max|rnea| fcm %.2e Pinocchio %.2e\\n", f.model, e_fcm / s_tau, e_pin / s_tau);
      if (!(e_fcm <= 1e-12 * s_tau)) { fprintf(stderr, "fcm %s: Y pi is not rnea\\n", f.model); std::exit(1); }
      auto ybuf = std::make_shared<std::vector<double>>(n * P);
      reg(name, "fcm_regressor", [c, f, ybuf, n, P](int i) {
        int k = i & (NS - 1);
        f.reg(c->S.q[k].data(), c->S.v[k].data(), c->S.a[k].data(), ybuf->data());
        escape(ybuf->data());
        c->sink += (*ybuf)[P - 1];
      });
      reg(name, "pin_regressor", [c](int i) {
        int k = i & (NS - 1);
        computeJointTorqueRegressor(c->model, c->data, c->S.q[k], c->S.v[k], c->S.a[k]);
        escape(c->data.jointTorqueRegressor.data());
        c->sink += c->data.jointTorqueRegressor(0, 0);
      });
    }
    // the derivatives and forward dynamics against Pinocchio's computeRNEADerivatives, aba,
    // computeMinverse (upper triangle) and computeABADerivatives, then timed beside them
    {
      std::vector<double> T(n), DQ(n * n), DV(n * n), A(n), MI(n * n), A2(n), FQ(n * n), FV(n * n), MI2(n * n);
      double e[8] = {0, 0, 0, 0, 0, 0, 0, 0}, sc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      for (int k = 0; k < NS; ++k) {
        const double *q = S.q[k].data(), *v = S.v[k].data(), *a = S.a[k].data(), *tau = S.tau[k].data();
        computeRNEADerivatives(model, data, S.q[k], S.v[k], S.a[k]);
        f.did(q, v, a, T.data(), DQ.data(), DV.data());
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) {
            upd(e[0], sc[0], DQ[i * n + j], data.dtau_dq(i, j));
            upd(e[1], sc[1], DV[i * n + j], data.dtau_dv(i, j));
          }
        aba(model, data, S.q[k], S.v[k], S.tau[k]);
        f.fd(q, v, tau, A.data());
        for (int i = 0; i < n; ++i) upd(e[2], sc[2], A[i], data.ddq[i]);
        computeMinverse(model, data, S.q[k]);
        f.minv(q, MI.data());
        for (int i = 0; i < n; ++i)
          for (int j = i; j < n; ++j) upd(e[3], sc[3], MI[i * n + j], data.Minv(i, j));
        computeABADerivatives(model, data, S.q[k], S.v[k], S.tau[k]);
        f.dfd(q, v, tau, A2.data(), FQ.data(), FV.data(), MI2.data());
        for (int i = 0; i < n; ++i) {
          upd(e[7], sc[7], A2[i], data.ddq[i]);
          for (int j = 0; j < n; ++j) {
            upd(e[4], sc[4], FQ[i * n + j], data.ddq_dq(i, j));
            upd(e[5], sc[5], FV[i * n + j], data.ddq_dv(i, j));
            if (j >= i) upd(e[6], sc[6], MI2[i * n + j], data.Minv(i, j));
          }
        }
      }
      fprintf(stderr, "check %-6s derivatives, max|diff|/max|Pinocchio|: dtau_dq %.2e dtau_dv %.2e aba %.2e Minv %.2e "
              "ddq_dq %.2e ddq_dv %.2e Minv %.2e ddq %.2e\\n", f.model, e[0] / sc[0], e[1] / sc[1], e[2] / sc[2],
              e[3] / sc[3], e[4] / sc[4], e[5] / sc[5], e[6] / sc[6], e[7] / sc[7]);
      for (int t = 0; t < 8; ++t)
        if (!(e[t] <= 1e-10 * sc[t])) { fprintf(stderr, "fcm %s: derivative %d disagrees with Pinocchio\\n", f.model, t); std::exit(1); }
      auto d = std::make_shared<std::vector<double>>(4 * n * n + 2 * n);
      reg(name, "fcm_dtau", [c, f, d, n](int i) {
        int k = i & (NS - 1);
        double *T = d->data(), *DQ = T + n, *DV = DQ + n * n;
        f.did(c->S.q[k].data(), c->S.v[k].data(), c->S.a[k].data(), T, DQ, DV);
        escape(T);
        c->sink += DQ[n * n - 1] + DV[n * n - 1];
      });
      reg(name, "pin_rnea_derivatives", [c](int i) {
        int k = i & (NS - 1);
        computeRNEADerivatives(c->model, c->data, c->S.q[k], c->S.v[k], c->S.a[k]);
        escape(c->data.dtau_dq.data());
        c->sink += c->data.dtau_dq(0, 0) + c->data.dtau_dv(0, 0);
      });
      reg(name, "fcm_fd", [c, f, d](int i) {
        int k = i & (NS - 1);
        f.fd(c->S.q[k].data(), c->S.v[k].data(), c->S.tau[k].data(), d->data());
        escape(d->data());
        c->sink += (*d)[0];
      });
      reg(name, "fcm_minv", [c, f, d, n](int i) {
        int k = i & (NS - 1);
        f.minv(c->S.q[k].data(), d->data());
        escape(d->data());
        c->sink += (*d)[n * n - 1];
      });
      reg(name, "pin_minverse", [c](int i) {
        int k = i & (NS - 1);
        computeMinverse(c->model, c->data, c->S.q[k]);
        escape(c->data.Minv.data());
        c->sink += c->data.Minv(0, 0);
      });
      reg(name, "fcm_dfd", [c, f, d, n](int i) {
        int k = i & (NS - 1);
        double *A = d->data(), *FQ = A + n, *FV = FQ + n * n, *MI = FV + n * n;
        f.dfd(c->S.q[k].data(), c->S.v[k].data(), c->S.tau[k].data(), A, FQ, FV, MI);
        escape(A);
        c->sink += FQ[n * n - 1] + FV[n * n - 1];
      });
      reg(name, "pin_aba_derivatives", [c](int i) {
        int k = i & (NS - 1);
        computeABADerivatives(c->model, c->data, c->S.q[k], c->S.v[k], c->S.tau[k]);
        escape(c->data.ddq_dq.data());
        c->sink += c->data.ddq_dq(0, 0) + c->data.ddq_dv(0, 0);
      });
    }
    auto buf = std::make_shared<std::vector<double>>(2 * n * n + 2 * n);
    reg(name, "fcm_MCG", [c, f, buf, n](int i) {
      int k = i & (NS - 1);
      double *M = buf->data(), *C = M + n * n, *G = C + n * n;
      f.mcg(c->S.q[k].data(), c->S.v[k].data(), M, C, G);
      escape(M);
      c->sink += M[n - 1] + C[n * (n - 1)] + G[n - 1];
    });
    // M qdd + C qd + G from the separate matrices: what the fused inverse dynamics replaces
    reg(name, "fcm_MCG_products", [c, f, buf, n](int i) {
      int k = i & (NS - 1);
      double *M = buf->data(), *C = M + n * n, *G = C + n * n, *T = G + n;
      const double *a = c->S.a[k].data(), *v = c->S.v[k].data();
      f.mcg(c->S.q[k].data(), v, M, C, G);
      for (int r = 0; r < n; ++r) {
        double acc = G[r];
        for (int j = 0; j < n; ++j) acc += M[r * n + j] * a[j] + C[r * n + j] * v[j];
        T[r] = acc;
      }
      escape(T);
      c->sink += T[0];
    });
    reg(name, "fcm_M", [c, f, buf, n](int i) {
      int k = i & (NS - 1);
      f.m(c->S.q[k].data(), buf->data());
      escape(buf->data());
      c->sink += (*buf)[n - 1];
    });
    reg(name, "fcm_C", [c, f, buf, n](int i) {
      int k = i & (NS - 1);
      f.c(c->S.q[k].data(), c->S.v[k].data(), buf->data());
      escape(buf->data());
      c->sink += (*buf)[n * (n - 1)];
    });
    reg(name, "fcm_G", [c, f, buf, n](int i) {
      int k = i & (NS - 1);
      f.g(c->S.q[k].data(), buf->data());
      escape(buf->data());
      c->sink += (*buf)[n - 1];
    });
    reg(name, "fcm_ID", [c, f, buf, n](int i) {
      int k = i & (NS - 1);
      f.id(c->S.q[k].data(), c->S.v[k].data(), c->S.a[k].data(), buf->data());
      escape(buf->data());
      c->sink += (*buf)[0];
    });
  }
'''
anchor = '  if (name == "fcm") {\n    auto cfun'
assert anchor in src
src = src.replace(anchor, register + anchor, 1)
open("bench_pin.cpp", "w").write(src)
EOF

NATIVE="-O3 -march=native -DNDEBUG"
DEFS="-DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12"
INC="-I$PREFIX/include -I$PREFIX/include/eigen3"
mkdir -p build
if [[ ! -f gen/fcm_sympy.c ]]; then
    step "$PY sympy_fcm.py (the SymPy-generated C of the cannon)"
    "$PY" sympy_fcm.py >"$WORK/sympy.log"
fi
step "$PY: Pinocchio reads the UR5 and Panda URDFs (urdf_models.txt)"
"$PY" - "$ROOT/tests/fixtures/urdf" >urdf_models.txt <<'EOF'
import sys, pinocchio as pin
d = sys.argv[1]
for robot, file, locked in [("ur5", "ur5_robot.urdf", []),
                            ("panda_urdf", "panda.urdf", ["panda_finger_joint1", "panda_finger_joint2"])]:
    full = pin.buildModelFromUrdf(f"{d}/{file}")
    ids = [full.getJointId(j) for j in locked]
    m = pin.buildReducedModel(full, ids, pin.neutral(full)) if ids else full
    print(robot, m.njoints - 1)
    for j in range(1, m.njoints):
        jm = m.joints[j]
        t = jm.shortname()
        axis = list(jm.extract().axis) if t == "JointModelRevoluteUnaligned" else [0, 0, 0]
        P, I = m.jointPlacements[j], m.inertias[j]
        J = I.inertia
        vals = [*axis, *P.rotation.flatten(), *P.translation, I.mass, *I.lever,
                J[0, 0], J[0, 1], J[1, 1], J[0, 2], J[1, 2], J[2, 2]]
        print(m.names[j], t, m.parents[j], " ".join(repr(float(x)) for x in vals))
EOF
step "compiling the harness (header-only Pinocchio, -O3 -march=native; ~3 min)"
gcc $NATIVE -std=c99 -c gen/fcm_sympy.c -o build/fcm_sympy.o
gcc $NATIVE -std=c99 -c fcm_hand.c -o build/fcm_hand.o
g++ $NATIVE -std=c++17 $DEFS $INC -w bench_pin.cpp build/fcm_sympy.o build/fcm_hand.o "$LIB" \
    -lpthread -ldl -lm -o build/bench_pin_fcm

step "running: $BATCHES batches of $CALLS calls per function, round-robin"
FCM_URDF_DUMP="$WORK/harness/urdf_models.txt" ./build/bench_pin_fcm "$BATCHES" "$CALLS" >"$WORK/bench.json" 2>"$WORK/bench.log"
grep '^check' "$WORK/bench.log" >&2

"$PY" - "$WORK/bench.log" "$BATCHES" "$CALLS" "$FCM_RUSTFLAGS" <<'EOF' | tee "$WORK/fcm_vs_peers.md"
import re, sys
log, batches, calls, flags = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
t = {}
for line in open(log):
    m = re.match(r"(\w+)\s+(\S+)\s+cpu\s+([\d.]+) ns", line)
    if m:
        t[(m.group(1), m.group(2))] = float(m.group(3))
names = {"fcm": "cannon (2)", "puma": "PUMA 560 (6)", "panda": "Panda (7)",
         "ur5": "UR5 from URDF (6)", "panda_urdf": "Panda from URDF (7)"}
print(f"fcm (RUSTFLAGS='{flags}') against Pinocchio 4.1 (C++, header-only, -O3 -march=native), same process, round-robin,")
print(f"64 states, median thread CPU time of {batches} batches of {calls} calls (`scripts/peers.sh`):\n")
print("| model | function | fcm (ns) | Pinocchio (ns) | Pinocchio / fcm |")
print("|---|---|---:|---:|---:|")
rows = [("M + C + G", "fcm_MCG", "M+C+G"), ("M", "fcm_M", "crba"), ("C", "fcm_C", "coriolis"),
        ("G", "fcm_G", "gravity"), ("inverse dynamics (fused) vs rnea", "fcm_ID", "rnea"),
        ("regressor vs computeJointTorqueRegressor", "fcm_regressor", "pin_regressor"),
        ("dtau_dq + dtau_dqd (fused, with tau) vs computeRNEADerivatives", "fcm_dtau", "pin_rnea_derivatives"),
        ("forward dynamics vs aba", "fcm_fd", "aba"),
        ("M^-1 vs computeMinverse", "fcm_minv", "pin_minverse"),
        ("d qdd / d q, d qdd / d qd (with qdd, M^-1) vs computeABADerivatives", "fcm_dfd", "pin_aba_derivatives")]
for model in ["fcm", "puma", "panda", "ur5", "panda_urdf"]:
    for label, ours, theirs in rows:
        a, b = t.get((model, ours)), t.get((model, theirs))
        if a and b:
            print(f"| {names[model]} | {label} | {a:,.1f} | {b:,.1f} | {b / a:.1f}x |")
s = t.get(("fcm", "sympy_simp_MCG"))
a = t.get(("fcm", "fcm_MCG"))
if s and a:
    print(f"\nCannon M + C + G: fcm {a:.1f} ns, SymPy simplified C {s:.1f} ns (fcm / SymPy = {a / s:.2f}), "
          f"hand-written C {t.get(('fcm', 'handwritten_MCG'), float('nan')):.1f} ns.")
print("\nInverse dynamics, fused (`inverse_dynamics`) against `M qdd + C qd + G` from fcm's own M, C, G:\n")
print("| model | fused (ns) | M qdd + C qd + G (ns) | ratio | Pinocchio rnea (ns) |")
print("|---|---:|---:|---:|---:|")
for model in ["fcm", "puma", "panda", "ur5", "panda_urdf"]:
    a, b, r = t.get((model, "fcm_ID")), t.get((model, "fcm_MCG_products")), t.get((model, "rnea"))
    if a and b and r:
        print(f"| {names[model]} | {a:,.1f} | {b:,.1f} | {b / a:.1f}x | {r:,.1f} |")
EOF
