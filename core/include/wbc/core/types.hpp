#pragma once
/// Fixed-size Eigen types used throughout the core. No dynamic-size type appears on the
/// real-time path. Twists are (linear; angular) and wrenches (force; moment), both in the
/// world frame W unless a name says otherwise (controller-spec "Robot and coordinates").
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>

namespace wbc {

using Vector3 = Eigen::Matrix<double, 3, 1>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix3 = Eigen::Matrix<double, 3, 3>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Quaternion = Eigen::Quaternion<double>;

template <int N>
using VectorN = Eigen::Matrix<double, N, 1>;
template <int R, int C>
using MatrixRC = Eigen::Matrix<double, R, C>;

/// An array of zero matrices. `std::array<Vector6, N> a{}` does NOT zero: Eigen's default
/// constructor leaves the coefficients uninitialised (an armhf run read the garbage).
template <typename M, std::size_t N>
std::array<M, N> zeroArray() {
  std::array<M, N> a;
  for (auto& m : a) m.setZero();
  return a;
}

}  // namespace wbc
