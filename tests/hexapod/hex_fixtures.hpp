// Setup shared by the hexapod tests and benchmarks (tests/hexapod, tests/scalar).
#pragma once

#include "control/hexapod/hexapod_laws.hpp"
#include "models/hexapod/hexapod_model.hpp"

namespace hexfix {

/// The laws' nominal model in the tests: the default geometry, p_hat of the default mass model
/// (the firmware's simplification of the struts) and p_f_bar = p_f_hat / 2 (the paper's
/// robustness experiment).
inline control::hexapod::NominalModel test_nominal() {
  control::hexapod::NominalModel nom;
  nom.p_hat = models::hexapod::rigid_parameters(models::hexapod::MassModel{}, nom.kin);
  nom.pf_bar = 0.5 * models::hexapod::friction_parameters(models::hexapod::FrictionModel{});
  return nom;
}

/// A law with Table 2's gains (LawGains' defaults) and the tests' nominal model on a motion, with
/// latency_periods of command latency compensated.
inline control::hexapod::HexapodController test_law(control::hexapod::Law law,
                                                    control::hexapod::TaskKind kind,
                                                    int latency_periods = 0) {
  control::hexapod::TaskSpec spec;
  spec.kind = kind;
  control::hexapod::LawGains gains;
  gains.latency_periods = latency_periods;
  return control::hexapod::HexapodController(law, gains, test_nominal(),
                                             control::hexapod::HexapodTrajectory(spec));
}

/// The mass model for which the firmware's simplification is exact: stator at the base joint,
/// slider at the platform joint, no strut inertia (the lumped mass is then the slider's 0.8 kg).
inline models::hexapod::MassModel exact_lumped() {
  models::hexapod::MassModel m;
  m.stator_com = 0.0;
  m.stator_it = 0.0;
  m.slider_com = 0.0;
  m.slider_it = 0.0;
  return m;
}

}  // namespace hexfix
