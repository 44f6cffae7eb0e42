// Quaternion helpers with the official conventions (common/quaternion.py): (w,x,y,z) semantics,
// Hamilton product, qinv = conjugate, qbetween = normalize(|a||b| + a.b, a x b).
// Storage is glm::quat (x,y,z,w in memory). glm's constructor takes (w,x,y,z); use quat_wxyz()
// so call sites read like the Python code. Everything is inline and float32 like the official data.
#pragma once

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

namespace t2m {

inline glm::quat quat_wxyz(float w, float x, float y, float z) { return glm::quat(w, x, y, z); }

inline glm::quat quat_identity() { return glm::quat(1.0f, 0.0f, 0.0f, 0.0f); }

// Hamilton product q * r, summed in the order of the official torch qmul.
inline glm::quat qmul(const glm::quat& q, const glm::quat& r) {
  return quat_wxyz(r.w * q.w - r.x * q.x - r.y * q.y - r.z * q.z,  //
                   r.w * q.x + r.x * q.w - r.y * q.z + r.z * q.y,  //
                   r.w * q.y + r.x * q.z + r.y * q.w - r.z * q.x,  //
                   r.w * q.z - r.x * q.y + r.y * q.x + r.z * q.w);
}

// The official qinv is the conjugate (the inputs are unit quaternions).
inline glm::quat qinv(const glm::quat& q) { return quat_wxyz(q.w, -q.x, -q.y, -q.z); }

inline glm::quat qnormalize(const glm::quat& q) {
  const float n = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  return quat_wxyz(q.w / n, q.x / n, q.y / n, q.z / n);
}

// Rotates v by q: v + 2 (w (u x v) + u x (u x v)), u = (x,y,z).
inline glm::vec3 qrot(const glm::quat& q, const glm::vec3& v) {
  const glm::vec3 u(q.x, q.y, q.z);
  const glm::vec3 uv = glm::cross(u, v);
  const glm::vec3 uuv = glm::cross(u, uv);
  return v + 2.0f * (q.w * uv + uuv);
}

// The rotation taking direction a to direction b (w >= 0). Undefined for opposite vectors, as officially.
inline glm::quat qbetween(const glm::vec3& a, const glm::vec3& b) {
  const glm::vec3 v = glm::cross(a, b);
  const float w = std::sqrt(glm::dot(a, a) * glm::dot(b, b)) + glm::dot(a, b);
  return qnormalize(quat_wxyz(w, v.x, v.y, v.z));
}

// Official quaternion_to_matrix (pytorch3d formula, works for non-unit q). glm matrices are
// column-major: m[c][r] is row r, column c.
inline glm::mat3 quat_to_matrix(const glm::quat& q) {
  const float r = q.w, i = q.x, j = q.y, k = q.z;
  const float two_s = 2.0f / (r * r + i * i + j * j + k * k);
  glm::mat3 m;
  m[0][0] = 1.0f - two_s * (j * j + k * k);
  m[1][0] = two_s * (i * j - k * r);
  m[2][0] = two_s * (i * k + j * r);
  m[0][1] = two_s * (i * j + k * r);
  m[1][1] = 1.0f - two_s * (i * i + k * k);
  m[2][1] = two_s * (j * k - i * r);
  m[0][2] = two_s * (i * k - j * r);
  m[1][2] = two_s * (j * k + i * r);
  m[2][2] = 1.0f - two_s * (i * i + j * j);
  return m;
}

// Rotation matrix to unit quaternion with w >= 0 (Shepperd's method: branch on the largest of
// w, x, y, z so the square root never sees a small argument).
inline glm::quat matrix_to_quat(const glm::mat3& m) {
  const float m00 = m[0][0], m11 = m[1][1], m22 = m[2][2];
  const float trace = m00 + m11 + m22;
  glm::quat q;
  if (trace > 0.0f) {
    const float s = 2.0f * std::sqrt(1.0f + trace);
    q = quat_wxyz(0.25f * s, (m[1][2] - m[2][1]) / s, (m[2][0] - m[0][2]) / s, (m[0][1] - m[1][0]) / s);
  } else if (m00 > m11 && m00 > m22) {
    const float s = 2.0f * std::sqrt(1.0f + m00 - m11 - m22);
    q = quat_wxyz((m[1][2] - m[2][1]) / s, 0.25f * s, (m[1][0] + m[0][1]) / s, (m[2][0] + m[0][2]) / s);
  } else if (m11 > m22) {
    const float s = 2.0f * std::sqrt(1.0f + m11 - m00 - m22);
    q = quat_wxyz((m[2][0] - m[0][2]) / s, (m[1][0] + m[0][1]) / s, 0.25f * s, (m[2][1] + m[1][2]) / s);
  } else {
    const float s = 2.0f * std::sqrt(1.0f + m22 - m00 - m11);
    q = quat_wxyz((m[0][1] - m[1][0]) / s, (m[2][0] + m[0][2]) / s, (m[2][1] + m[1][2]) / s, 0.25f * s);
  }
  if (q.w < 0.0f) q = quat_wxyz(-q.w, -q.x, -q.y, -q.z);
  return qnormalize(q);
}

// Continuous 6D (Zhou et al.): the first two columns of the rotation matrix, (R00,R10,R20,R01,R11,R21).
inline void matrix_to_cont6d(const glm::mat3& m, float* out6) {
  out6[0] = m[0][0];
  out6[1] = m[0][1];
  out6[2] = m[0][2];
  out6[3] = m[1][0];
  out6[4] = m[1][1];
  out6[5] = m[1][2];
}

// Official cont6d_to_matrix: Gram-Schmidt through cross products; columns x, y, z.
inline glm::mat3 cont6d_to_matrix(const float* in6) {
  const glm::vec3 x_raw(in6[0], in6[1], in6[2]);
  const glm::vec3 y_raw(in6[3], in6[4], in6[5]);
  const glm::vec3 x = x_raw / std::sqrt(glm::dot(x_raw, x_raw));
  glm::vec3 z = glm::cross(x, y_raw);
  z = z / std::sqrt(glm::dot(z, z));
  const glm::vec3 y = glm::cross(z, x);
  return glm::mat3(x, y, z);
}

inline void quat_to_cont6d(const glm::quat& q, float* out6) { matrix_to_cont6d(quat_to_matrix(q), out6); }

inline glm::quat cont6d_to_quat(const float* in6) { return matrix_to_quat(cont6d_to_matrix(in6)); }

}  // namespace t2m
