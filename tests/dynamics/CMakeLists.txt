lipmotion_test(dynamics_tests
  SOURCES dpds_test.cpp
  LIBS lipmotion_dynamics)
