// The hexapod plant: its part of the plant process cycle (see plant.hpp; plant_sim/process), six
// drives and the hexapod mechanics.
#include "hexapod_plant/plant.hpp"

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cmath>
#include <random>
#include <span>

#include "hal_linux/number_text.hpp"
#include "hexapod_plant/drive_model.hpp"
#include "plant/drive_node.hpp"
#include "protocol/canopen.hpp"

namespace hexapod_plant {

namespace {

namespace co = protocol::canopen;

constexpr std::size_t kAxes = 6;

std::string make_header() {
  std::string h = "cycle,t_s,x,y,z,yaw,pitch,roll,vx,vy,vz,wx,wy,wz";
  const char* groups[][2] = {{"q", ""},         {"qd", ""},       {"q", "_meas"}, {"qd", "_meas"},
                             {"F", "_applied"}, {"F", "_actual"}, {"alpha", ""},  {"beta", ""}};
  for (const auto& g : groups) {
    for (int j = 1; j <= 6; ++j) h += std::string(",") + g[0] + std::to_string(j) + g[1];
  }
  h += ",x_fk,y_fk,z_fk";
  for (int j = 1; j <= 6; ++j) h += ",state" + std::to_string(j);
  return h;
}

const std::string& header() {
  static const std::string h = make_header();
  return h;
}

/// Appends numbers to a fixed buffer (one ground-truth row, no allocation).
class Row {
 public:
  // printf's "%.12g", "%llu" and ",%d" (hal_linux/number_text.hpp: the same text, faster)
  void num(double v) {
    if (n_ + 32 >= sizeof buf_) return;
    if (n_ != 0) buf_[n_++] = ',';
    n_ += hal_linux::format_g(buf_ + n_, sizeof buf_ - n_, v, 12);
  }
  void u64(std::uint64_t v) {
    if (n_ + 24 >= sizeof buf_) return;
    n_ += hal_linux::format_u64(buf_ + n_, sizeof buf_ - n_, v);
  }
  void integer(int v) {
    if (n_ + 24 >= sizeof buf_) return;
    buf_[n_++] = ',';
    n_ += hal_linux::format_i64(buf_ + n_, sizeof buf_ - n_, v);
  }
  void write(std::FILE* f) {
    buf_[n_++] = '\n';
    std::fwrite(buf_, 1, n_, f);
    n_ = 0;
  }

 private:
  char buf_[4096];
  std::size_t n_ = 0;
};

/// The hexapod's part of the plant process: six force drives, the mechanics, the Hall sensors,
/// the stroke fault.
class HexapodRobot final : public plant_process::Robot {
 public:
  HexapodRobot(const Config& c, Stats& stats)
      : cfg_(c), stats_(stats), model_(c.model), hall_(c.position_resolution_m), rng_(c.seed) {
    for (auto& t : force_) t = ForceResponse(c.force_time_constant_s);
    state_ = state_from_pose(c.x0);
    fk_R_ = state_.q.toRotationMatrix();
    fk_r_ = state_.r;
  }

  void configure_drives(plant::DriveNodeConfig& d) const override {
    plant_process::add_axes(d, cfg_, kAxes, cfg_.effort_limit);
  }
  [[nodiscard]] const char* devices() const override { return "drives 1..6"; }
  [[nodiscard]] const char* header() const override { return ground_truth_header(); }

  void integrate(plant_process::Loop& loop, long long steps, double h) override {
    if (frozen_) return;
    const auto& sp = loop.signals().setpoint;
    for (long long s = 0; s < steps; ++s) {
      Vec6 Q;
      for (std::size_t i = 0; i < kAxes; ++i) {
        Q[static_cast<Eigen::Index>(i)] = force_[i].step(sp[i], h);
      }
      step_rk4(model_, state_, Q, h);
    }
    check_stroke(loop);
  }

  [[nodiscard]] double actual_effort(std::size_t axis) const override {
    return force_[axis].actual();
  }

  void latched(const plant::DriveNode& node, std::size_t axis, double setpoint) override {
    if (node.effort_limited(axis)) ++stats_.effort_limited_cycles;
    stats_.peak_force_n = std::max(stats_.peak_force_n, std::abs(setpoint));
  }

  void read_positions(std::span<double> readings) override {
    R_ = state_.q.toRotationMatrix();
    k_ = model_.kinematics(R_, state_.r);
    bv_ = model_.velocities(k_, state_.v);
    for (std::size_t i = 0; i < kAxes; ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      double reading = k_.length[ii];
      if (cfg_.position_noise_m > 0.0) reading += cfg_.position_noise_m * normal_(rng_);
      readings[i] = hall_.read(reading);
      stats_.peak_speed_mps = std::max(stats_.peak_speed_mps, std::abs(bv_.length_rate[ii]));
    }
  }

  void sampled(plant_process::Loop& loop, std::uint64_t cycle, double t_s, std::FILE* gt) override {
    const plant_process::DriveSignals& sig = loop.signals();
    const plant::DriveNode& node = loop.node();
    const Mat3& R = R_;
    const PoseKinematics& k = k_;
    const BodyVelocities& bv = bv_;
    const auto position = std::span<const double>(sig.position.data(), kAxes);
    const auto velocity = std::span<const double>(sig.velocity.data(), kAxes);
    const auto setpoint = std::span<const double>(sig.setpoint.data(), kAxes);
    const auto actual = std::span<const double>(sig.actual.data(), kAxes);
    if (gt != nullptr) {
      // Forward kinematics of the measured lengths (Newton, warm start from the previous one):
      // the pose a controller would get from the Hall sensors.
      Vec6 meas;
      for (std::size_t i = 0; i < kAxes; ++i) meas[static_cast<Eigen::Index>(i)] = position[i];
      if (model_.forward_kinematics(meas, fk_R_, fk_r_, 1e-11, 20) < 0) {
        fk_R_ = R;
        fk_r_ = state_.r;
      }
      const Vec3 e = zyx_from_rotation(R);
      row_.u64(cycle);
      row_.num(t_s);
      for (int c = 0; c < 3; ++c) row_.num(state_.r[c]);
      for (int c = 0; c < 3; ++c) row_.num(e[c]);
      for (int c = 0; c < 6; ++c) row_.num(state_.v[c]);
      for (int c = 0; c < 6; ++c) row_.num(k.length[c]);
      for (int c = 0; c < 6; ++c) row_.num(bv.length_rate[c]);
      for (const double v : position) row_.num(v);
      for (const double v : velocity) row_.num(v);
      for (const double v : setpoint) row_.num(v);
      for (const double v : actual) row_.num(v);
      for (int c = 0; c < 6; ++c) row_.num(k.alpha[c]);
      for (int c = 0; c < 6; ++c) row_.num(k.beta[c]);
      for (int c = 0; c < 3; ++c) row_.num(fk_r_[c]);
      for (std::size_t i = 0; i < kAxes; ++i) {
        row_.integer(static_cast<int>(node.state_machine(i).state()));
      }
      row_.write(gt);
    }
  }

  [[nodiscard]] const char* ended() const override {
    return frozen_ ? "the stroke fault" : nullptr;
  }

  void finish(const plant_process::Loop&) override {
    const Mat3 R = state_.q.toRotationMatrix();
    stats_.energy_final_j =
        model_.kinetic_energy(R, state_.r, state_.v) + model_.potential_energy(R, state_.r);
  }

  void drive_tail(std::size_t axis, const plant_process::DriveSignals& sig, char* buf,
                  std::size_t size) const override {
    std::snprintf(buf, size, ", last reading %.6f m", sig.position[axis]);
  }

 private:
  /// A strut outside its stroke, or a state that is no longer finite: every drive faults and the
  /// mechanics stay where they are (no end-stop model).
  void check_stroke(plant_process::Loop& loop) {
    const Geometry& g = cfg_.model.geometry;
    const Vec6 L = model_.kinematics(state_.q.toRotationMatrix(), state_.r).length;
    for (std::size_t i = 0; i < kAxes; ++i) {
      const double l = L[static_cast<Eigen::Index>(i)];
      if (!std::isfinite(l) || !state_.v.allFinite() || l < g.stroke_min || l > g.stroke_max) {
        loop.fault(
            "strut %zu at %.6f m, outside its stroke [%.3f, %.3f] m (t = %.4f s): drives "
            "faulted, mechanics frozen",
            i + 1, l, g.stroke_min, g.stroke_max, loop.t_s());
        for (std::size_t a = 0; a < kAxes; ++a) {
          loop.node().raise_fault(a, co::EmcyCode::kGeneric, co::EmcyReason::kInternal,
                                  static_cast<std::uint32_t>(std::llround(std::abs(l) * 1e6)));
        }
        frozen_ = true;
        state_.v.setZero();
        return;
      }
    }
  }

  const Config& cfg_;
  Stats& stats_;
  Hexapod model_;
  HallSensor hall_;
  std::array<ForceResponse, kAxes> force_{};
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  State state_{};
  Mat3 R_ = Mat3::Identity();  ///< the sample's rotation, kinematics and velocities
  PoseKinematics k_{};
  BodyVelocities bv_{};
  Mat3 fk_R_ = Mat3::Identity();
  Vec3 fk_r_ = Vec3::Zero();
  bool frozen_ = false;
  Row row_;
};

}  // namespace

const char* ground_truth_header() { return header().c_str(); }

int run(const Config& config, hal_linux::BusSelection& bus, hal::LogSink& log,
        std::FILE* ground_truth, const std::atomic<bool>& stop, Stats& stats) {
  HexapodRobot hexapod(config, stats);
  return plant_process::run(config, hexapod, bus, log, ground_truth, stop, stats);
}

}  // namespace hexapod_plant
