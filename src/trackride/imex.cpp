#include "trackride/imex.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace trackride {
namespace {

// The explicit and implicit tables of ARK4(3)7L[2]SA1 (Kennedy & Carpenter,
// "Higher-order additive Runge-Kutta schemes for ordinary differential
// equations", Appl. Numer. Math. 136 (2019) 183-205) and ARK5(4)8L[2]SA
// (Kennedy & Carpenter, "Additive Runge-Kutta schemes for convection-
// diffusion-reaction equations", Appl. Numer. Math. 44 (2003) 139-181), their
// coefficients rounded to double. The nodes c are not needed: the system is
// autonomous.
constexpr double ark437_explicit[] = {
    0, 0, 0, 0, 0, 0, 0,
    0.247, 0, 0, 0, 0, 0, 0,
    0.061749999999999999, 0.35990537495307723, 0, 0, 0, 0, 0,
    0.05301658458687121, 0.35949264529328429, -0.077509229880155461, 0, 0, 0, 0,
    0.058417159447800002, -0.16313824817772324, -0.19732090979798411, 0.37704199852790737, 0, 0, 0,
    0.53853032270810797, -0.45497746895916669, 1.2562905623429941, -0.47828452721130055, -0.16155888888063494, 0, 0,
    0.23221715782277083, 0.23221715782277083, -6.809994375038098, 7.3618585524244216, -1.3748790779406981, 1.3585805849088326, 0,
};
constexpr double ark437_implicit[] = {
    0, 0, 0, 0, 0, 0, 0,
    0.1235, 0.1235, 0, 0, 0, 0, 0,
    0.14907768747653863, 0.14907768747653863, 0.1235, 0, 0, 0, 0,
    0.12483442871739439, 0.12483442871739439, -0.038168857434788782, 0.1235, 0, 0, 0,
    -0.073031940302180909, -0.073031940302180909, -0.24343568716014671, 0.34099956776450852, 0.1235, 0, 0,
    -0.15296500088128806, -0.15296500088128806, 0.072205620474335874, 0.40430630248551713, 0.40591807880272318, 0.1235, 0,
    0, 0, 0.51611072831742366, -0.14606356393857081, 0.23473048589019332, 0.27172234973095377, 0.1235,
};
constexpr double ark437_b[] = {0, 0, 0.51611072831742366, -0.14606356393857081, 0.23473048589019332, 0.27172234973095377, 0.1235};
constexpr double ark437_d[] = {0, 0, 0.51752174615934821, -0.15173820706113939, 0.23672007870234135, 0.27544638219944978, 0.12205000000000001};
constexpr double ark548_explicit[] = {
    0, 0, 0, 0, 0, 0, 0, 0,
    0.40999999999999998, 0, 0, 0, 0, 0, 0, 0,
    0.17753520777580992, 0.082394376672570227, 0, 0, 0, 0, 0, 0,
    0.12262307902976895, 0, 0.075527407662734677, 0, 0, 0, 0, 0,
    2.2901776494938124, 0, 11.244925765143737, -12.615103414637549, 0, 0, 0, 0,
    0.40294451783476792, 0, 1.3540123800181454, -1.4857008988406062, -0.031255999012307065, 0, 0, 0,
    1.4641384430844078, 0, 7.2304686798580153, -7.8446071229424232, -0.125, -0.125, 0, 0,
    -1.6748080049977643, 0, -6.3894386455592986, 14.692200676518024, 0.094666234325682705, -7.2111573276528604, 1.4885370673662177, 0,
};
constexpr double ark548_implicit[] = {
    0, 0, 0, 0, 0, 0, 0, 0,
    0.20499999999999999, 0.20499999999999999, 0, 0, 0, 0, 0, 0,
    0.10249999999999999, -0.047570415551619845, 0.20499999999999999, 0, 0, 0, 0, 0,
    0.073899440792006915, 0, -0.080748954099503292, 0.20499999999999999, 0, 0, 0, 0,
    0.29921811830801498, 0, 2.4638206661140414, -2.0480387844220567, 0.20499999999999999, 0, 0, 0,
    0.14689238442881303, 0, 0.11740332879881549, -0.22170196800245401, -0.0075937452251744813, 0.20499999999999999, 0, 0,
    0.17845729560319554, 0, 1.0197467452199207, -0.22154535039396367, -0.036124916205265319, -0.54553377422388716, 0.20499999999999999, 0,
    -0.09554858675139874, 0, 0, 2.3386928037652464, -0.14043175608247527, -2.0705877079565589, 0.76287524702518661, 0.20499999999999999,
};
constexpr double ark548_b[] = {-0.09554858675139874, 0, 0, 2.3386928037652464, -0.14043175608247527, -2.0705877079565589, 0.76287524702518661, 0.20499999999999999};
constexpr double ark548_d[] = {-0.09957696480500873, 0, 0, 2.4071628799997749, -0.1601481830855136, -2.1442365964445265, 0.77956562242499827, 0.21723324191027585};

}  // namespace

const ArkTableau& ark437_tableau() {
  static const ArkTableau t{"ARK4(3)7L[2]SA1", 7, 4, ark437_explicit, ark437_implicit, ark437_b, ark437_d};
  return t;
}
const ArkTableau& ark548_tableau() {
  static const ArkTableau t{"ARK5(4)8L[2]SA", 8, 5, ark548_explicit, ark548_implicit, ark548_b, ark548_d};
  return t;
}

double ArkTableau::node(int i) const {
  double c = 0.0;
  for (int j = 0; j < i; ++j) c += explicit_a[i * stages + j];
  return c;
}

double ArkTableau::largest_node_gap() const {
  std::vector<double> c(stages);
  for (int i = 0; i < stages; ++i) c[i] = node(i);
  std::sort(c.begin(), c.end());
  double gap = 0.0;
  for (int i = 1; i < stages; ++i) gap = std::max(gap, c[i] - c[i - 1]);
  return gap;
}

ImexArk::ImexArk(int n, int n_roots, const Options& options, System& system, const ArkTableau& tableau)
    : RungeKuttaStepper(n, n_roots, options, system, tableau.order), tab_(tableau) {
  stage_f_.assign(static_cast<std::size_t>(tab_.stages) * n, 0.0);
  stage_g_.assign(static_cast<std::size_t>(tab_.stages) * n, 0.0);
  for (auto* v : {&r_, &e_, &ypert_, &fpert_, &y0_, &f0_, &a_, &a0_, &a_next_}) v->assign(n, 0.0);
  g_stage_.assign(n_roots, 0.0);
  dipped_.assign(n_roots, 0);
  set_linearisation({});
}

void ImexArk::set_linearisation(Linearisation linearisation) {
  linearisation.max_age_steps = std::max(1, linearisation.max_age_steps);
  need_jacobian_ = true;
  // A restart (every switch, every handover) mostly keeps the columns: the
  // workspace then stays as it is, and the next step takes a new J.
  if (m_ == static_cast<int>(linearisation.columns.size()) && jac_.rows() == n_ &&
      linearisation.columns == lin_.columns && linearisation.max_age_steps == lin_.max_age_steps)
    return;
  lin_ = std::move(linearisation);
  m_ = static_cast<int>(lin_.columns.size());
  jac_ = Eigen::MatrixXd::Zero(n_, m_);
  small_ = Eigen::MatrixXd::Identity(m_, m_);
  lu_ = Eigen::PartialPivLU<Eigen::MatrixXd>(m_);
  rs_.resize(m_);
  zs_.resize(m_);
}

double ImexArk::stiff_rate_per_s() {
  if (!stiff_rate_known_) {  // once per Jacobian, and only when asked ("auto")
    Eigen::MatrixXd block(m_, m_);
    for (int a = 0; a < m_; ++a) block.row(a) = jac_.row(lin_.columns[a]);
    stiff_rate_per_s_ = m_ > 0 ? block.eigenvalues().cwiseAbs().maxCoeff() : 0.0;
    stiff_rate_known_ = true;
  }
  return stiff_rate_per_s_;
}

// One-sided differences at (y_, f_), delta = sqrt(eps) max(1, |y_c|) away
// from zero (the other side where y_ + delta cannot be evaluated; a zero
// column where neither can).
void ImexArk::difference_jacobian() {
  ++jacobians_;
  std::copy(y_.begin(), y_.end(), ypert_.begin());
  for (int k = 0; k < m_; ++k) {
    const int c = lin_.columns[k];
    // Away from zero (y_c's sign): a mirror image of the state (v_x -> -v_x)
    // gets the mirrored increments, so a mirrored run stays the mirror image.
    const double delta = std::copysign(
        std::sqrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, std::abs(y_[c])), y_[c]);
    double used = 0.0;
    for (double signed_delta : {delta, -delta}) {
      ypert_[c] = y_[c] + signed_delta;
      if (eval(ypert_.data(), fpert_.data())) {
        used = ypert_[c] - y_[c];  // the increment as represented
        break;
      }
    }
    ypert_[c] = y_[c];
    for (int i = 0; i < n_; ++i) jac_(i, k) = used == 0.0 ? 0.0 : (fpert_[i] - f_[i]) / used;
  }
  stiff_rate_known_ = false;
  need_jacobian_ = false;
  jacobian_here_ = true;
  age_ = 0;
}

namespace {

// A sign change seen at a stage alone is chased down to steps this short;
// below, the step goes on (a stage value's own error, or a hop shorter than
// any output could show).
constexpr double kShortestHop_s = 1e-6;

}  // namespace

// One step of the pair (MODEL.md s13). Stage i: Z_i = Y_i - y_n solves
//   (I - h gamma J) Z_i = h sum_{j<i} [aE_ij (F_j - G_j) + aI_ij G_j],
// F_j = f(Y_j), G_j = J Z_j; since J has m non-zero columns, the solve is
// Z_c = (I - h gamma J_cc)^-1 r_c on them, G = J Z_c, Z = r + h gamma G.
// The explicit and implicit parts add up to F_j, so the weights apply to f
// alone: y_n+1 = y_n + h sum b_j F_j, error h sum (b_j - d_j) F_j, not filtered
// by (I - h gamma J)^-1: with a J older than the step, the filter hides the
// explicit part's error in the stiff components (MODEL.md s13).
bool ImexArk::step(double h) {
  if (m_ > 0 && (need_jacobian_ || age_ >= lin_.max_age_steps)) difference_jacobian();
  const int s = tab_.stages;
  const double hg = h * tab_.gamma();
  if (m_ > 0) {
    for (int a = 0; a < m_; ++a)
      for (int b = 0; b < m_; ++b) small_(a, b) = (a == b ? 1.0 : 0.0) - hg * jac_(lin_.columns[a], b);
    lu_.compute(small_);
  }
  const double* y = y_.data();
  double first_dip = 1.0;
  std::fill(dipped_.begin(), dipped_.end(), 0);
  std::copy(f_.begin(), f_.end(), stage_f_.begin());  // stage 1 is explicit: Y_1 = y_n
  std::fill(stage_g_.begin(), stage_g_.begin() + n_, 0.0);
  for (int i = 1; i < s; ++i) {
    const double* ae = tab_.explicit_a + i * s;
    const double* ai = tab_.implicit_a + i * s;
    std::fill(r_.begin(), r_.end(), 0.0);
    for (int j = 0; j < i; ++j) {
      const double* fj = stage_f_.data() + j * n_;
      const double* gj = stage_g_.data() + j * n_;
      const double cf = h * ae[j], cg = h * (ai[j] - ae[j]);
      for (int k = 0; k < n_; ++k) r_[k] += cf * fj[k] + cg * gj[k];
    }
    double* gi = stage_g_.data() + i * n_;
    if (m_ > 0) {
      for (int a = 0; a < m_; ++a) rs_[a] = r_[lin_.columns[a]];
      zs_ = lu_.solve(rs_);
      for (int k = 0; k < n_; ++k) gi[k] = jac_.row(k).dot(zs_);
    } else {
      std::fill(gi, gi + n_, 0.0);
    }
    for (int k = 0; k < n_; ++k) ypert_[k] = y[k] + r_[k] + hg * gi[k];
    if (!eval(ypert_.data(), stage_f_.data() + i * n_)) return reject(h, 0.25);  // an arm off its curve: a shorter step
    // The switching functions at the stage (s13): a sign change there that
    // the step's end does not show is a switch and its reversal within the
    // step (a short hop), which the step is then cut to its node to see.
    if (n_roots_ > 0) {
      sys_.roots(g_stage_.data());
      for (int r = 0; r < n_roots_; ++r)
        if (g_[r] > 0.0 && g_stage_[r] <= 0.0) {
          dipped_[r] = 1;
          first_dip = std::min(first_dip, tab_.node(i));
        }
    }
  }
  for (int k = 0; k < n_; ++k) {
    double sum = 0.0, err = 0.0;
    for (int j = 0; j < s; ++j) {
      const double fj = stage_f_[j * n_ + k];
      sum += tab_.b[j] * fj;
      err += (tab_.b[j] - tab_.d[j]) * fj;
    }
    ynew_[k] = y[k] + h * sum;
    e_[k] = h * err;
  }
  if (!eval(ynew_.data(), fnew_.data())) return reject(h, 0.25);  // an arm off its curve: a shorter step
  if (n_roots_ > 0) sys_.roots(g_new_.data());
  const double err = error_norm(e_.data());
  if (!(err <= 1.0)) {
    if (!jacobian_here_) need_jacobian_ = true;  // an older J may be what failed
    return reject(h, rejection_factor(err));
  }
  for (int r = 0; r < n_roots_; ++r)
    if (dipped_[r] && g_new_[r] > 0.0 && h > kShortestHop_s)  // to the first such stage, or halved
      return reject(h, first_dip < 0.9 ? std::max(first_dip, 0.05) : 0.5);
  y0_ = y_;
  f0_ = f_;
  // y'' at the new end for the extension (before accept(), which may
  // locate a switch on it).
  const bool end_ok = second_derivative(ynew_.data(), fnew_.data(), a_next_.data());
  quintic_ = end_ok && a_ok_;
  a_ok_ = end_ok;
  a0_.swap(a_);
  a_.swap(a_next_);
  ++age_;
  jacobian_here_ = false;
  return accept(h, err);
}

// y'' = f'(y) f(y) by one difference along f, the increment sqrt(eps)
// max(1, |y|) / |f| (max norms); false where y + eps f cannot be evaluated.
bool ImexArk::second_derivative(const double* y, const double* f, double* out) {
  double ny = 0, nf = 0;
  for (int k = 0; k < n_; ++k) {
    ny = std::max(ny, std::abs(y[k]));
    nf = std::max(nf, std::abs(f[k]));
  }
  if (nf == 0.0) {
    std::fill(out, out + n_, 0.0);
    return true;
  }
  const double eps = std::sqrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, ny) / nf;
  for (int k = 0; k < n_; ++k) ypert_[k] = y[k] + eps * f[k];
  if (!eval(ypert_.data(), fpert_.data())) return false;
  for (int k = 0; k < n_; ++k) out[k] = (fpert_[k] - f[k]) / eps;
  return true;
}

// Quintic Hermite on (y, y', y'') at the step's ends: fifth order, its error
// O(h^6) against the step's O(h^(q+1)). The cubic on (y, y') alone, third
// order, where an end's y'' could not be had.
void ImexArk::interpolate(double theta, double* out) const {
  if (quintic_) {
    const double t = theta, t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t;
    const double H0 = 1 - 10 * t3 + 15 * t4 - 6 * t5, H1 = t - 6 * t3 + 8 * t4 - 3 * t5,
                 H2 = 0.5 * t2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5, H3 = 0.5 * t3 - t4 + 0.5 * t5,
                 H4 = -4 * t3 + 7 * t4 - 3 * t5, H5 = 10 * t3 - 15 * t4 + 6 * t5;
    const double h = h_prev_, hh = h * h;
    for (int k = 0; k < n_; ++k)
      out[k] = H0 * y0_[k] + H5 * y_[k] + h * (H1 * f0_[k] + H4 * f_[k]) + hh * (H2 * a0_[k] + H3 * a_[k]);
    return;
  }
  const double t2 = theta * theta, t1 = 1.0 - theta;
  const double h00 = (1.0 + 2.0 * theta) * t1 * t1, h10 = theta * t1 * t1, h01 = t2 * (3.0 - 2.0 * theta),
               h11 = t2 * (theta - 1.0);
  for (int k = 0; k < n_; ++k)
    out[k] = h00 * y0_[k] + h01 * y_[k] + h_prev_ * (h10 * f0_[k] + h11 * f_[k]);
}

}  // namespace trackride
