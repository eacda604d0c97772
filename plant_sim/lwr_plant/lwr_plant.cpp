// The LWR4+ plant: the arm's part of the plant process cycle (see lwr_plant.hpp): 7 axes, the
// hand, the sphere and the F/T sensor node.
#include "lwr_plant.hpp"

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cmath>
#include <random>
#include <span>

#include "drive_model.hpp"  // plant_sim/arm2_plant: torque response and encoder
#include "hal_linux/number_text.hpp"
#include "lwr/ft_frame.hpp"
#include "plant/drive_node.hpp"

namespace lwr_plant {

namespace {

using arm2_plant::Encoder;
using arm2_plant::TorqueResponse;

constexpr std::size_t kAxes = kJoints;

// Ground-truth columns (lwr_plant_main.cpp documents each).
const char* const kHeader =
    "cycle,t_s,q1,q2,q3,q4,q5,q6,q7,qd1,qd2,qd3,qd4,qd5,qd6,qd7,"
    "tau1_applied,tau2_applied,tau3_applied,tau4_applied,tau5_applied,tau6_applied,tau7_applied,"
    "x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,"
    "fh_x,fh_y,fh_z,mh_x,mh_y,mh_z,hand_saturated,pushing,target_x,target_y,target_z,"
    "fs_x,fs_y,fs_z,kinetic_J,potential_J,sphere_J,w_motor_J,w_hand_J,w_sphere_J,w_loss_J,"
    "hand_energy_abs_J,limits,drives_enabled";

/// The LWR's part of the plant process: seven torque drives, the KDL mechanics, the hand, the
/// sphere, the encoders and the F/T sensor node.
class Lwr final : public plant_process::Robot {
 public:
  Lwr(const Config& c, Stats& stats)
      : cfg_(c),
        stats_(stats),
        encoder_(c.encoder_bits),
        rng_(c.seed),
        arm_(c.arm),
        hand_(c.human, c.geometry, c.seed) {
    for (auto& t : torque_) t = TorqueResponse(c.torque_time_constant_s);
    state_.q = c.q0;
    state_.qd.setZero();
    energy0_ = arm_.kinetic_energy(state_) + arm_.potential_energy(state_.q);
    tool_state();
  }

  void configure_drives(plant::DriveNodeConfig& d) const override {
    // joints 1, 2; 3, 4, 5; 6, 7
    plant_process::add_axes(d, cfg_, 2, cfg_.effort_limit, 1);
    plant_process::add_axes(d, cfg_, 3, cfg_.effort_limit_middle, 3);
    plant_process::add_axes(d, cfg_, 2, cfg_.effort_limit_wrist, 6);
  }
  [[nodiscard]] const char* devices() const override { return "drives 1..7 and the F/T sensor"; }
  [[nodiscard]] const char* header() const override { return kHeader; }

  bool refuses(const hal::CanBus& bus, char* why, std::size_t size) const override {
    if (bus.fd_enabled()) return false;
    std::snprintf(why, size,
                  "the F/T sensor frame (0x3A0, 24 bytes) needs a CAN FD bus; %s is classical",
                  bus.name());
    return true;
  }

  void integrate(plant_process::Loop& loop, long long steps, double h) override {
    const auto& sp = loop.signals().setpoint;
    for (long long st = 0; st < steps; ++st) {
      // Hand and sphere from the state at the start of the step, held over it.
      hand_.update(sim_t_, h, p_, r_, twist_.head<3>(), twist_.tail<3>());
      double es = 0.0;
      fs_ = sphere_force(cfg_.sphere, p_, &es);
      Vec6 wh;
      wh << hand_.force(), hand_.torque();
      const Vec7 tau_hand = jac_.transpose() * wh;
      const Vec7 tau_sphere = jac_.topRows<3>().transpose() * fs_;
      Vec7 tau_motor;
      for (std::size_t i = 0; i < kAxes; ++i) {
        tau_motor(static_cast<Eigen::Index>(i)) = torque_[i].step(sp[i], h);
      }
      const Vec7 q_before = state_.q;
      arm_.step(state_, tau_motor, tau_hand, tau_sphere, h, work_);
      // int |v^T F_hand| dt with the held wrench: |tau_hand^T dq| per step.
      hand_abs_ += std::abs(tau_hand.dot(state_.q - q_before));
      sim_t_ += h;
      tool_state();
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
    const plant::DriveNode& node = loop.node();
    const auto& setpoint = loop.signals().setpoint;
    sample_ft();
    const double kin = arm_.kinetic_energy(state_);
    const double pot = arm_.potential_energy(state_.q);
    double es = 0.0;
    (void)sphere_force(cfg_.sphere, p_, &es);
    const double balance =
        kin + pot + es - energy0_ - work_.motor - work_.hand + work_.loss;  // W_sphere = -dU_s
    stats_.energy_balance_error_j = std::max(stats_.energy_balance_error_j, std::abs(balance));
    const unsigned limits = arm_.limit_mask(state_.q);
    if (limits != 0U) ++stats_.limit_cycles;
    if (hand_.saturated()) ++stats_.hand_saturated_cycles;
    stats_.max_hand_force_n = std::max(stats_.max_hand_force_n, hand_.force().norm());
    int enabled = 0;
    for (std::size_t i = 0; i < kAxes; ++i) {
      if (node.state_machine(i).torque_enabled()) ++enabled;
    }
    if (gt != nullptr) {
      char row[2048];
      // "%llu" and ",%.12g" (hal_linux/number_text.hpp: the same text as printf, faster)
      int n = static_cast<int>(hal_linux::format_u64(row, sizeof row, cycle));
      auto put = [&](double v) {
        if (n > 0 && static_cast<std::size_t>(n) + 32 < sizeof row) {
          row[n++] = ',';
          n += static_cast<int>(
              hal_linux::format_g(row + n, sizeof row - static_cast<std::size_t>(n), v, 12));
        }
      };
      put(t_s);
      for (int i = 0; i < kJoints; ++i) put(state_.q(i));
      for (int i = 0; i < kJoints; ++i) put(state_.qd(i));
      for (std::size_t i = 0; i < kAxes; ++i) put(setpoint[i]);
      for (int i = 0; i < 3; ++i) put(p_(i));
      put(r_.w());
      put(r_.x());
      put(r_.y());
      put(r_.z());
      for (int i = 0; i < 6; ++i) put(twist_(i));
      for (int i = 0; i < 3; ++i) put(hand_.force()(i));
      for (int i = 0; i < 3; ++i) put(hand_.torque()(i));
      put(hand_.saturated() ? 1.0 : 0.0);
      put(hand_.pushing() ? 1.0 : 0.0);
      for (int i = 0; i < 3; ++i) put(hand_.target_position()(i));
      for (int i = 0; i < 3; ++i) put(fs_(i));
      put(kin);
      put(pot);
      put(es);
      put(work_.motor);
      put(work_.hand);
      put(work_.sphere);
      put(work_.loss);
      put(hand_abs_);
      put(static_cast<double>(limits));
      put(static_cast<double>(enabled));
      std::fprintf(gt, "%s\n", row);
    }
  }

  /// The F/T frame first: the firmware's feedback of the cycle completes with the drives'.
  void publish(hal::CanBus& bus) override {
    if (bus.send(ft_frame_) == hal::CanStatus::kOk) {
      ++stats_.ft_frames;
    } else {
      ++ft_send_failures_;
    }
  }

  void finish(const plant_process::Loop&) override {
    stats_.energy_final_j = arm_.kinetic_energy(state_) + arm_.potential_energy(state_.q);
    stats_.hand_energy_abs_j = hand_abs_;
  }

  void summary_tail(char* buf, std::size_t size) const override {
    std::snprintf(buf, size, ", %" PRIu64 " F/T frames (%" PRIu64 " send failures)",
                  stats_.ft_frames, ft_send_failures_);
  }

  void drive_tail(std::size_t axis, const plant_process::DriveSignals&, char* buf,
                  std::size_t size) const override {
    std::snprintf(buf, size, ", q = %.6f rad, qd = %.6f rad/s",
                  state_.q[static_cast<Eigen::Index>(axis)],
                  state_.qd[static_cast<Eigen::Index>(axis)]);
  }

 private:
  /// The tool centre point's pose, velocity and Jacobian for the current state.
  void tool_state() {
    arm_.tool_pose(state_.q, p_, r_);
    arm_.tool_jacobian(state_.q, jac_);
    twist_ = jac_ * state_.qd;
  }

  /// The F/T sensor's reading of the hand's wrench at this instant, encoded for the bus.
  void sample_ft() {
    lwr::FtWrench w;
    for (int i = 0; i < 3; ++i) {
      w.force[i] = hand_.force()(i) + cfg_.ft_noise_force * normal_(rng_);
      w.torque[i] = hand_.torque()(i) + cfg_.ft_noise_torque * normal_(rng_);
    }
    const double fn = hand_.force().norm();
    w.flags =
        fn > cfg_.ft_range_force ? static_cast<std::uint8_t>(lwr::kFtOverload) : std::uint8_t{0};
    if (!lwr::encode_ft_wrench(w, ft_protector_, ft_frame_)) ++stats_.ft_saturated;
  }

  const Config& cfg_;
  Stats& stats_;
  std::array<TorqueResponse, kAxes> torque_{};
  Encoder encoder_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  LwrArm arm_;
  HumanHand hand_;
  ArmState state_{};
  ArmWork work_{};
  double energy0_ = 0.0;
  double hand_abs_ = 0.0;
  double sim_t_ = 0.0;  ///< time of the mechanics since power-on [s]
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond r_ = Eigen::Quaterniond::Identity();
  Vec6 twist_ = Vec6::Zero();
  Jac6 jac_ = Jac6::Zero();
  Eigen::Vector3d fs_ = Eigen::Vector3d::Zero();
  protocol::E2eProtector ft_protector_ = lwr::make_ft_protector();
  hal::CanFrame ft_frame_{};
  std::uint64_t ft_send_failures_ = 0;
};

}  // namespace

const char* ground_truth_header() { return kHeader; }

int run(const Config& config, hal_linux::BusSelection& bus, hal::LogSink& log,
        std::FILE* ground_truth, const std::atomic<bool>& stop, Stats& stats) {
  Lwr arm(config, stats);
  return plant_process::run(config, arm, bus, log, ground_truth, stop, stats);
}

}  // namespace lwr_plant
