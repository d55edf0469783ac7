#pragma once
// Eigen aliases used across magvis. Fixed-size everywhere in the real-time path.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace magvis {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;  ///< Hamilton convention (Eigen's)
template <int N>
using Vec = Eigen::Matrix<double, N, 1>;
template <int R, int C>
using Mat = Eigen::Matrix<double, R, C>;
using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;

}  // namespace magvis
