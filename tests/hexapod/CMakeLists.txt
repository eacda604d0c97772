# Seed 003 hexapod, firmware side: model (firmware/models/hexapod), desired motions and laws
# (firmware/control/hexapod), the image's parameter table (firmware/apps/hexapod).
mc_add_gtest(NAME hexapod_model_test
  SOURCES model_test.cpp
  LIBS fw_hexapod_model
  LABELS unit hexapod)
