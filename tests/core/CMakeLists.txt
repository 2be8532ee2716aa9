rescan_test(test_core
  SOURCES test_assignment.cpp test_math.cpp test_point_cloud.cpp test_class_table.cpp test_model.cpp test_fs.cpp test_icp_system.cpp test_text.cpp
  DEPS rescan_core)
