// Ride stage: what a ride model is for. The acceleration of a point of the
// chassis, and the ride-quality metrics of an acceleration signal: ISO 2631-1
// weighted RMS, VDV, MTVV and crest factor, Pradko and Lee's absorbed power,
// and the peak after the 30 Hz low-pass of the 2.5 g obstacle criterion
// (docs/RIDE.md gives the definitions and their sources).
#pragma once

#include <complex>
#include <cstddef>
#include <optional>
#include <deque>
#include <memory>
#include <string>
#include <vector>

namespace trackride {

/// Ground-frame acceleration of a point fixed to the chassis (m/s^2): chassis
/// translation plus psi'' k x r - psi'^2 r, r = R(psi) (x_m, y_m) the point's
/// chassis-frame offset from the centre of mass rotated into the ground frame
/// (x forward, y up, psi nose-up). Kinematic: gravity is not included.
struct PointAcceleration {
  double ax_mps2 = 0, az_mps2 = 0;  ///< longitudinal (ground x), vertical (ground y)
};
PointAcceleration point_acceleration(double x_m, double y_m, double pitch_rad, double pitch_rate_radps,
                                     double chassis_ax_mps2, double chassis_ay_mps2, double pitch_acc_radps2);

/// Ground-frame velocity of a point fixed to the chassis (m/s): v_C + psi'
/// k x r, r as for point_acceleration. An impact's jump of it is the area of
/// the Dirac it puts into the point's acceleration.
struct PointVelocity {
  double vx_mps = 0, vz_mps = 0;  ///< longitudinal (ground x), vertical (ground y)
};
PointVelocity point_velocity(double x_m, double y_m, double pitch_rad, double chassis_vx_mps, double chassis_vy_mps,
                             double pitch_rate_radps);

/// The frequency weightings of ISO 2631-1 (analog definitions).
enum class Weighting {
  kWk,  ///< vertical, seated
  kWd,  ///< horizontal
};
/// W(j 2 pi f) of the analog weighting: band limiting (2nd-order Butterworth
/// high-pass 0.4 Hz, low-pass 100 Hz), a-v transition and, for Wk, upward step.
std::complex<double> weighting_response(Weighting weighting, double frequency_hz);
/// H(j 2 pi f) of Pradko and Lee's absorbed-power filter, H(s) = 14.5 s (s + 44)
/// / ((s + 63)(s^2 + 24 s + 750)), input in ft/s^2: the absorbed power of a
/// sine of RMS a (m/s^2) is (a |H| / 0.3048)^2 W.
std::complex<double> absorbed_power_response(double frequency_hz);

/// Metrics of one axis of a signal, over its window.
struct AxisMetrics {
  double aw_rms_mps2 = 0;     ///< RMS of the weighted signal
  double vdv_mps175 = 0;      ///< (integral of aw^4 dt)^(1/4), m/s^1.75
  double mtvv_mps2 = 0;       ///< largest 1 s running RMS of the weighted signal
  double crest_factor = 0;    ///< max |aw| / aw_rms
  double absorbed_power_W = 0;  ///< vertical only: mean of the absorbed-power filter's output squared
  double peak_accel_g = 0;      ///< vertical only: largest upward value after a 4-pole 30 Hz low-pass, in g
};

struct RideMetrics {
  AxisMetrics vertical, longitudinal;
  double duration_s = 0;      ///< length of the window the metrics cover
  double sample_rate_hz = 0;  ///< the signal's
};

/// Gravity used to express accelerations in g (ISO 80000-3's standard value).
constexpr double kStandardGravity_mps2 = 9.80665;
/// The lowest sample rate accepted: the weightings then match the analog ones
/// within 0.1 dB from 0.5 to 80 Hz (docs/RIDE.md).
constexpr double kMinRideSampleRate_hz = 400.0;

/// Computes RideMetrics of a uniformly sampled signal as it streams in: the
/// filters run from the first sample (so that their transients have passed
/// when the window opens at `window_start_s`), the metrics cover t >=
/// window_start_s. Below 2 kHz the signal is first interpolated (Lanczos, 8
/// lobes) to an integer multiple of its rate of at least 2 kHz, where the
/// bilinear transforms of the filters, prewarped, are within 0.1 dB of the
/// analog responses up to 80 Hz. Throws std::invalid_argument for a rate
/// below kMinRideSampleRate_hz.
class RideMeter {
 public:
  RideMeter(double sample_rate_hz, double window_start_s);
  ~RideMeter();
  RideMeter(RideMeter&&) noexcept;
  RideMeter& operator=(RideMeter&&) noexcept;
  /// The next sample (t in s; accelerations in m/s^2).
  void add(double t_s, double az_mps2, double ax_mps2);
  /// Instead of samples: the point's velocity (m/s) at t (s), at the sample
  /// rate. The meter takes the mean acceleration over each interval between
  /// two calls, less the impulses in it, as the sample at its midpoint (with
  /// the box's low-pass undone to (w dt)^4): a pulse shorter than the interval
  /// keeps its area, where a sample of the acceleration would catch its peak
  /// or miss it (docs/RIDE.md s1).
  void add_velocity(double t_s, double vz_mps, double vx_mps);
  /// A Dirac impulse in the acceleration at t (s, at or after the last
  /// sample or velocity added, in time order): the velocity jump of an
  /// impact, m/s. Each filter takes its response to it in closed form
  /// (docs/RIDE.md s2), on top of its response to the samples, which hold
  /// the rest of the signal.
  void add_impulse(double t_s, double dvz_mps, double dvx_mps);
  /// The metrics over the window (zeros if it holds no sample).
  RideMetrics finish() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// How far (relative) an interval of a uniformly sampled signal may be from
/// the median interval: 1 %, what the digits of written times leave (10 digits
/// at t = 1e4 s and 1 kHz: 1e-3) with room to spare; a gap of one sample is
/// 100 %. The metrics' frequency axis is then within 1 %.
constexpr double kUniformSampling = 0.01;

/// What makes a signal's times unfit for ride_metrics(), if anything: they
/// must increase, be uniform (every interval within kUniformSampling of the
/// median interval), be sampled at kMinRideSampleRate_hz or more and cover the
/// 1 s the running RMS needs.
struct RideSignalProblem {
  std::size_t sample = 0;  ///< the first sample at fault (0-based), or kWholeSignal
  std::string problem;
  static constexpr std::size_t kWholeSignal = static_cast<std::size_t>(-1);
};
std::optional<RideSignalProblem> ride_signal_problem(const std::vector<double>& t_s);

/// How long ride_metrics() lets the filters settle on a signal by default
/// before its window opens (ISO 2631-1 measures a steady signal, and filters
/// started from rest ring: a steady 5 Hz sine's crest factor came out 1.457
/// with sin phase, 1.422 with cos, not sqrt 2): the 0.4 Hz band-limiting
/// high-pass has settled to 1e-3 within 5 s.
constexpr double kRideSettle_s = 5.0;

/// A Dirac impulse in a signal's acceleration: its instant and areas (the
/// velocity jumps of an impact).
struct RideImpulse {
  double t_s = 0, dvz_mps = 0, dvx_mps = 0;
};

/// The metrics of a uniformly sampled signal (times in s, accelerations in
/// m/s^2, `ax_mps2` empty or as long as `t_s`) and of the impulses in it (in
/// time order, within the signal's span): the filters run from its first
/// sample, and the window holds what follows the first `settle_s` seconds
/// (at least 1 s must remain). Throws std::invalid_argument with
/// ride_signal_problem's text, for a signal too short, for impulses out of
/// order or outside the signal, or for accelerations the filters overflow on.
RideMetrics ride_metrics(const std::vector<double>& t_s, const std::vector<double>& az_mps2,
                         const std::vector<double>& ax_mps2, double settle_s = kRideSettle_s,
                         const std::vector<RideImpulse>& impulses = {});

}  // namespace trackride
