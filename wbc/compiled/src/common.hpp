#pragma once

// What every part of the compiled step shares: the Eigen types, the step's status, a term.
#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace wbc {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Clock = std::chrono::steady_clock;

constexpr double kInf = std::numeric_limits<double>::infinity();

enum Status : int {
  kSolved = 0,
  kNonFiniteState = 1,
  kNonFiniteTerm = 2,
  kQPFailed = 3,
  kNonFiniteSolution = 4,
  kPartial = 5,  // a level of the hierarchy below the first not solved: the levels above kept
};

inline double micros(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

// --------------------------------------------------------------------------- terms, tasks
// wbc.tasks.base.LinearTerm: l <= A x <= u, or A x = b (lower = upper = b).
struct Term {
  Mat A;
  Vec lower, upper;
  bool equality = true;

  bool finite() const {
    if (!A.allFinite()) return false;
    if (equality) return lower.allFinite();
    return !(lower.array().isNaN().any() || upper.array().isNaN().any());
  }
};

// np.sign (0 for 0; NaN, which no caller compares, as 0)
inline double sign_of(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

}  // namespace wbc
