// The paper's constant-rate Kalman filter (see the header).
#include "horizon/estimate/kalman_filter.hpp"

namespace horizon::estimate {

KalmanFilter::KalmanFilter(double q_angle, double q_rate, double r) noexcept : r_(r) {
  q_ << q_angle, 0.0, 0.0, q_rate;
}

void KalmanFilter::initialize(double angle, double rate, double var_angle, double var_rate) noexcept {
  x_ << angle, rate;
  p_ << var_angle, 0.0, 0.0, var_rate;
  initialized_ = true;
}

void KalmanFilter::predict(double dt_s, double input_accel) noexcept {
  Matrix a;
  a << 1.0, dt_s, 0.0, 1.0;
  Vector b;
  b << 0.5 * dt_s * dt_s, dt_s;
  x_ = a * x_ + b * input_accel;
  p_ = a * p_ * a.transpose() + q_;
}

double KalmanFilter::update(double measured_angle, double r) noexcept {
  // H = [1, 0]: scalar innovation, so no matrix inverse is needed.
  const double innovation = measured_angle - x_(0);
  const double s = p_(0, 0) + r;
  const Vector k = p_.col(0) / s;
  x_ += k * innovation;
  // Joseph form keeps P symmetric positive semi-definite in long runs.
  Matrix i_kh = Matrix::Identity();
  i_kh(0, 0) -= k(0);
  i_kh(1, 0) -= k(1);
  p_ = i_kh * p_ * i_kh.transpose() + (k * k.transpose()) * r;
  return innovation;
}

double KalmanFilter::update_linear(double h_angle, double h_rate, double z, double r) noexcept {
  Vector h;
  h << h_angle, h_rate;
  const double innovation = z - h.dot(x_);
  const Vector ph = p_ * h;
  const double s = h.dot(ph) + r;
  const Vector k = ph / s;
  x_ += k * innovation;
  const Matrix i_kh = Matrix::Identity() - k * h.transpose();
  p_ = i_kh * p_ * i_kh.transpose() + (k * k.transpose()) * r;
  return innovation;
}

void KalmanFilter::reset() noexcept {
  x_.setZero();
  p_.setZero();
  initialized_ = false;
}

}  // namespace horizon::estimate
