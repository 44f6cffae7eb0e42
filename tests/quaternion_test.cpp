// The official quaternion conventions: (w,x,y,z), Hamilton product, qbetween, 6D <-> matrix.
#include "skeleton/quaternion.h"

#include <cmath>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_access.hpp>
#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

namespace t2m {
namespace {

constexpr float kPi = 3.14159265358979f;

glm::quat axis_angle(glm::vec3 axis, float angle) {
  axis = glm::normalize(axis);
  const float s = std::sin(angle / 2.0f);
  return quat_wxyz(std::cos(angle / 2.0f), axis.x * s, axis.y * s, axis.z * s);
}

void expect_quat_near(const glm::quat& a, const glm::quat& b, float tol) {
  EXPECT_NEAR(a.w, b.w, tol);
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

void expect_vec_near(const glm::vec3& a, const glm::vec3& b, float tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

// --- degenerate inputs: documented official behaviour, callers check for it -------------------

TEST(QuaternionDegenerate, QbetweenOfOppositeOrZeroVectorsIsNotFinite) {
  const glm::quat opposite = qbetween(glm::vec3(0, 0, -1), glm::vec3(0, 0, 1));
  EXPECT_FALSE(std::isfinite(opposite.w));
  const glm::quat zero = qbetween(glm::vec3(0.0f), glm::vec3(0, 1, 0));
  EXPECT_FALSE(std::isfinite(zero.w));
}

TEST(QuaternionDegenerate, Cont6dWithParallelColumnsIsNotFinite) {
  const float parallel[6] = {1, 0, 0, 2, 0, 0};
  const glm::mat3 m = cont6d_to_matrix(parallel);
  EXPECT_FALSE(std::isfinite(m[2][0]) && std::isfinite(m[2][1]) && std::isfinite(m[2][2]));
}

// --- conventions ---------------------------------------------------------------------------------

TEST(Quaternion, ConstructorOrderIsWxyz) {
  const glm::quat q = quat_wxyz(1.0f, 2.0f, 3.0f, 4.0f);
  EXPECT_EQ(q.w, 1.0f);
  EXPECT_EQ(q.x, 2.0f);
  EXPECT_EQ(q.y, 3.0f);
  EXPECT_EQ(q.z, 4.0f);
}

struct ProductCase {
  glm::quat a, b, want;
};

class HamiltonProduct : public ::testing::TestWithParam<ProductCase> {};

TEST_P(HamiltonProduct, MatchesTable) {
  expect_quat_near(qmul(GetParam().a, GetParam().b), GetParam().want, 0.0f);
  // glm's operator* is the Hamilton product too.
  expect_quat_near(qmul(GetParam().a, GetParam().b), GetParam().a * GetParam().b, 1e-6f);
}

const glm::quat kOne = quat_wxyz(1, 0, 0, 0), kI = quat_wxyz(0, 1, 0, 0), kJ = quat_wxyz(0, 0, 1, 0),
                kK = quat_wxyz(0, 0, 0, 1);
const glm::quat kMinusOne = quat_wxyz(-1, 0, 0, 0), kMinusI = quat_wxyz(0, -1, 0, 0),
                kMinusJ = quat_wxyz(0, 0, -1, 0), kMinusK = quat_wxyz(0, 0, 0, -1);

INSTANTIATE_TEST_SUITE_P(
    UnitTable, HamiltonProduct,
    ::testing::Values(ProductCase{kI, kJ, kK}, ProductCase{kJ, kK, kI}, ProductCase{kK, kI, kJ},
                      ProductCase{kJ, kI, kMinusK}, ProductCase{kK, kJ, kMinusI}, ProductCase{kI, kK, kMinusJ},
                      ProductCase{kI, kI, kMinusOne}, ProductCase{kOne, kK, kK},
                      ProductCase{quat_wxyz(1, 2, 3, 4), quat_wxyz(5, 6, 7, 8), quat_wxyz(-60, 12, 30, 24)}));

struct RotCase {
  glm::vec3 axis;
  float angle;
  glm::vec3 v, want;
};

class RotateVector : public ::testing::TestWithParam<RotCase> {};

TEST_P(RotateVector, MatchesAxisAngle) {
  const RotCase& c = GetParam();
  const glm::quat q = axis_angle(c.axis, c.angle);
  expect_vec_near(qrot(q, c.v), c.want, 1e-6f);
  expect_vec_near(qrot(qinv(q), qrot(q, c.v)), c.v, 1e-6f);  // qinv undoes a unit rotation
  expect_vec_near(quat_to_matrix(q) * c.v, c.want, 1e-6f);   // same rotation as its matrix
}

INSTANTIATE_TEST_SUITE_P(
    Table, RotateVector,
    ::testing::Values(RotCase{{0, 1, 0}, kPi / 2, {0, 0, 1}, {1, 0, 0}},   // +90 about Y: Z -> X
                      RotCase{{0, 1, 0}, -kPi / 2, {1, 0, 0}, {0, 0, 1}},  // -90 about Y: X -> Z
                      RotCase{{1, 0, 0}, kPi / 2, {0, 1, 0}, {0, 0, 1}},   // +90 about X: Y -> Z
                      RotCase{{0, 0, 1}, kPi, {1, 2, 3}, {-1, -2, 3}},     // half turn about Z
                      RotCase{{1, 1, 1}, 2 * kPi / 3, {1, 0, 0}, {0, 1, 0}},  // cyclic axis permutation
                      RotCase{{0, 1, 0}, 0.0f, {0.3f, -0.2f, 0.7f}, {0.3f, -0.2f, 0.7f}}));

struct BetweenCase {
  glm::vec3 a, b;
  float tol;  // the official w = |a||b| + a.b cancels near opposite vectors
};

class Qbetween : public ::testing::TestWithParam<BetweenCase> {};

TEST_P(Qbetween, RotatesAOntoBWithNonNegativeW) {
  const glm::vec3 a = GetParam().a, b = GetParam().b;
  const glm::quat q = qbetween(a, b);
  EXPECT_GE(q.w, 0.0f);
  EXPECT_NEAR(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z, 1.0f, 1e-6f);
  expect_vec_near(qrot(q, glm::normalize(a)), glm::normalize(b), GetParam().tol);
  // The rotation axis is perpendicular to both (the shortest arc).
  const glm::vec3 axis(q.x, q.y, q.z);
  EXPECT_NEAR(glm::dot(axis, a), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::dot(axis, b), 0.0f, 1e-6f);
}

INSTANTIATE_TEST_SUITE_P(Table, Qbetween,
                         ::testing::Values(BetweenCase{{1, 0, 0}, {0, 0, 1}, 2e-6f},
                                           BetweenCase{{0, 0, 1}, {0, 0, 1}, 0.0f},
                                           BetweenCase{{0, -1, 0}, {0.1f, -0.99f, 0.05f}, 2e-6f},
                                           BetweenCase{{0.99f, 0, 0.01f}, {-1, 0, 0}, 2e-5f},  // 179.4 degrees
                                           BetweenCase{{3, 0, 4}, {0, 0, 10}, 2e-6f},          // not unit
                                           BetweenCase{{0, 1, 0}, {0, 0.001f, 1}, 2e-6f}));

class MatrixRoundTrip : public ::testing::TestWithParam<glm::quat> {};

TEST_P(MatrixRoundTrip, QuatMatrixQuatAndCont6d) {
  glm::quat q = qnormalize(GetParam());
  if (q.w < 0) q = quat_wxyz(-q.w, -q.x, -q.y, -q.z);
  const glm::mat3 m = quat_to_matrix(q);
  const glm::mat3 g = glm::mat3_cast(q);  // glm's own conversion, same column-major layout
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(m[c][r], g[c][r], 1e-6f);
  expect_quat_near(matrix_to_quat(m), q, 2e-6f);

  float six[6];
  quat_to_cont6d(q, six);
  // Layout (R00, R10, R20, R01, R11, R21): the first two columns.
  EXPECT_EQ(six[0], m[0][0]);
  EXPECT_EQ(six[1], m[0][1]);
  EXPECT_EQ(six[2], m[0][2]);
  EXPECT_EQ(six[3], m[1][0]);
  EXPECT_EQ(six[4], m[1][1]);
  EXPECT_EQ(six[5], m[1][2]);
  const glm::mat3 back = cont6d_to_matrix(six);
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(back[c][r], m[c][r], 2e-6f);
  expect_quat_near(cont6d_to_quat(six), q, 2e-6f);
}

// Identity, the three half turns (each branch of Shepperd's method), and generic rotations.
INSTANTIATE_TEST_SUITE_P(Table, MatrixRoundTrip,
                         ::testing::Values(quat_wxyz(1, 0, 0, 0), quat_wxyz(0, 1, 0, 0), quat_wxyz(0, 0, 1, 0),
                                           quat_wxyz(0, 0, 0, 1), quat_wxyz(0.1f, 0.9f, 0.3f, -0.2f),
                                           quat_wxyz(0.05f, -0.2f, 0.95f, 0.1f), quat_wxyz(0.02f, 0.1f, 0.2f, 0.97f),
                                           quat_wxyz(0.8f, -0.3f, 0.4f, 0.3f)));

TEST(Quaternion, Cont6dOrthonormalisesLikeTheOfficialCode) {
  // x is normalised, z = x cross y_raw normalised, y = z cross x.
  const float raw[6] = {2, 0, 0, 1, 3, 0};
  const glm::mat3 m = cont6d_to_matrix(raw);
  expect_vec_near(glm::column(m, 0), {1, 0, 0}, 0.0f);
  expect_vec_near(glm::column(m, 1), {0, 1, 0}, 1e-7f);
  expect_vec_near(glm::column(m, 2), {0, 0, 1}, 1e-7f);
}

TEST(Quaternion, QuatToMatrixAcceptsNonUnitInput) {
  // The pytorch3d formula divides by |q|^2, so a scaled quaternion gives the same rotation.
  const glm::quat q = qnormalize(quat_wxyz(0.7f, 0.1f, -0.5f, 0.2f));
  const glm::quat scaled = quat_wxyz(3 * q.w, 3 * q.x, 3 * q.y, 3 * q.z);
  const glm::mat3 a = quat_to_matrix(q), b = quat_to_matrix(scaled);
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(a[c][r], b[c][r], 1e-6f);
}

}  // namespace
}  // namespace t2m
