// The arm2 firmware image (parameters -> executive, model, reference, law) against two scripted
// drives: a clean run in both modes with the record columns of the contract, the parameter
// table's keys and defaults, and the parameters reaching the parts; the law selection
// (controller.law, task.kind): each contour law runs with the contour telemetry as record
// columns, seed 000 Section 5 values by default, and a law that does not fit the task is refused
// before a frame is sent.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "arm2_firmware.hpp"
#include "hal_linux/params.hpp"
#include "hal_linux/record_sink.hpp"
#include "runtime_test_support.hpp"

namespace {

using rt_test::Harness;
using rt_test::PlantMode;

struct Arm2Setup {
  explicit Arm2Setup(PlantMode mode, const std::vector<std::string>& sets)
      : h(2, mode), flight(arm2::kFlightRecorderCycles * arm2::kMaxRecordColumns) {
    std::string err;
    EXPECT_TRUE(hal_linux::apply_param_overrides(arm2::param_specs(), sets, &values, &err)) << err;
    h.platform.param_specs = arm2::param_specs();
    h.platform.param_values = values.values;
    h.platform.stats = &stats;
    h.plant.q_start = {-1.5707963267948966, 0.0};  // hanging down
  }
  Harness h;
  hal_linux::ParamValues values;
  hal_linux::JsonStatsSink stats;
  std::vector<double> flight;
};

TEST(Arm2Image, ParameterTableHasTheContractKeysAndDefaults) {
  const auto specs = arm2::param_specs();
  struct Expect {
    const char* key;
    double value;
  };
  // defaults of the contract (seed 000 nominal masses, true lengths)
  for (const Expect& e :
       {Expect{"runtime.mode", 1}, Expect{"runtime.period_us", 1000},
        Expect{"runtime.budget_us", 500}, Expect{"runtime.feedback_timeout_cycles", 10},
        Expect{"runtime.enable_timeout_cycles", 2000}, Expect{"runtime.boot_timeout_ms", 5000},
        Expect{"runtime.sync_timeout_ms", 2000}, Expect{"controller.gravity_comp", 1},
        Expect{"controller.model.m1", 7.8}, Expect{"controller.model.m2", 0.37},
        Expect{"controller.model.l1", 0.25}, Expect{"controller.model.l2", 0.21}}) {
    const int i = hal::find_param(specs, e.key);
    ASSERT_GE(i, 0) << e.key;
    EXPECT_EQ(specs[static_cast<std::size_t>(i)].default_value, e.value) << e.key;
  }
  for (const char* key :
       {"runtime.run_cycles", "runtime.flight_recorder_cycles", "controller.kp1", "controller.kp2",
        "controller.kd1", "controller.kd2", "task.q1_center", "task.q2_center", "task.q1_amplitude",
        "task.q2_amplitude", "task.frequency_hz", "task.blend_s"}) {
    EXPECT_GE(hal::find_param(specs, key), 0) << key;
  }
  // every key has one of the routed prefixes
  for (const auto& s : specs) {
    const std::string k = s.key;
    EXPECT_TRUE(k.rfind("runtime.", 0) == 0 || k.rfind("controller.", 0) == 0 ||
                k.rfind("task.", 0) == 0)
        << k;
  }
  // the flight recorder depth is fixed at compile time
  hal_linux::ParamValues v;
  std::string err;
  EXPECT_FALSE(
      hal_linux::apply_param_overrides(specs, {"runtime.flight_recorder_cycles=100"}, &v, &err));
}

TEST(Arm2Image, ParametersReachTheParts) {
  Arm2Setup s(
      PlantMode::kLockstep,
      {"runtime.mode=0", "runtime.period_us=2000", "runtime.run_cycles=77", "runtime.budget_us=250",
       "controller.kp1=11", "controller.kd2=0.25", "controller.gravity_comp=0",
       "task.q2_amplitude=0.125", "task.blend_s=0.5", "runtime.heartbeat_timeout_ms=0"});
  const auto c = arm2::executive_config(s.h.platform);
  EXPECT_EQ(c.mode, runtime::Mode::kRealtime);
  EXPECT_EQ(c.period_ns, 2'000'000);
  EXPECT_EQ(c.run_cycles, 77U);
  EXPECT_EQ(c.budget_ns, 250'000);
  EXPECT_EQ(c.heartbeat_timeout_ns, 0);
  EXPECT_EQ(c.axes, 2U);
  const auto g = arm2::gains(s.h.platform);
  EXPECT_EQ(g.kp[0], 11.0);
  EXPECT_EQ(g.kd[1], 0.25);
  EXPECT_FALSE(g.gravity_comp);
  const auto r = arm2::reference_spec(s.h.platform);
  EXPECT_EQ(r.amplitude[1], 0.125);
  EXPECT_EQ(r.blend_s, 0.5);
  const auto m = arm2::model_params(s.h.platform);
  EXPECT_EQ(m.m1, 7.8);
  EXPECT_EQ(m.m2, 0.37);
}

class Arm2ImageModes : public ::testing::TestWithParam<PlantMode> {};

TEST_P(Arm2ImageModes, CleanRunWithTheContractRecord) {
  const bool lockstep = GetParam() == PlantMode::kLockstep;
  Arm2Setup s(GetParam(),
              {lockstep ? "runtime.mode=1" : "runtime.mode=0", "runtime.run_cycles=300"});
  auto image = std::make_unique<arm2::Arm2Image>(s.h.platform, s.flight);
  ASSERT_EQ(image->run(), 0) << image->executive().status();
  EXPECT_EQ(image->executive().stats().run_cycles, 300U);
  EXPECT_EQ(image->executive().flight_recorder().capacity(), arm2::kFlightRecorderCycles);
  EXPECT_EQ(s.h.record.header(),
            "cycle,t_s,phase,q1_meas,q2_meas,qd1_meas,qd2_meas,q1_ref,q2_ref,qd1_ref,qd2_ref,"
            "tau1_cmd,tau2_cmd,statusword1,statusword2,compute_ns");
  EXPECT_EQ(s.h.record.tables[0].columns.size(), arm2::kRecordColumns);
  // first RUN cycle: the reference starts at the measured pose (blend from rest)
  const auto& rows = s.h.record.tables[0].rows;
  const std::size_t phase = s.h.record.column("phase");
  std::size_t first_run = 0;
  while (first_run < rows.size() && rows[first_run][phase] != 1.0) ++first_run;
  ASSERT_LT(first_run, rows.size());
  EXPECT_EQ(rows[first_run][s.h.record.column("q1_ref")],
            rows[first_run][s.h.record.column("q1_meas")]);
  EXPECT_EQ(rows[first_run][s.h.record.column("qd2_ref")], 0.0);
  // hanging down, q1_ref = q1: the PD part is -kd1 * qd1, and G1(-pi/2, 0) = 0 up to the
  // position's quantisation on the bus (Q8.24: 3e-8 rad, times 10.5 N*m from G1's cosine terms)
  const double tau1 = rows[first_run][s.h.record.column("tau1_cmd")];
  const double qd1 = rows[first_run][s.h.record.column("qd1_meas")];
  EXPECT_NEAR(tau1, -10.0 * qd1, 1e-6);
  const std::string j = s.stats.to_json();
  EXPECT_NE(j.find("\"status\": \"ok\""), std::string::npos) << j;
  EXPECT_NE(j.find(lockstep ? "\"mode\": \"lockstep\"" : "\"mode\": \"realtime\""),
            std::string::npos);
}

TEST(Arm2Image, ContourDefaultsAreSection5) {
  Arm2Setup s(PlantMode::kLockstep, {});
  const auto specs = arm2::param_specs();
  // seed 000 Section 5 (k = 10, K_Vt = 9, K_Pt = 20, xi_hat(0) = 12, Psi = 100, rho = 0.0025;
  // circle kappa = 0.1 m, ellipse beta = pi/3 and kappa = (0.15, 0.1) m, c_o = (0.21, 0.15) m,
  // f = 1 Hz); the law and the task default to the joint PD law on the joint sinusoid
  struct Expect {
    const char* key;
    double value;
  };
  for (const Expect& e :
       {Expect{"controller.law", 0}, Expect{"task.kind", 0}, Expect{"controller.vcs.k1", 10},
        Expect{"controller.vcs.k2", 10}, Expect{"controller.vcs.k3", 10},
        Expect{"controller.vcs.kvt", 9}, Expect{"controller.vcs.kpt", 20},
        Expect{"controller.vcs.xi_hat0", 12}, Expect{"controller.vcs.psi", 100},
        Expect{"controller.vcs.rho", 0.0025}, Expect{"task.circle.radius_m", 0.1},
        Expect{"task.ellipse.beta_rad", 1.0471975511965976}, Expect{"task.ellipse.kappa_x_m", 0.15},
        Expect{"task.ellipse.kappa_y_m", 0.1}, Expect{"task.contour.center_x_m", 0.21},
        Expect{"task.contour.center_y_m", 0.15}, Expect{"task.contour.frequency_hz", 1},
        Expect{"task.contour.phase_rad", 0}}) {
    const int i = hal::find_param(specs, e.key);
    ASSERT_GE(i, 0) << e.key;
    EXPECT_DOUBLE_EQ(specs[static_cast<std::size_t>(i)].default_value, e.value) << e.key;
  }
  const auto v = arm2::vcs_params(s.h.platform);
  EXPECT_EQ(v.k1, 10.0);
  EXPECT_EQ(v.kvt, 9.0);
  EXPECT_EQ(v.kpt, 20.0);
  EXPECT_EQ(v.xi_hat0, 12.0);
  EXPECT_EQ(v.psi, 100.0);
  EXPECT_EQ(v.rho, 0.0025);
  EXPECT_TRUE(v.adapt);
  // unknown laws and tasks are refused by the table (before anything starts)
  for (const char* bad : {"controller.law=4", "controller.law=-1", "controller.law=1.5",
                          "task.kind=3", "task.kind=0.5"}) {
    hal_linux::ParamValues pv;
    std::string err;
    EXPECT_FALSE(hal_linux::apply_param_overrides(specs, {bad}, &pv, &err)) << bad;
  }
}

TEST(Arm2Image, ContourParametersReachTheLaws) {
  Arm2Setup s(PlantMode::kLockstep, {"controller.law=3",
                                     "task.kind=2",
                                     "task.ellipse.beta_rad=0.5",
                                     "task.ellipse.kappa_x_m=0.12",
                                     "task.ellipse.kappa_y_m=0.08",
                                     "task.contour.center_x_m=0.2",
                                     "task.contour.center_y_m=0.1",
                                     "task.contour.frequency_hz=0.5",
                                     "task.contour.phase_rad=0.25",
                                     "task.circle.radius_m=0.3",
                                     "controller.vcs.k1=7",
                                     "controller.vcs.k3=9",
                                     "controller.vcs.kpt=33",
                                     "controller.vcs.xi_hat0=3",
                                     "controller.vcs.psi=50",
                                     "controller.vcs.rho=0.01",
                                     "controller.vcs.layer_periods=0",
                                     "controller.vcs.adapt=0",
                                     "controller.ct.kp=100",
                                     "controller.ct.ki=0",
                                     "controller.effort_limit_nm=15",
                                     "controller.elbow=-1",
                                     "controller.model.m2=0.5"});
  EXPECT_EQ(arm2::law_of(s.h.platform), arm2::Law::kTnNormal);
  EXPECT_EQ(arm2::task_of(s.h.platform), arm2::TaskKind::kEllipse);
  const auto c = arm2::contour_spec(s.h.platform);
  EXPECT_EQ(c.beta_rad, 0.5);
  EXPECT_EQ(c.kappa_x_m, 0.12);
  EXPECT_EQ(c.kappa_y_m, 0.08);
  EXPECT_EQ(c.center_x_m, 0.2);
  EXPECT_EQ(c.center_y_m, 0.1);
  EXPECT_EQ(c.frequency_hz, 0.5);
  EXPECT_EQ(c.phase_rad, 0.25);
  const auto v = arm2::vcs_params(s.h.platform);
  EXPECT_EQ(v.contour.kappa_x_m, 0.12);
  EXPECT_EQ(v.k1, 7.0);
  EXPECT_EQ(v.k2, 10.0);
  EXPECT_EQ(v.k3, 9.0);
  EXPECT_EQ(v.kpt, 33.0);
  EXPECT_EQ(v.xi_hat0, 3.0);
  EXPECT_EQ(v.psi, 50.0);
  EXPECT_EQ(v.rho, 0.01);
  EXPECT_EQ(v.layer_periods, 0.0);
  EXPECT_FALSE(v.adapt);
  EXPECT_EQ(v.effort_limit_nm, 15.0);
  EXPECT_EQ(v.elbow, -1);
  const auto ct = arm2::computed_torque_params(s.h.platform);
  EXPECT_EQ(ct.kp, 100.0);
  EXPECT_EQ(ct.kv, 30.0);
  EXPECT_EQ(ct.ki, 0.0);
  EXPECT_EQ(ct.contour.beta_rad, 0.5);
  auto image = std::make_unique<arm2::Arm2Image>(s.h.platform, s.flight);
  EXPECT_EQ(&image->active_law(), static_cast<const runtime::ControlLaw*>(&image->tn_normal()));
  EXPECT_EQ(image->tn_normal().params().contour.kappa_y_m, 0.08);
  EXPECT_EQ(image->tn_normal().params().xi_hat0, 3.0);
  EXPECT_EQ(image->computed_torque().params().kp, 100.0);
  // the circle uses its radius for both semi-axes and no inclination
  Arm2Setup circle(PlantMode::kLockstep, {"task.kind=1", "task.circle.radius_m=0.07"});
  const auto cc = arm2::contour_spec(circle.h.platform);
  EXPECT_EQ(cc.kappa_x_m, 0.07);
  EXPECT_EQ(cc.kappa_y_m, 0.07);
  EXPECT_EQ(cc.beta_rad, 0.0);
}

TEST(Arm2Image, LawThatDoesNotFitTheTaskIsRefusedBeforeAnyFrame) {
  for (const auto& sets : std::vector<std::vector<std::string>>{{"controller.law=1", "task.kind=0"},
                                                                {"controller.law=2"},
                                                                {"controller.law=0", "task.kind=1"},
                                                                {"controller.law=3", "task.kind=0"},
                                                                {"task.kind=2"}}) {
    Arm2Setup s(PlantMode::kLockstep, sets);
    auto image = std::make_unique<arm2::Arm2Image>(s.h.platform, s.flight);
    EXPECT_FALSE(image->configuration_ok());
    EXPECT_EQ(image->run(), 2);
    EXPECT_EQ(s.h.plant.frames_from_controller, 0U);
    EXPECT_TRUE(s.h.log.contains("does not fit task.kind"));
    EXPECT_TRUE(s.h.record.tables.empty());
    const std::string j = s.stats.to_json();
    EXPECT_NE(j.find("\"status\": \"fault: controller.law "), std::string::npos) << j;
  }
  EXPECT_TRUE(arm2::law_fits_task(arm2::Law::kPdGravity, arm2::TaskKind::kJoint));
  EXPECT_TRUE(arm2::law_fits_task(arm2::Law::kContourIndex, arm2::TaskKind::kEllipse));
  EXPECT_TRUE(arm2::law_fits_task(arm2::Law::kComputedTorque, arm2::TaskKind::kCircle));
  EXPECT_FALSE(arm2::law_fits_task(arm2::Law::kTnNormal, arm2::TaskKind::kJoint));
}

struct ContourCase {
  const char* law;
  const char* task;
  const char* name;
};

class Arm2ImageContourLaws : public ::testing::TestWithParam<ContourCase> {};

TEST_P(Arm2ImageContourLaws, CleanRunWithTheContourRecord) {
  const ContourCase& c = GetParam();
  Arm2Setup s(PlantMode::kLockstep, {c.law, c.task, "runtime.run_cycles=200"});
  // the scripted drives are unit inertias, not the arm: start near the Section 5 pose
  // (q1, q2) = (0.1735, pi/2), so that the efforts stay plausible
  s.h.plant.q_start = {0.17347667735197025, 1.5707963267948966};
  auto image = std::make_unique<arm2::Arm2Image>(s.h.platform, s.flight);
  ASSERT_TRUE(image->configuration_ok());
  ASSERT_EQ(image->run(), 0) << image->executive().status();
  EXPECT_EQ(image->executive().stats().run_cycles, 200U);
  // flight recorder: kFlightRecorderCycles rows of the wider record
  EXPECT_EQ(image->executive().flight_recorder().capacity(), arm2::kFlightRecorderCycles);
  EXPECT_EQ(s.h.record.header(),
            "cycle,t_s,phase,q1_meas,q2_meas,qd1_meas,qd2_meas,xd_m,yd_m,xa_m,ya_m,eps_n,eps_t,"
            "eps_ind,xi_hat,z2,rho,z1,w,tau_eps_n,tau_eps_t,q1_ref,q2_ref,ci_saturated,"
            "ci_saturated_cycles,effort_limited,jacobian_clamped,tau1_cmd,tau2_cmd,statusword1,"
            "statusword2,compute_ns");
  EXPECT_EQ(s.h.record.tables[0].columns.size(), arm2::kContourRecordColumns);
  EXPECT_EQ(arm2::kContourRecordColumns, 32U);
  // first RUN cycle: the command is P_d(0) of eq. (4), the top of the contour: (0.21, 0.25) m
  // for the circle, c_o + T_beta (0, kappa_y) = (0.21 - 0.1 sin(pi/3), 0.15 + 0.1 cos(pi/3)) for
  // the ellipse; xi_hat starts at 12 (or 0 for computed torque, which has none)
  const auto& rows = s.h.record.tables[0].rows;
  const std::size_t phase = s.h.record.column("phase");
  std::size_t first_run = 0;
  while (first_run < rows.size() && rows[first_run][phase] != 1.0) ++first_run;
  ASSERT_LT(first_run, rows.size());
  const bool ellipse = std::string(c.task) == "task.kind=2";
  const double xd = ellipse ? 0.21 - 0.1 * std::sqrt(3.0) / 2.0 : 0.21;
  const double yd = ellipse ? 0.15 + 0.05 : 0.25;
  EXPECT_NEAR(rows[first_run][s.h.record.column("xd_m")], xd, 1e-15);
  EXPECT_NEAR(rows[first_run][s.h.record.column("yd_m")], yd, 1e-15);
  const bool ct = std::string(c.law) == "controller.law=2";
  const std::string j = s.stats.to_json();
  EXPECT_NE(j.find("\"status\": \"ok\""), std::string::npos) << j;
  EXPECT_NE(j.find(std::string("\"law\": \"") +
                   (ct                                         ? "computed-torque"
                    : std::string(c.law) == "controller.law=3" ? "tn-normal"
                                                               : "contour-index") +
                   "\""),
            std::string::npos)
      << j;
  EXPECT_EQ(rows[first_run][s.h.record.column("xi_hat")], ct ? 0.0 : 12.0);
  // every recorded effort is finite and within the law's guard (50 N*m)
  for (const auto& r : rows) {
    for (const char* col : {"tau1_cmd", "tau2_cmd"}) {
      const double tau = r[s.h.record.column(col)];
      EXPECT_TRUE(std::isfinite(tau));
      EXPECT_LE(std::fabs(tau), 50.0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Laws, Arm2ImageContourLaws,
    ::testing::Values(ContourCase{"controller.law=1", "task.kind=1", "contour_index_circle"},
                      ContourCase{"controller.law=2", "task.kind=1", "computed_torque_circle"},
                      ContourCase{"controller.law=3", "task.kind=1", "tn_normal_circle"},
                      ContourCase{"controller.law=1", "task.kind=2", "contour_index_ellipse"}),
    [](const ::testing::TestParamInfo<ContourCase>& i) { return std::string(i.param.name); });

INSTANTIATE_TEST_SUITE_P(Both, Arm2ImageModes,
                         ::testing::Values(PlantMode::kLockstep, PlantMode::kRealtime),
                         [](const ::testing::TestParamInfo<PlantMode>& i) {
                           return std::string(i.param == PlantMode::kLockstep ? "lockstep"
                                                                              : "realtime");
                         });

}  // namespace
