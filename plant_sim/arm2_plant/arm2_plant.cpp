// The arm2 plant: the arm's part of the plant process cycle (see arm2_plant.hpp).
#include "arm2_plant.hpp"

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cmath>
#include <random>
#include <span>
#include <string>

#include "drive_model.hpp"
#include "force_sensor_frame.hpp"
#include "hal_linux/number_text.hpp"
#include "plant/drive_node.hpp"

namespace arm2_plant {

namespace {

constexpr std::size_t kAxes = 2;

const char* const kHeader =
    "cycle,t_s,q1,q2,qd1,qd2,tau1_applied,tau2_applied,tau1_actual,tau2_actual,x_ee,y_ee,state1,"
    "state2";
const char* const kContactColumns = ",fx,fy,fn,depth,fs_x,fs_y";

Eigen::Matrix2d tip_jacobian(const plant::Arm2Params& a, const Eigen::Vector2d& q) {
  const double s1 = std::sin(q[0]), c1 = std::cos(q[0]);
  const double s12 = std::sin(q[0] + q[1]), c12 = std::cos(q[0] + q[1]);
  Eigen::Matrix2d J;
  J << -a.l1 * s1 - a.l2 * s12, -a.l2 * s12, a.l1 * c1 + a.l2 * c12, a.l2 * c12;
  return J;
}

/// The arm's part of the plant process: two torque drives, the mechanics, the encoders and, with
/// the contact on, the surface and the force-sensor node.
class Arm2 final : public plant_process::Robot {
 public:
  explicit Arm2(const Config& c)
      : cfg_(c),
        encoder_(c.encoder_bits),
        rng_(c.seed),
        sensor_rng_(c.seed ^ 0x9E3779B97F4A7C15ULL),
        contact_on_(c.contact.shape != 0) {
    for (auto& t : torque_) t = TorqueResponse(c.torque_time_constant_s);
    state_.q = c.q0;
    state_.qd.setZero();
    header_ = std::string(kHeader) + (contact_on_ ? kContactColumns : "");
  }

  void configure_drives(plant::DriveNodeConfig& d) const override {
    plant_process::add_axes(d, cfg_, kAxes, cfg_.effort_limit);
  }
  [[nodiscard]] const char* devices() const override { return "drives 1 and 2"; }
  [[nodiscard]] const char* header() const override { return header_.c_str(); }

  void integrate(plant_process::Loop& loop, long long steps, double h) override {
    const auto& sp = loop.signals().setpoint;
    for (long long s = 0; s < steps; ++s) {
      Eigen::Vector2d tau(torque_[0].step(sp[0], h), torque_[1].step(sp[1], h));
      if (contact_on_) tau += contact_torque();  // held over the step, like the drive torque
      (void)plant::step(cfg_.arm, state_, tau, h);
    }
  }

  [[nodiscard]] double actual_effort(std::size_t axis) const override {
    return torque_[axis].actual();
  }

  void read_positions(std::span<double> readings) override {
    for (std::size_t i = 0; i < kAxes; ++i) {
      double reading = state_.q[static_cast<Eigen::Index>(i)];
      if (cfg_.position_noise_rad > 0.0) reading += cfg_.position_noise_rad * normal_(rng_);
      readings[i] = encoder_.read(reading);
    }
  }

  void sampled(plant_process::Loop& loop, std::uint64_t cycle, double t_s, std::FILE* gt) override {
    if (contact_on_) {
      contact_ = contact_at_state();
      sensor_.fx = contact_.f[0];
      sensor_.fy = contact_.f[1];
      if (cfg_.contact.sensor_noise_n > 0.0) {
        sensor_.fx += cfg_.contact.sensor_noise_n * sensor_normal_(sensor_rng_);
        sensor_.fy += cfg_.contact.sensor_noise_n * sensor_normal_(sensor_rng_);
      }
      sensor_.contact = contact_.depth > 0.0;
    }
    if (gt != nullptr) {
      const plant_process::DriveSignals& sig = loop.signals();
      const plant::DriveNode& node = loop.node();
      const Eigen::Vector2d ee = plant::end_effector_position(cfg_.arm, state_.q);
      // "%llu" for the cycle, ",%.12g" per number, ",%d" per state (hal_linux/number_text.hpp:
      // the same text as printf, faster)
      char row[512];
      std::size_t n = hal_linux::format_u64(row, sizeof row, cycle);
      const auto num = [&](double v) {
        row[n++] = ',';
        n += hal_linux::format_g(row + n, sizeof row - n, v, 12);
      };
      for (const double v :
           {t_s, state_.q[0], state_.q[1], state_.qd[0], state_.qd[1], sig.setpoint[0],
            sig.setpoint[1], sig.actual[0], sig.actual[1], ee[0], ee[1]}) {
        num(v);
      }
      for (std::size_t i = 0; i < 2; ++i) {
        row[n++] = ',';
        n += hal_linux::format_i64(row + n, sizeof row - n,
                                   static_cast<int>(node.state_machine(i).state()));
      }
      if (contact_on_) {
        for (const double v : {contact_.f[0], contact_.f[1], contact_.normal, contact_.depth,
                               sensor_.fx, sensor_.fy}) {
          num(v);
        }
      }
      row[n++] = '\n';
      std::fwrite(row, 1, n, gt);
    }
  }

  /// The force-sensor frame (contact on only), before the drives' feedback.
  void publish(hal::CanBus& bus) override {
    if (!contact_on_) return;
    hal::CanFrame f;
    force_sensor::encode(sensor_, f);
    sensor_.counter = static_cast<std::uint8_t>((sensor_.counter + 1U) & 0x0FU);
    if (bus.send(f) != hal::CanStatus::kOk) ++sensor_send_failures_;
  }

  void finish(const plant_process::Loop&) override {
    energy_final_j_ = plant::total_energy(cfg_.arm, state_);
  }
  [[nodiscard]] double energy_final_j() const { return energy_final_j_; }

  void drive_tail(std::size_t axis, const plant_process::DriveSignals&, char* buf,
                  std::size_t size) const override {
    std::snprintf(buf, size, ", q = %.6f rad, qd = %.6f rad/s",
                  state_.q[static_cast<Eigen::Index>(axis)],
                  state_.qd[static_cast<Eigen::Index>(axis)]);
  }

 private:
  /// Contact force at the current state (contact_surface.hpp).
  ContactForce contact_at_state() const {
    const Eigen::Vector2d p = plant::end_effector_position(cfg_.arm, state_.q);
    const Eigen::Vector2d v = tip_jacobian(cfg_.arm, state_.q) * state_.qd;
    return contact_force(cfg_.contact, p, v);
  }
  /// J^T F: the joint torque of the contact force at the current state.
  Eigen::Vector2d contact_torque() const {
    return tip_jacobian(cfg_.arm, state_.q).transpose() * contact_at_state().f;
  }

  const Config& cfg_;
  std::array<TorqueResponse, kAxes> torque_{};
  Encoder encoder_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::mt19937_64 sensor_rng_;
  std::normal_distribution<double> sensor_normal_{0.0, 1.0};
  bool contact_on_;
  ContactForce contact_{};
  force_sensor::Reading sensor_{};
  std::uint64_t sensor_send_failures_ = 0;
  plant::Arm2State state_{};
  std::string header_;
  double energy_final_j_ = 0.0;
};

}  // namespace

const char* ground_truth_header() { return kHeader; }
const char* ground_truth_contact_columns() { return kContactColumns; }

int run(const Config& config, hal_linux::BusSelection& bus, hal::LogSink& log,
        std::FILE* ground_truth, const std::atomic<bool>& stop, Stats& stats) {
  Arm2 arm(config);
  const int rc = plant_process::run(config, arm, bus, log, ground_truth, stop, stats);
  stats.energy_final_j = arm.energy_final_j();
  return rc;
}

}  // namespace arm2_plant
