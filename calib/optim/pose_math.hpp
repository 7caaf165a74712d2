#pragma once
// Templated pose arithmetic for cost functors: pose6 = [angle-axis (rad), t (mm)] (pose.hpp),
// rotations as row-major 3×3 arrays (the layout calib/geometry/disc_projection.hpp takes).
#include <ceres/rotation.h>

namespace spancal {

template <typename T>
void pose6ToRt(const T* pose6, T* R, T* t) {
  ceres::AngleAxisToRotationMatrix(pose6, ceres::RowMajorAdapter3x3(R));
  t[0] = pose6[3];
  t[1] = pose6[4];
  t[2] = pose6[5];
}

// C = A^T B for row-major 3×3.
template <typename T>
void mulTransposeA(const T* A, const T* B, T* C) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      C[3 * i + j] = A[i] * B[j] + A[3 + i] * B[3 + j] + A[6 + i] * B[6 + j];
}

// T_cam_target = T_base_cam^-1 * T_base_rod * Translation(s) as (R, t), row-major R; s is the
// target origin in the rod frame (mm).
template <typename T>
void camTargetFromRod(const T* base_cam6, const T* base_rod6, const T* s, T* R, T* t) {
  T Rbc[9], tbc[3], Rbr[9], tbr[3];
  pose6ToRt(base_cam6, Rbc, tbc);
  pose6ToRt(base_rod6, Rbr, tbr);
  mulTransposeA(Rbc, Rbr, R);
  T q[3];  // position of the target origin in base, minus the camera centre
  for (int i = 0; i < 3; ++i)
    q[i] = Rbr[3 * i] * s[0] + Rbr[3 * i + 1] * s[1] + Rbr[3 * i + 2] * s[2] + tbr[i] - tbc[i];
  for (int i = 0; i < 3; ++i) t[i] = Rbc[i] * q[0] + Rbc[3 + i] * q[1] + Rbc[6 + i] * q[2];
}

// The same for the base camera (T_base_cam = I).
template <typename T>
void baseTargetFromRod(const T* base_rod6, const T* s, T* R, T* t) {
  T tbr[3];
  pose6ToRt(base_rod6, R, tbr);
  for (int i = 0; i < 3; ++i)
    t[i] = R[3 * i] * s[0] + R[3 * i + 1] * s[1] + R[3 * i + 2] * s[2] + tbr[i];
}

}  // namespace spancal
